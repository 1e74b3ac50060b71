//! The ffmpeg video sink leaves no trace of a video abandoned midway (moved here from a unit
//! test in src/player/sink_video.rs so it shares `common::require_tool`: it fails under CI
//! when ffmpeg is missing instead of passing silently).
use crate::common;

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

/// Frames go to ffmpeg from a thread of the sink's own; every one pushed must reach the file,
/// in order, however far the player runs ahead of the encoder.
#[test]
fn every_frame_pushed_reaches_the_video_in_order() {
    if !common::require_tool("ffmpeg") {
        return;
    }
    let dir = common::scratch("video-frames");
    let out = dir.join("count.mp4");
    let mut sink = Box::new(VideoSink::start(&out, 32, 16, 25.0).unwrap());
    for i in 0..40u8 {
        // Each frame's brightness is its index, so the order can be read back.
        let image = image::RgbaImage::from_pixel(32, 16, image::Rgba([i * 6, i * 6, i * 6, 255]));
        sink.push(i as usize, &std::sync::Arc::new(image)).unwrap();
    }
    sink.finish(true).unwrap();
    assert_eq!(common::probe_video(&out), "32,16,25/1,40");
    // The 30th frame (index 29) is as bright as pushed, give or take the codec.
    let frame = std::process::Command::new("ffmpeg")
        .args(["-loglevel", "error", "-i"])
        .arg(&out)
        .args([
            "-vf",
            "select=eq(n\\,29)",
            "-frames:v",
            "1",
            "-f",
            "rawvideo",
            "-pix_fmt",
            "gray",
            "-",
        ])
        .output()
        .unwrap();
    assert_eq!(
        frame.stdout.len(),
        32 * 16,
        "{}",
        String::from_utf8_lossy(&frame.stderr)
    );
    let mean = frame.stdout.iter().map(|&v| v as f64).sum::<f64>() / frame.stdout.len() as f64;
    assert!((mean - 29.0 * 6.0).abs() < 8.0, "frame 29 has mean {mean}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// ffmpeg ending early (here: its output folder does not exist) is an error that names the
/// video, from a push or from finish, never a hang or a panic.
#[test]
fn ffmpeg_failing_midway_is_an_error_naming_the_video() {
    if !common::require_tool("ffmpeg") {
        return;
    }
    let dir = common::scratch("video-fail");
    let out = dir.join("missing-folder").join("take.mp4");
    let mut sink = Box::new(VideoSink::start(&out, 64, 64, 25.0).unwrap());
    let image = std::sync::Arc::new(image::RgbaImage::new(64, 64));
    let mut failed = None;
    for i in 0..500 {
        if let Err(e) = sink.push(i, &image) {
            failed = Some(e);
            break;
        }
    }
    let error = match failed {
        Some(e) => e,
        None => sink.finish(true).expect_err("ffmpeg cannot write there"),
    };
    let text = error.to_string();
    assert!(
        text.contains("take.mp4") && text.contains("ffmpeg"),
        "{text}"
    );
    assert!(!out.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
