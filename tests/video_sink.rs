//! The ffmpeg video sink leaves no trace of a video abandoned midway (moved here from a unit
//! test in src/player/sink_video.rs so it shares `common::require_tool`: it fails under CI
//! when ffmpeg is missing instead of passing silently).
mod common;

use faplay::player::{FrameSink, VideoSink};

#[test]
fn a_video_abandoned_midway_leaves_the_old_file_and_no_partial() {
    if !common::require_tool("ffmpeg") {
        return;
    }
    let dir = common::scratch("video-drop");
    let out = dir.join("take.mp4");
    std::fs::write(&out, b"the good take").unwrap();
    let mut sink = VideoSink::start(&out, 16, 16, 25.0).unwrap();
    sink.push(0, &std::sync::Arc::new(image::RgbaImage::new(16, 16)))
        .unwrap();
    drop(sink);
    assert_eq!(std::fs::read(&out).unwrap(), b"the good take");
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        1,
        "no partial left"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
