//! The one player loop in combinations no command had before the loop was shared: live
//! input recorded to a video, and a window that records what it shows to a video.
use crate::common;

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

/// Whether this machine has a sound card at all (servers and CI have none).
fn has_sound_card() -> bool {
    std::path::Path::new("/dev/snd").exists()
}

/// `play --audio` and `say --play` under Xvfb: the sound plays on the device, or, with none,
/// a warning says so and the window still plays on the monotonic clock.
#[test]
fn a_window_plays_with_its_sound_or_warns_that_no_device_can() {
    if !common::require_tool("xvfb-run") {
        return;
    }
    let wav = common::repo("tests/fixtures/speech/demoEnglish.wav");
    let phones = common::repo("tests/fixtures/speech/demoEnglish.txt");
    let stream = common::scratch("window-sound").join("demo.fap");
    common::faplay_ok(&[
        "say",
        "--phones",
        phones.to_str().unwrap(),
        "-o",
        stream.to_str().unwrap(),
    ]);
    let runs: [Vec<&str>; 2] = [
        vec![
            "play",
            stream.to_str().unwrap(),
            "--audio",
            wav.to_str().unwrap(),
        ],
        vec![
            "say",
            "--phones",
            phones.to_str().unwrap(),
            "--audio",
            wav.to_str().unwrap(),
            "--play",
        ],
    ];
    for args in runs {
        let out = std::process::Command::new("xvfb-run")
            .args(["-a", "-s", "-screen 0 640x480x24"])
            .arg(env!("CARGO_BIN_EXE_faplay"))
            .args(&args)
            .args(["--size", "64x64", "--exit-after", "10"])
            .env_remove("DISPLAY")
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{args:?}: {err}");
        let warned = err.contains("no audio device to play the sound on")
            && err.contains("the face keeps the monotonic clock");
        let played = err.contains("sound: ") && err.contains(" on ");
        if has_sound_card() {
            assert!(warned || played, "{args:?}: {err}");
        } else {
            assert!(warned, "{args:?}: without a sound card it warns: {err}");
        }
    }
}
