//! The real-time window on a real X display: Xvfb when there is no DISPLAY. Each test that
//! needs a fresh process (winit allows one event loop per process, and DISPLAY must be set or
//! removed before anything starts) runs itself again as a child.
use crate::common;

use faplay::fap::{FapFrame, FapHeader, FapStream, MaskedPolicy, Timeline};
use faplay::gpu::Camera;
use faplay::player::{FrameSource, PlayError, PlayJob, play_window, play_window_stats};
use faplay::rig::song;
use std::path::PathBuf;
use std::process::Command;

/// Marks the inner run of a test inside its child process.
const INNER: &str = "FAPLAY_WINDOW_TEST_INNER";
const BACKGROUND: [f32; 3] = [0.19, 0.2, 0.23];

/// Runs `test` again in a child process of this test binary with `INNER` set, optionally
/// under `xvfb-run`, and fails with its output unless it passes.
fn run_child(test: &str, xvfb: bool, remove_display: bool) {
    let exe = std::env::current_exe().unwrap();
    let mut cmd = if xvfb {
        let mut c = Command::new("xvfb-run");
        c.args(["-a", "-s", "-screen 0 640x480x24"]).arg(&exe);
        c
    } else {
        Command::new(&exe)
    };
    // The test's name in its binary is its module path past the crate's name.
    let name = module_path!()
        .split_once("::")
        .map_or(test.to_string(), |(_, module)| format!("{module}::{test}"));
    cmd.args(["--exact", &name, "--nocapture", "--test-threads=1"])
        .env(INNER, "1");
    // wgpu's Vulkan loader complains on stderr without a runtime dir; give it a private one.
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        let dir = std::env::temp_dir().join(format!("faplay_xdg_{}", std::process::id()));
        let _ = std::fs::create_dir_all(&dir);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let _ = std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700));
        }
        cmd.env("XDG_RUNTIME_DIR", dir);
    }
    if remove_display {
        cmd.env_remove("DISPLAY").env_remove("WAYLAND_DISPLAY");
    }
    let out = cmd.output().expect("start the child test process");
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    println!("{stdout}");
    eprintln!("{stderr}");
    assert!(
        out.status.success() && stdout.contains("1 passed"),
        "child run of {test} failed ({})",
        out.status
    );
}

/// In the test process: runs `test` in a child on a display (this one, or Xvfb when there is
/// none: `xvfb xauth`, which scripts/setup installs) and says so; in the child: false.
fn ran_in_a_child_on_a_display(test: &str) -> bool {
    if std::env::var_os(INNER).is_some() {
        return false;
    }
    if display_set() {
        run_child(test, false, false);
    } else if common::require_tool("xvfb-run") {
        run_child(test, true, false);
    }
    true
}

fn display_set() -> bool {
    std::env::var_os("DISPLAY").is_some_and(|d| !d.is_empty())
}

/// One second of the jaw opening and closing at 25 fps.
fn jaw_timeline() -> Timeline {
    let frames = (0..25)
        .map(|k| {
            let mut f = FapFrame::new(k);
            let open = (k as f32 / 24.0 * std::f32::consts::TAU).sin().abs();
            f.set_value(3, 600.0 * open);
            f
        })
        .collect();
    let stream = FapStream {
        header: Some(FapHeader {
            version: "2.1".into(),
            name: "jaw".into(),
            fps: 25.0,
            frame_count: 25,
        }),
        frames,
        warnings: vec![],
    };
    Timeline::new(&stream, MaskedPolicy::Hold, false, None)
}

#[test]
fn the_window_plays_and_shows_the_face() {
    if ran_in_a_child_on_a_display("the_window_plays_and_shows_the_face") {
        return;
    }
    assert!(display_set(), "inner run without DISPLAY");
    let rig = song(Default::default()).unwrap();
    let camera = Camera::framing(&rig.head, Some(&rig.feature_points));
    let shot: PathBuf =
        std::env::temp_dir().join(format!("faplay_play_window_{}.png", std::process::id()));
    let frames = std::env::var("FAPLAY_WINDOW_TEST_FRAMES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(30);
    let job = PlayJob {
        background: BACKGROUND,
        width: 320,
        height: 320,
        exit_after_frames: Some(frames),
        screenshot: Some(shot.clone()),
        ..PlayJob::new(rig, FrameSource::File(jaw_timeline()), camera)
    };
    let stats = play_window_stats(job).unwrap();
    println!(
        "window: {} frames in {:.2} s ({:.1} frames/s) on {}, surface {}; titles: {:?}",
        stats.frames,
        stats.seconds,
        (stats.frames.saturating_sub(1)) as f64 / stats.seconds.max(1e-9),
        stats.adapter,
        stats.surface_format,
        stats.titles
    );
    assert_eq!(stats.frames, frames as u64);
    assert!(
        stats.titles[0].starts_with("faplay — song.WRL"),
        "{:?}",
        stats.titles
    );
    if stats.seconds > 1.05 {
        assert!(
            stats.titles.iter().any(|t| t.ends_with(" fps")),
            "the measured rate shows once a second: {:?}",
            stats.titles
        );
    }
    let image = image::open(&shot).unwrap().to_rgba8();
    // FAPLAY_WINDOW_TEST_SHOT=PATH keeps the screenshot for a look.
    match std::env::var_os("FAPLAY_WINDOW_TEST_SHOT") {
        Some(keep) => std::fs::rename(&shot, keep).or_else(|_| std::fs::remove_file(&shot)),
        None => std::fs::remove_file(&shot),
    }
    .unwrap();
    assert_eq!(image.dimensions(), (320, 320));
    let bg = BACKGROUND.map(|c| (c * 255.0).round() as i32);
    let face = image
        .pixels()
        .filter(|p| (0..3).any(|i| (p[i] as i32 - bg[i]).abs() > 12))
        .count();
    let share = face as f64 / (320.0 * 320.0);
    println!(
        "screenshot: {:.1} % of the pixels are not background",
        100.0 * share
    );
    assert!(
        share > 0.2,
        "the face should fill much of the frame: {share}"
    );
    // The centre of the frame is the face, not the background.
    let c = image.get_pixel(160, 160);
    assert!((0..3).any(|i| (c[i] as i32 - bg[i]).abs() > 12), "{c:?}");
}

#[test]
fn without_a_display_the_error_says_what_to_do() {
    let name = "without_a_display_the_error_says_what_to_do";
    if std::env::var_os(INNER).is_none() {
        return run_child(name, false, true);
    }
    let rig = song(Default::default()).unwrap();
    let camera = Camera::framing(&rig.head, None);
    let err = play_window(PlayJob::new(rig, FrameSource::Neutral, camera)).unwrap_err();
    assert!(matches!(err, PlayError::NoDisplay(_)), "{err:?}");
    let msg = err.to_string();
    assert!(
        msg.contains("DISPLAY") && msg.contains("xvfb-run") && msg.contains("faplay render"),
        "{msg}"
    );
}

/// A sound that is always heard at one stream time, paused or not, and records what the
/// window told it.
struct StuckSound {
    at: f64,
    told: std::sync::Arc<std::sync::Mutex<Vec<String>>>,
}

impl faplay::player::SoundClock for StuckSound {
    fn time(&self, _now: std::time::Instant) -> f64 {
        self.at
    }
    fn period(&self) -> f64 {
        1.0
    }
    fn set_playing(&self, playing: bool, _now: std::time::Instant) {
        self.told.lock().unwrap().push(format!("playing {playing}"));
    }
    fn seek(&self, t: f64) {
        self.told.lock().unwrap().push(format!("seek {t}"));
    }
}

#[test]
fn the_window_shows_the_stream_time_its_sound_is_heard_at() {
    if ran_in_a_child_on_a_display("the_window_shows_the_stream_time_its_sound_is_heard_at") {
        return;
    }
    // The jaw opens only from 0.8 s to 0.92 s; the window closes after 3 frames, long before
    // its monotonic clock gets there, so an open jaw on screen is the sound's time.
    let heard = 0.86;
    let rig = song(Default::default()).unwrap();
    let camera = Camera::framing(&rig.head, Some(&rig.feature_points));
    let shot: PathBuf =
        std::env::temp_dir().join(format!("faplay_sound_clock_{}.png", std::process::id()));
    let told = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    let stream = FapStream {
        header: Some(FapHeader {
            version: "2.1".into(),
            name: "late jaw".into(),
            fps: 25.0,
            frame_count: 25,
        }),
        frames: (0..25)
            .map(|k| {
                let mut f = FapFrame::new(k);
                f.set_value(3, if (20..=23).contains(&k) { 600.0 } else { 0.0 });
                f
            })
            .collect(),
        warnings: vec![],
    };
    let timeline = Timeline::new(&stream, MaskedPolicy::Hold, false, None);
    let (open, closed) = (timeline.sample(heard), timeline.sample(0.0));
    let job = PlayJob {
        background: BACKGROUND,
        width: 256,
        height: 256,
        exit_after_frames: Some(3),
        screenshot: Some(shot.clone()),
        sound: Some(Box::new(StuckSound {
            at: heard,
            told: told.clone(),
        })),
        ..PlayJob::new(rig.clone(), FrameSource::File(timeline), camera)
    };
    play_window_stats(job).unwrap();
    assert_eq!(
        told.lock().unwrap().first().map(String::as_str),
        Some("playing true")
    );
    let shown = image::open(&shot).unwrap().to_rgba8();
    std::fs::remove_file(&shot).unwrap();
    let gpu = common::gpu();
    let settings = faplay::player::RenderSettings {
        width: 256,
        height: 256,
        camera,
        background: BACKGROUND,
    };
    let renderer =
        faplay::player::OffscreenRenderer::new(&gpu, &rig.head, &rig.fat, None, settings).unwrap();
    let differs = |a: &image::RgbaImage, b: &image::RgbaImage| {
        a.pixels()
            .zip(b.pixels())
            .filter(|(p, q)| (0..3).any(|i| (p[i] as i32 - q[i] as i32).abs() > 8))
            .count()
    };
    let (to_open, to_closed) = (
        differs(&shown, &renderer.render(&open).unwrap()),
        differs(&shown, &renderer.render(&closed).unwrap()),
    );
    println!("pixels off: {to_open} from the heard time's face, {to_closed} from t = 0");
    assert!(to_open * 20 < to_closed, "{to_open} vs {to_closed}");
}
