//! FAP 1 (viseme) and FAP 2 (expression) animate the bundled head, from files, live input and
//! `pose`, added to the low-level FAPs of the same frame.
mod common;

use faplay::fap::{FapStream, MaskedPolicy, Timeline, decode_all};
use faplay::mpeg4::fap_slot;
use faplay::rig::song;

/// A stream of one frame per (visemes, expression) entry: `viseme` selects FAP 1 with blend
/// 63 (all of it), `expression` FAP 2 at full intensity, `jaw` a low-level open_jaw.
fn stream(frames: &[(Option<u32>, Option<u32>, Option<f32>)]) -> FapStream {
    let mut text = format!("2.1 test 25 {}\n", frames.len());
    for (k, &(viseme, expression, jaw)) in frames.iter().enumerate() {
        let mut mask = vec!["0"; 68];
        let mut values = vec![k.to_string()];
        if let Some(v) = viseme {
            mask[0] = "1";
            values.extend([v.to_string(), "0".into(), "63".into(), "0".into()]);
        }
        if let Some(e) = expression {
            mask[1] = "1";
            values.extend([
                e.to_string(),
                "63".into(),
                "0".into(),
                "0".into(),
                "0".into(),
                "0".into(),
            ]);
        }
        if let Some(j) = jaw {
            mask[2] = "1";
            values.push(j.to_string());
        }
        text += &format!("{}\n{}\n", mask.join(" "), values.join(" "));
    }
    decode_all(text.as_bytes(), "test.fap").unwrap()
}

#[test]
fn p_b_m_closes_the_lips_and_an_open_vowel_opens_them() {
    let rig = song(Default::default()).unwrap();
    // Visemes 1 (p b m), 10 (A:), 12 (I), 14 (U), then none.
    let s = stream(&[
        (Some(1), None, None),
        (Some(10), None, None),
        (Some(12), None, None),
        (Some(14), None, None),
        (Some(0), None, None),
    ]);
    let frames = Timeline::new(&s, MaskedPolicy::Hold, false, None);
    let gaps: Vec<f32> = frames
        .values()
        .iter()
        .map(|v| common::lip_gap(&rig, v))
        .collect();
    let widest = gaps.iter().cloned().fold(0.0, f32::max);
    println!("inner-lip gaps: {gaps:?}");
    assert!(gaps[0] < 0.1 * widest, "p b m: {gaps:?}");
    assert!(gaps[1] > 0.5 * widest, "A: opens: {gaps:?}");
    assert!(
        gaps[1] > gaps[2] && gaps[1] > gaps[3],
        "A: opens widest: {gaps:?}"
    );
}

#[test]
fn a_viseme_adds_to_the_low_level_faps_of_its_frame() {
    let jaw = fap_slot("open_jaw").unwrap();
    let s = stream(&[(Some(10), None, Some(100.0)), (None, None, Some(100.0))]);
    let hold = faplay::fap::resolve(&s.frames, MaskedPolicy::Hold, false);
    let viseme_jaw = faplay::fap::HighLevel::faplay().visemes[10][jaw];
    assert_eq!(hold[0][jaw], 100.0 + viseme_jaw);
    // Held into the next frame like any FAP the mask leaves off; gone under --masked zero.
    assert_eq!(hold[1][jaw], 100.0 + viseme_jaw);
    let zero = faplay::fap::resolve(&s.frames, MaskedPolicy::Zero, false);
    assert_eq!(zero[1][jaw], 100.0);
}

#[test]
fn joy_raises_the_lip_corners_and_sadness_does_not() {
    let corner = fap_slot("raise_l_cornerlip").unwrap();
    let s = stream(&[
        (None, Some(1), None),
        (None, Some(2), None),
        (None, Some(0), None),
    ]);
    let v = faplay::fap::resolve(&s.frames, MaskedPolicy::Zero, false);
    assert!(v[0][corner] > 0.0, "joy {}", v[0][corner]);
    assert!(v[1][corner] <= 0.0, "sadness {}", v[1][corner]);
    assert!(v[2].iter().all(|&x| x == 0.0), "neutral changes nothing");
}

#[test]
fn live_input_plays_visemes_too() {
    use faplay::player::{FrameSource, LiveSource, Schedule, ServerOptions, SocketServer};
    use std::io::Write;
    let server =
        SocketServer::bind("127.0.0.1:0".parse().unwrap(), ServerOptions::default()).unwrap();
    let addr = server.local_addr();
    let mut player = faplay::player::Player::new(
        FrameSource::Live(LiveSource::new(server, MaskedPolicy::Hold, false)),
        Schedule::EveryInput,
    );
    let mut c = std::net::TcpStream::connect(addr).unwrap();
    writeln!(c, r#"{{"viseme": [10, 0, 63]}}"#).unwrap();
    let stop = std::sync::atomic::AtomicBool::new(false);
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(20);
    let due = loop {
        assert!(std::time::Instant::now() < deadline, "no frame arrived");
        if let faplay::player::Next::Frame(due) = player.next(
            std::time::Instant::now(),
            std::time::Duration::from_millis(50),
            &stop,
        ) {
            break due;
        }
    };
    let jaw = fap_slot("open_jaw").unwrap();
    assert_eq!(
        due.values[jaw],
        faplay::fap::HighLevel::faplay().visemes[10][jaw]
    );
}

#[test]
fn pose_shows_a_frames_viseme() {
    let dir = common::scratch("pose-viseme");
    let fap = dir.join("a.fap");
    let mut text = String::from("2.1 a 25 1\n");
    let mut mask = vec!["0"; 68];
    mask[0] = "1";
    text += &format!("{}\n0 10 0 63 0\n", mask.join(" "));
    std::fs::write(&fap, text).unwrap();
    let (open, neutral) = (dir.join("open.obj"), dir.join("neutral.obj"));
    common::faplay_ok(&[
        "pose",
        "--fap-file",
        fap.to_str().unwrap(),
        "-o",
        open.to_str().unwrap(),
    ]);
    common::faplay_ok(&["pose", "-o", neutral.to_str().unwrap()]);
    assert_ne!(
        std::fs::read(&open).unwrap(),
        std::fs::read(&neutral).unwrap(),
        "the viseme moved the face"
    );
}
