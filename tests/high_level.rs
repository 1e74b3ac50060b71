//! FAP 1 (viseme) and FAP 2 (expression) animate the bundled head, from files, live input and
//! `pose`, added to the low-level FAPs of the same frame.
use crate::common;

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

/// Song with visemes and expressions of its own, written as glTF morph targets and loaded back
/// as a user's head would be: its A: (viseme 10) is faplay's A: opened twice as wide, its joy
/// (expression 1) faplay's joy; it has no I (viseme 12).
fn head_with_own_visemes(dir: &std::path::Path) -> (faplay::rig::Rig, Vec<Vec<glam::Vec3>>) {
    use faplay::fat::{FaceDefMesh, pose_once};
    use faplay::mpeg4::Channel;
    let mut song = song(Default::default()).unwrap();
    let rest = pose_once(&song.head, &song.fat, &[0.0; faplay::mpeg4::NUM_CHANNELS]);
    let h = faplay::fap::HighLevel::faplay();
    let mut own = Vec::new();
    for (channel, faps, scale) in [
        (Channel::Viseme(10), h.visemes[10], 2.0),
        (Channel::Expression(1), h.expressions[1], 1.0),
    ] {
        let mut values = [0.0; faplay::mpeg4::NUM_CHANNELS];
        values[..68].copy_from_slice(&faps);
        let posed = pose_once(&song.head, &song.fat, &values);
        for (m, (p, r)) in posed.iter().zip(&rest).enumerate() {
            let moved: Vec<(u32, glam::Vec3)> = p
                .iter()
                .zip(r)
                .enumerate()
                .map(|(v, (p, r))| (v as u32, (*p - *r) * scale))
                .filter(|(_, d)| d.length() > 0.0)
                .collect();
            if !moved.is_empty() && m == song.skin {
                own.push(FaceDefMesh {
                    fap: channel.number(),
                    mesh: m,
                    interval_borders: vec![],
                    vertices: moved.iter().map(|x| x.0).collect(),
                    displacements: moved.iter().map(|x| x.1).collect(),
                });
            }
        }
    }
    let skin_own: Vec<Vec<glam::Vec3>> = {
        let mut out: Vec<Vec<glam::Vec3>> = rest.clone();
        for d in own.iter().filter(|d| d.fap == Channel::Viseme(10).number()) {
            for (k, &v) in d.vertices.iter().enumerate() {
                out[d.mesh][v as usize] += d.displacements[k];
            }
        }
        out
    };
    song.fat.meshes.extend(own);
    let glb = dir.join("own-visemes.glb");
    faplay::fat::write_gltf(&glb, &song.fat, &song.head, &song.feature_points).unwrap();
    let rig = faplay::rig::load_rig(
        &faplay::rig::RigRequest {
            head: Some(glb),
            ..Default::default()
        },
        &faplay::progress::no_progress,
    )
    .unwrap();
    (rig, skin_own)
}

#[test]
fn a_heads_own_viseme_morphs_play_fap_1_on_their_channel() {
    let dir = common::scratch("own-visemes");
    let (rig, want) = head_with_own_visemes(&dir);
    let h = rig.high_level();
    assert!(h.head_visemes[10] && h.head_expressions[1], "{h:?}");
    assert!(!h.head_visemes[12] && !h.head_visemes[1]);
    // Frame 0: all of its own A:. Frame 1: its A: and faplay's I, a third each way.
    let mut s = stream(&[(Some(10), None, None), (Some(10), None, None)]);
    s.frames[1].viseme.as_mut().unwrap().select2 = 12.0;
    s.frames[1].viseme.as_mut().unwrap().blend = 21.0;
    let tl = Timeline::new_with(&s, MaskedPolicy::Hold, false, None, &h);
    let own = faplay::mpeg4::Channel::Viseme(10).slot();
    let v = tl.values();
    assert_eq!(v[0][own], 1.0);
    assert!(
        v[0][..68].iter().all(|&x| x == 0.0),
        "no FAPs for its own A:"
    );
    assert!((v[1][own] - 1.0 / 3.0).abs() < 1e-6);
    let jaw = fap_slot("open_jaw").unwrap();
    let i_jaw = faplay::fap::HighLevel::faplay().visemes[12][jaw];
    assert!((v[1][jaw] - i_jaw * 2.0 / 3.0).abs() < 1e-3, "faplay's I");
    // The posed skin is its own table's displacement (the glb's morph target), to a
    // millionth of the head (the exporter leaves out smaller motion).
    let posed = faplay::fat::pose_once(&rig.head, &rig.fat, &v[0]);
    let tolerance = 1e-5 * rig.head.diagonal();
    let worst = posed[rig.skin]
        .iter()
        .zip(&want[rig.skin])
        .map(|(a, b)| a.distance(*b))
        .fold(0.0, f32::max);
    assert!(worst < tolerance, "{worst} > {tolerance}");
    // Twice faplay's A: opens the lips wider than faplay's A: on the same head.
    let faplay_a = Timeline::new(&s, MaskedPolicy::Hold, false, None).values()[0];
    let (mine, theirs) = (
        common::lip_gap(&rig, &v[0]),
        common::lip_gap(&rig, &faplay_a),
    );
    assert!(mine > 1.5 * theirs, "own A: {mine}, faplay's {theirs}");
}

#[test]
fn the_gpu_deforms_a_heads_own_viseme_channels_as_the_cpu_does() {
    use faplay::fat::{FatCsr, mesh_transforms, pose};
    use faplay::gpu::{Deformer, DeformerOptions};
    use faplay::mpeg4::Channel;
    let (rig, _) = head_with_own_visemes(&common::scratch("own-visemes-gpu"));
    let gpu = common::gpu();
    let csr = FatCsr::build(&rig.head, &rig.fat);
    let deformer = Deformer::new(&gpu, &rig.head, &csr, DeformerOptions::default()).unwrap();
    let mut values = common::fap_values(&[("open_jaw", 300.0)]);
    values[Channel::Viseme(10).slot()] = 0.7;
    values[Channel::Expression(1).slot()] = 0.4;
    let transforms = mesh_transforms(&rig.fat, rig.head.meshes.len(), &values);
    let (got, _) = deformer
        .deform_and_read(&gpu, &values, &transforms)
        .unwrap();
    let want = pose(&rig.head, &rig.fat, &csr, &values).concat();
    let worst = got
        .iter()
        .zip(&want)
        .map(|(g, c)| g.truncate().distance(*c))
        .fold(0.0, f32::max);
    assert!(
        worst < 1e-5 * rig.head.diagonal(),
        "GPU and CPU differ by {worst}"
    );
    // The channels moved something: without them the pose differs.
    values[Channel::Viseme(10).slot()] = 0.0;
    let without = pose(&rig.head, &rig.fat, &csr, &values).concat();
    let moved = want
        .iter()
        .zip(&without)
        .map(|(a, b)| a.distance(*b))
        .fold(0.0, f32::max);
    assert!(
        moved > 1e-3 * rig.head.diagonal(),
        "the viseme channel moved {moved}"
    );
}

#[test]
fn info_names_a_heads_own_visemes_and_export_keeps_them() {
    let dir = common::scratch("own-visemes-info");
    let (_, _) = head_with_own_visemes(&dir);
    let glb = dir.join("own-visemes.glb");
    let (code, out, err) = common::faplay_output(&["info", glb.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("the head's own tables (morph targets): viseme_aa, expression_joy"),
        "{out}"
    );
    // Written again (as `faplay export` does), the targets keep their names and amplitude 1.
    let again = dir.join("again.gltf");
    common::faplay_ok(&[
        "export",
        "--head",
        glb.to_str().unwrap(),
        "-o",
        again.to_str().unwrap(),
    ]);
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&again).unwrap()).unwrap();
    let extras = &doc["meshes"].as_array().unwrap().iter().find(|m| {
        m["extras"]["targetNames"]
            .as_array()
            .is_some_and(|n| n.iter().any(|n| n == "viseme_aa"))
    });
    let extras = &extras.expect("a mesh with viseme_aa")["extras"];
    let names = extras["targetNames"].as_array().unwrap();
    let k = names.iter().position(|n| n == "viseme_aa").unwrap();
    assert_eq!(extras["fapAmplitudes"][k], 1.0);
}
