//! Feature points placed automatically: the real MediaPipe models on small ray-cast renders
//! of heads whose points are known, the CLI's `fp --auto`, placement at load time with its
//! cache, and a head with no face.
#![cfg(feature = "auto-points")]

use crate::common;
use crate::testkit;

use common::{repo, scratch};
use faplay::head::{FeaturePoints, Head, Mesh, feature_points_from_json, load_head};
use faplay::landmarks::{FaceModels, PlaceError};
use faplay::rig::auto_feature_points;
use glam::{Mat3, Vec3};
use std::path::Path;
use std::sync::OnceLock;

fn models() -> &'static FaceModels {
    static MODELS: OnceLock<FaceModels> = OnceLock::new();
    MODELS.get_or_init(|| FaceModels::load().expect("the bundled models load"))
}

fn ict() -> (Head, FeaturePoints) {
    let path = repo("assets/ict-facekit/generic_neutral_mesh.obj");
    let head = load_head(&path).unwrap().head;
    let text = std::fs::read_to_string(repo("assets/ict-facekit/generic_neutral_mesh.obj.fp.json"))
        .unwrap();
    let truth = feature_points_from_json(&text, "ict", &head)
        .unwrap()
        .points;
    (head, truth)
}

/// Errors of every placed point that the truth has, in % of the truth's ES0.
fn errors(head: &Head, placed: &FeaturePoints, truth: &FeaturePoints) -> Vec<(String, f32)> {
    let es0 = truth
        .position("3.5", head)
        .unwrap()
        .distance(truth.position("3.6", head).unwrap());
    placed
        .points
        .iter()
        .filter_map(|(l, sp)| {
            let t = truth.points.get(l)?;
            let d = sp.position(head).distance(t.position(head));
            Some((l.to_string(), 100.0 * d / es0))
        })
        .collect()
}

fn median(mut v: Vec<f32>) -> f32 {
    v.sort_by(f32::total_cmp);
    v[v.len() / 2]
}

#[test]
fn ict_points_land_near_the_hand_checked_ones() {
    let (head, truth) = ict();
    let auto = auto_feature_points(&head, models()).unwrap();
    let e = errors(&head, &auto.loaded.points, &truth);
    assert!(
        e.len() >= 35,
        "{} of the truth's points placed: {e:?}",
        e.len()
    );
    // NOTE: the goal is a 4 % median and 20 % at most; the test bounds are looser so
    // that it catches a broken stage (a swapped side, a wrong table row, a lost view), not
    // the benchmark's last percent.
    let m = median(e.iter().map(|x| x.1).collect());
    assert!(m < 8.0, "median {m:.1} % ES0: {e:?}");
    let worst = e.iter().max_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
    assert!(worst.1 < 35.0, "{worst:?} of {e:?}");
    assert!(auto.not_placed.iter().any(|l| l.to_string() == "11.4"));
}

/// The nostrils and the nose's bottom (9.1, 9.2, 9.15), the upper lip's inner contour and
/// outer midpoints (2.2, 2.6, 2.7, 8.5, 8.6) and the upper lids' middles (3.1, 3.2) come from
/// the bundled ICT head fitted onto the target: a front view sees them from below, behind and
/// along the lip's front, or where the lid contour and the lid's surface disagree. On a head
/// that is not ICT's (a Surrey Face Model identity) `bench fp` measured 1–6.2 % of ES0 for
/// them, against 6–14 % from the landmarks alone (2.6: 8, 9.1: 14); the bound sits between.
#[test]
fn the_nose_upper_lip_and_upper_lid_points_come_from_the_template_fit_and_land_near_the_truth_off_ict()
 {
    let model = testkit::SfmModel::read(&repo("assets/eos-sfm/sfm_shape_3448.bin")).unwrap();
    let head = model.head(&model.identity(&[1.5, -1.0, 0.5])).unwrap();
    let truth = testkit::sfm_feature_points(&head).unwrap();
    let auto = auto_feature_points(&head, models()).unwrap();
    assert_eq!(
        auto.sidecar.matches("template:ICT-FaceKit").count(),
        faplay::rig::FROM_TEMPLATE.len(),
        "{}",
        auto.sidecar
    );
    let e = errors(&head, &auto.loaded.points, &truth);
    for label in faplay::rig::FROM_TEMPLATE {
        let (_, err) = e.iter().find(|(l, _)| l == label).expect("placed");
        assert!(*err < 7.0, "{label}: {err:.1} % ES0 ({e:?})");
    }
}

/// A head turned to face +x with +z up: found by probing, and the points come back in the
/// file's own (turned) coordinates.
#[test]
fn a_turned_head_is_found_and_its_points_stay_in_its_own_frame() {
    let (mut head, truth) = ict();
    // Face +z → +x, up +y → +z.
    let turn = Mat3::from_cols(Vec3::Y, Vec3::Z, Vec3::X);
    assert_eq!(turn * Vec3::Z, Vec3::X);
    assert_eq!(turn * Vec3::Y, Vec3::Z);
    for m in &mut head.meshes {
        for p in &mut m.positions {
            *p = turn * *p;
        }
    }
    let auto = auto_feature_points(&head, models()).unwrap();
    let e = errors(&head, &auto.loaded.points, &truth);
    let m = median(e.iter().map(|x| x.1).collect());
    assert!(m < 8.0, "median {m:.1} % ES0: {e:?}");
}

#[test]
fn a_sphere_has_no_face() {
    let sphere = sphere(1.0, 24);
    match auto_feature_points(&sphere, models()) {
        Err(PlaceError::NoFace { .. }) => {}
        other => panic!("{:?}", other.map(|a| a.loaded.points.points.len())),
    }
}

fn sphere(r: f32, n: usize) -> Head {
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    for i in 0..=n {
        let th = std::f32::consts::PI * i as f32 / n as f32;
        for j in 0..2 * n {
            let ph = std::f32::consts::PI * j as f32 / n as f32;
            positions.push(r * Vec3::new(th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin()));
        }
    }
    let w = 2 * n as u32;
    for i in 0..n as u32 {
        for j in 0..w {
            let (a, b) = (i * w + j, i * w + (j + 1) % w);
            let (c, d) = (a + w, b + w);
            triangles.push([a, c, b]);
            triangles.push([b, c, d]);
        }
    }
    Head {
        source: "sphere".into(),
        meshes: vec![Mesh::new("sphere", positions, triangles)],
    }
}

fn write_sphere_obj(path: &Path) {
    let s = sphere(1.0, 16);
    let mut text = String::new();
    for p in &s.meshes[0].positions {
        text += &format!("v {} {} {}\n", p.x, p.y, p.z);
    }
    for t in &s.meshes[0].triangles {
        text += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    std::fs::write(path, text).unwrap();
}

fn faplay_with_cache(cache: &Path, args: &[&str]) -> (i32, String, String) {
    let out = common::faplay()
        .env("FAPLAY_CACHE", cache)
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn fp_auto_writes_a_sidecar_the_reader_reads_and_keeps_a_users_file() {
    let dir = scratch("fp-auto");
    let head = dir.join("ict.obj");
    std::fs::copy(repo("assets/ict-facekit/generic_neutral_mesh.obj"), &head).unwrap();
    let h = head.to_str().unwrap();
    let cache = dir.join("cache");
    let (code, out, err) = faplay_with_cache(&cache, &["fp", h, "--auto"]);
    assert_eq!(code, 0, "{err}");
    let sidecar = dir.join("ict.obj.fp.json");
    assert!(out.contains("feature points placed"), "{out}");
    let text = std::fs::read_to_string(&sidecar).unwrap();
    assert!(
        text.contains("\"method\"") && text.contains("\"confidence\""),
        "{text}"
    );
    let loaded = load_head(&head).unwrap().head;
    let back = feature_points_from_json(&text, "sidecar", &loaded).unwrap();
    assert!(back.points.points.len() >= 35);
    // Never over a file the user has: again without --force is refused, the file unchanged.
    let (code, _, err) = faplay_with_cache(&cache, &["fp", h, "--auto"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("exists"), "{err}");
    assert_eq!(std::fs::read_to_string(&sidecar).unwrap(), text);
    // Without --auto it is the editor, which needs a display: without one it says so at once
    // (exit 2) rather than loading the head first.
    let out = common::faplay()
        .env("FAPLAY_CACHE", &cache)
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .args(["fp", h])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("no display"), "{err}");
}

#[test]
fn no_face_found_exits_3_and_render_of_a_faceless_head_stays_neutral() {
    let dir = scratch("fp-sphere");
    let head = dir.join("ball.obj");
    write_sphere_obj(&head);
    let h = head.to_str().unwrap();
    let cache = dir.join("cache");
    let (code, _, err) = faplay_with_cache(&cache, &["fp", h, "--auto"]);
    assert_eq!(code, 3, "{err}");
    assert!(err.contains("no face found"), "{err}");
    let o = dir.join("o.obj");
    let (code, _, err) =
        faplay_with_cache(&cache, &["pose", "--head", h, "-o", o.to_str().unwrap()]);
    assert_eq!(code, 3, "{err}");
    assert!(err.contains("no face found"), "{err}");
}

/// Song widened 1.1× and written as OBJ: no sidecar, no FDP.
fn write_widened_song(path: &Path) {
    let song = faplay::rig::song(Default::default()).unwrap().head;
    let warped: Vec<Vec<Vec3>> = song
        .meshes
        .iter()
        .map(|m| {
            m.head_positions()
                .iter()
                .map(|p| Vec3::new(1.1 * p.x, p.y, p.z))
                .collect()
        })
        .collect();
    let mut f = std::fs::File::create(path).unwrap();
    faplay::head::write_obj(&mut f, &song, &warped).unwrap();
}

/// The "done when": a head file that comes with nothing else renders a stream, the
/// points are placed once, said so on stderr, cached by content, and read back next time;
/// nothing is written beside the head.
#[test]
fn render_places_points_on_a_bare_head_once_and_reads_them_back() {
    let dir = scratch("render-auto");
    let head = dir.join("song-warped.obj");
    write_widened_song(&head);
    let frames = dir.join("frames");
    let cache = dir.join("cache");
    let args = [
        "render",
        repo("fap_streams/xface/joy.fap").to_str().unwrap(),
        "--head",
        head.to_str().unwrap(),
        "-o",
        frames.to_str().unwrap(),
        "--size",
        "32x32",
        "--frames",
        "2",
    ]
    .map(String::from);
    let args: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
    let (code, _, err) = faplay_with_cache(&cache, &args);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("placed") && err.contains("automatically"),
        "{err}"
    );
    assert!(frames.join("000001.png").exists());
    // One placement; beside it the renderer's answer of which backs are hidden.
    let cached: Vec<_> = std::fs::read_dir(cache.join("feature-points"))
        .unwrap()
        .collect();
    assert_eq!(cached.len(), 1, "{cached:?}");
    assert!(!dir.join("song-warped.obj.fp.json").exists());
    std::fs::remove_dir_all(&frames).unwrap();
    let (code, _, err) = faplay_with_cache(&cache, &args);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("placed automatically before"), "{err}");
}

/// Regression: the sidecar `fp --auto` writes was read as hand-placed points, so the same
/// points cloned without the smoothing placed points get (`rig::PLACED_POINTS_SMOOTHING`),
/// unlike when they were placed at load. A point whose method is gone (the editor drops it
/// when the point is moved) is the user's; once most are, so is the file.
#[test]
fn regression_points_fp_auto_wrote_cloned_unlike_the_same_points_placed_at_load() {
    let dir = scratch("fp-auto-clone");
    let head = dir.join("song-warped.obj");
    write_widened_song(&head);
    let h = head.to_str().unwrap();
    let cache = dir.join("cache");
    let clone = |name: &str| {
        let out = dir.join(name);
        let (code, _, err) =
            faplay_with_cache(&cache, &["clone", "--head", h, "-o", out.to_str().unwrap()]);
        assert_eq!(code, 0, "{err}");
        out
    };
    let at_load = clone("at-load.fat.json");
    let (code, _, err) = faplay_with_cache(&cache, &["fp", h, "--auto"]);
    assert_eq!(code, 0, "{err}");
    let from_sidecar = clone("sidecar.fat.json");
    // The same points, the first `n` said to be placed by hand.
    let sidecar = dir.join("song-warped.obj.fp.json");
    let placed: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&sidecar).unwrap()).unwrap();
    let count = placed["feature_points"].as_object().unwrap().len();
    let by_hand = |n: usize, name: &str| {
        let mut json = placed.clone();
        let points = json["feature_points"].as_object_mut().unwrap();
        for p in points.values_mut().take(n) {
            p.as_object_mut().unwrap().remove("method").unwrap();
        }
        std::fs::write(&sidecar, serde_json::to_string_pretty(&json).unwrap()).unwrap();
        clone(name)
    };
    let one_by_hand = by_hand(1, "one-by-hand.fat.json");
    let most_by_hand = by_hand(count / 2 + 1, "most-by-hand.fat.json");

    let loaded = load_head(&head).unwrap().head;
    let values = common::fap_values(&[("open_jaw", 600.0), ("stretch_l_cornerlip", 300.0)]);
    let posed = |path: &Path| {
        let fat = faplay::fat::read_fat_json(path, &loaded).unwrap();
        faplay::fat::pose_once(&loaded, &fat, &values)
    };
    let (a, b) = (posed(&at_load), posed(&from_sidecar));
    let (one, most) = (posed(&one_by_hand), posed(&most_by_hand));
    let apart = |x: &[Vec<Vec3>], y: &[Vec<Vec3>]| {
        x.iter()
            .flatten()
            .zip(y.iter().flatten())
            .map(|(p, q)| p.distance(*q))
            .fold(0.0f32, f32::max)
    };
    let diagonal = loaded.diagonal();
    // NOTE: the sidecar rounds positions to 7 digits and finds their triangles again, so the
    // two placements differ by a hair, not by a smoothing.
    assert!(
        apart(&a, &b) < 1e-3 * diagonal,
        "placed at load and read from fp --auto's sidecar: {} apart (diagonal {diagonal})",
        apart(&a, &b)
    );
    assert!(
        apart(&a, &one) < 1e-3 * diagonal,
        "one point put right by hand, the rest placed: {} apart",
        apart(&a, &one)
    );
    assert!(
        apart(&a, &most) > 10.0 * apart(&a, &b).max(1e-5 * diagonal),
        "points placed mostly by hand clone as given: {} against {}",
        apart(&a, &most),
        apart(&a, &b)
    );
}
