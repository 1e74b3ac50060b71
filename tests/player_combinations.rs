//! The one player loop in combinations no command had before the loop was shared: live
//! input recorded to a video, and a window that records what it shows to a video.
mod common;

use std::io::Write;
use std::net::TcpStream;
use std::time::{Duration, Instant};

#[test]
fn socket_to_video_records_live_input_at_the_wall_clock_rate() {
    let dir = common::scratch("socket-video");
    let frames = dir.join("frames");
    let video = dir.join("live.mp4");
    let (child, addr) = common::spawn_listening(&[
        "render",
        "--listen",
        "127.0.0.1:0",
        "-o",
        frames.to_str().unwrap(),
        "--video",
        video.to_str().unwrap(),
        "--fps",
        "25",
        "--frames",
        "12",
        "--size",
        "64x64",
    ]);
    // The video's clock starts at the first frame; keep the client talking until it is done.
    let mut s = TcpStream::connect(addr).unwrap();
    let start = Instant::now();
    let mut k = 0;
    while start.elapsed() < Duration::from_secs(60) {
        let jaw = 40 * (k % 10);
        if writeln!(s, "{{\"faps\": {{\"open_jaw\": {jaw}}}}}").is_err() {
            break;
        }
        k += 1;
        std::thread::sleep(Duration::from_millis(20));
        if faplay::player::existing_frames(&frames) >= 12 {
            break;
        }
    }
    drop(s);
    assert_eq!(common::wait_exit(child, Duration::from_secs(60)), 0);
    assert_eq!(common::probe_video(&video), "64,64,25/1,12");
    assert_eq!(faplay::player::existing_frames(&frames), 12, "both sinks");
    // An open jaw shows: the recorded frames are not all the same picture.
    let first = image::open(frames.join("000000.png")).unwrap().to_rgba8();
    let differ = (1..12).any(|i| {
        image::open(frames.join(format!("{i:06}.png")))
            .unwrap()
            .to_rgba8()
            != first
    });
    assert!(differ, "live input moved the face");
}

#[test]
fn a_window_and_a_video_play_one_file_at_once() {
    if !common::require_tool("xvfb-run") {
        return;
    }
    let dir = common::scratch("window-video");
    let video = dir.join("window.mp4");
    let stream = common::repo("fap_streams/song/basic_emotion.fap");
    let out = std::process::Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 640x480x24"])
        .arg(env!("CARGO_BIN_EXE_faplay"))
        .args(["play", stream.to_str().unwrap(), "--video"])
        .arg(&video)
        .args(["--fps", "25", "--size", "64x64", "--exit-after", "40"])
        .env_remove("DISPLAY")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    let recorded: usize = err
        .lines()
        .find_map(|l| l.strip_prefix("recorded ")?.split(' ').next()?.parse().ok())
        .unwrap_or_else(|| panic!("no 'recorded N frames' line: {err}"));
    assert!(recorded >= 1, "{err}");
    assert_eq!(
        common::probe_video(&video),
        format!("64,64,25/1,{recorded}")
    );
}
