//! The `faplay` binary end to end: info, pose, and clear one-line errors.
use crate::common;

use common::{repo, scratch};

/// `v` lines of an OBJ grouped by `o`.
fn obj_vertices(text: &str) -> Vec<(String, Vec<[f32; 3]>)> {
    let mut out: Vec<(String, Vec<[f32; 3]>)> = Vec::new();
    for line in text.lines() {
        if let Some(name) = line.strip_prefix("o ") {
            out.push((name.to_string(), Vec::new()));
        } else if let Some(v) = line.strip_prefix("v ") {
            let c: Vec<f32> = v.split_whitespace().map(|t| t.parse().unwrap()).collect();
            out.last_mut().unwrap().1.push([c[0], c[1], c[2]]);
        }
    }
    out
}

/// `dir/h.obj`: one triangle, no feature points.
fn one_triangle(dir: &std::path::Path) -> std::path::PathBuf {
    let path = dir.join("h.obj");
    std::fs::write(&path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    path
}

#[test]
fn info_describes_the_bundled_head() {
    let (code, out, err) = common::faplay_output(&["info"]);
    assert_eq!(code, 0, "{err}");
    for want in [
        "10 meshes, 6379 vertices",
        "song_head-FACES",
        "feature points 45 of 84",
        "declared    IRISD0 5.6643  ES0 35.3143",
        "ES0 32.7200",
        "n/a (needs 3.5, 9.15)",
        "66 FAPs",
        "tears       on song_head-FACES",
    ] {
        assert!(out.contains(want), "missing {want:?} in\n{out}");
    }
    // One tear row per FAP with a table on the skin: FAP 3 among them, with its figures.
    let row = out
        .lines()
        .find(|l| l.trim_start().starts_with("3  open_jaw"))
        .unwrap_or_else(|| panic!("no tear row for FAP 3 in\n{out}"));
    assert_eq!(row.split_whitespace().count(), 7, "{row}");
}

#[test]
fn info_describes_every_shipped_stream() {
    for dir in ["fap_streams/song", "fap_streams/xface"] {
        for e in std::fs::read_dir(repo(dir)).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "fap") {
                let (code, out, err) = common::faplay_output(&["info", p.to_str().unwrap()]);
                assert_eq!(code, 0, "{}: {err}", p.display());
                assert!(
                    out.contains("fps         25") && out.contains("FAPs used"),
                    "{out}"
                );
            }
        }
    }
    let (_, out, _) = common::faplay_output(&[
        "info",
        repo("fap_streams/song/basic_emotion.fap").to_str().unwrap(),
    ]);
    assert!(
        out.contains("frames      13 (header says 13)") && out.contains("duration    0.480 s"),
        "{out}"
    );
    assert!(out.contains(" 4 lower_t_midlip"), "{out}");
}

#[test]
fn regression_fp_accepted_two_sided_and_ignored_it() {
    // `--two-sided` came with the view options, so `fp` (which always draws open meshes
    // two-sided) took it and did nothing. It is offered only where it acts.
    let (code, _, err) = common::faplay_output(&["fp", "--auto", "x.obj", "--two-sided"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--two-sided"), "{err}");
    for command in ["render", "play", "say"] {
        let (_, help, _) = common::faplay_output(&[command, "--help"]);
        assert!(help.contains("--two-sided"), "{command} --help: {help}");
    }
}

#[test]
fn neutral_pose_writes_every_vertex_of_the_file_in_order() {
    let dir = scratch("neutral");
    let out = dir.join("n.obj");
    let (code, _, err) = common::faplay_output(&["pose", "-o", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let got = obj_vertices(&std::fs::read_to_string(&out).unwrap());
    let head = faplay::rig::song(Default::default()).unwrap().head;
    assert_eq!(got.len(), head.meshes.len());
    for ((name, vs), mesh) in got.iter().zip(&head.meshes) {
        assert_eq!(name, &mesh.name);
        assert_eq!(vs.len(), mesh.positions.len());
        for (a, b) in vs.iter().zip(&mesh.positions) {
            assert_eq!(
                *a,
                b.to_array(),
                "{name}: the neutral pose is the file's own coordinates, exactly"
            );
        }
    }
}

#[test]
fn pose_takes_a_stream_frame_with_masked_faps_held_and_overrides() {
    let dir = scratch("pose-frame");
    let stream = repo("fap_streams/song/basic_emotion.fap");
    let pose = |extra: &[&str], name: &str| {
        let out = dir.join(name);
        let mut args = vec![
            "pose",
            "--fap-file",
            stream.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let (code, _, err) = common::faplay_output(&args);
        assert_eq!(code, 0, "{err}");
        obj_vertices(&std::fs::read_to_string(out).unwrap())
    };
    let f2 = pose(&["--frame", "2"], "f2.obj");
    let f2_jaw = pose(&["--frame", "2", "--fap", "open_jaw=400"], "f2j.obj");
    let f2_zero = pose(&["--frame", "2", "--masked", "zero"], "f2z.obj");
    let chin = |o: &Vec<(String, Vec<[f32; 3]>)>| o[0].1[23];
    assert!(
        chin(&f2_jaw)[1] < chin(&f2)[1] - 1.0,
        "--fap overrides drop the chin"
    );
    assert_eq!(f2.len(), 10);
    // basic_emotion frame 2 masks the brow FAPs (31-38) it set in frame 1: hold keeps them.
    let brow = |o: &Vec<(String, Vec<[f32; 3]>)>| o[0].1[886];
    assert_ne!(
        brow(&f2),
        brow(&f2_zero),
        "the brow FAPs of frame 1, masked in frame 2: held vs zero"
    );
}

#[test]
fn errors_are_one_line_with_a_nonzero_exit_and_never_a_panic() {
    let dir = scratch("errors");
    let bad_fap = dir.join("bad.fap");
    std::fs::write(&bad_fap, "2.1 x 25 1\n0 0 1\n0 5\n").unwrap();
    let bad_fp = one_triangle(&dir);
    let out = dir.join("o.obj");
    let o = out.to_str().unwrap();
    let song_stream = repo("fap_streams/song/basic_emotion.fap");
    let cases: Vec<(Vec<&str>, i32, &str)> = vec![
        (vec!["info", bad_fap.to_str().unwrap()], 3, "bad.fap:2: "),
        (
            vec!["pose", "--fap", "smile=3", "-o", o],
            2,
            "\"smile\" is no MPEG-4 FAP",
        ),
        (
            vec!["pose", "--fap-file", bad_fap.to_str().unwrap(), "-o", o],
            3,
            "expected 68",
        ),
        (
            vec!["pose", "--head", bad_fp.to_str().unwrap(), "-o", o],
            3,
            "no feature points",
        ),
        (
            vec!["pose", "--head", "/nonexistent/x.glb", "-o", o],
            3,
            "x.glb",
        ),
        (
            vec![
                "pose",
                "--fap-file",
                song_stream.to_str().unwrap(),
                "--frame",
                "99",
                "-o",
                o,
            ],
            2,
            "13 frames",
        ),
        (
            vec!["info", "README.md"],
            2,
            "expected a .fap stream or a head",
        ),
    ];
    for (args, code, want) in cases {
        let (c, _, err) = common::faplay_output(&args);
        assert_eq!(c, code, "{args:?}: {err}");
        assert!(
            err.starts_with("error: ") && err.contains(want),
            "{args:?}: {err}"
        );
        assert_eq!(
            err.trim_end().lines().count(),
            1,
            "{args:?}: one line, got {err}"
        );
        assert!(!err.contains("panicked"));
    }
    assert!(!out.exists(), "nothing was written on error");
}

/// `faplay pose --head H --fat T --fap 3=500` into `dir/posed.obj`, read back.
fn pose_jaw_open(
    dir: &std::path::Path,
    head: &std::path::Path,
    fat: &std::path::Path,
) -> Vec<(String, Vec<[f32; 3]>)> {
    let out = dir.join("posed.obj");
    let (code, _, err) = common::faplay_output(&[
        "pose",
        "--head",
        head.to_str().unwrap(),
        "--fat",
        fat.to_str().unwrap(),
        "--fap",
        "3=500",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    obj_vertices(&std::fs::read_to_string(&out).unwrap())
}

/// Song's skin written as a user's OBJ (`face.obj`, one mesh `face`), and its feature points
/// on that mesh as sidecar entries still to be written.
fn song_skin_as_user_head(
    dir: &std::path::Path,
) -> (
    faplay::rig::Rig,
    std::path::PathBuf,
    serde_json::Map<String, serde_json::Value>,
) {
    let rig = faplay::rig::song(Default::default()).unwrap();
    let skin = &rig.head.meshes[0];
    let mut obj = String::from("o face\n");
    for p in &skin.positions {
        obj += &format!("v {} {} {}\n", p.x, p.y, p.z);
    }
    for t in &skin.triangles {
        obj += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    let head_path = dir.join("face.obj");
    std::fs::write(&head_path, obj).unwrap();
    let mut fps = serde_json::Map::new();
    for (label, sp) in &rig.feature_points.points {
        if sp.mesh == 0 {
            fps.insert(
                label.to_string(),
                serde_json::json!({"mesh": "face", "vertex": sp.nearest_vertex(&rig.head)}),
            );
        }
    }
    (rig, head_path, fps)
}

#[test]
fn a_user_head_with_a_sidecar_and_a_fat_json_poses() {
    // A user's OBJ head: Song's skin written out, feature points as a sidecar, FAT as JSON.
    let dir = scratch("user-head");
    let (rig, head_path, fps) = song_skin_as_user_head(&dir);
    let skin = &rig.head.meshes[0];
    std::fs::write(
        faplay::head::sidecar_path(&head_path),
        serde_json::json!({"feature_points": fps}).to_string(),
    )
    .unwrap();
    let user = faplay::head::load_head(&head_path).unwrap().head;
    let mut fat = rig.fat.clone();
    fat.meshes.retain(|d| d.mesh == 0);
    fat.transforms.clear();
    let fat_path = dir.join("face.fat.json");
    faplay::fat::write_fat_json(&fat_path, &fat, &user).unwrap();
    let got = pose_jaw_open(&dir, &head_path, &fat_path);
    let drop = 0.6 * 500.0 * 13.9485 / 1024.0;
    assert!((got[0].1[23][1] - (skin.positions[23].y - drop)).abs() < 1e-3);
    let (code, info, _) = common::faplay_output(&["info", head_path.to_str().unwrap()]);
    assert_eq!(code, 0);
    // Without --fat the head would be cloned from Song, which needs the FAPU points: this
    // sidecar (Song's own points) lacks 9.15, and info says so.
    assert!(
        info.contains("not animatable") && info.contains("cloning FATs") && info.contains("9.15"),
        "{info}"
    );
    assert!(info.contains("1 meshes, 2916 vertices"), "{info}");
}

#[test]
fn a_user_head_without_fats_is_cloned_from_the_bundled_head() {
    // Song's skin as a user's OBJ with a sidecar of its points plus a 9.15 (between the
    // nostrils) so its FAPU can be computed: `clone` writes FATs, `pose` and `render` use them.
    let dir = scratch("clone-cli");
    let (rig, head_path, mut fps) = song_skin_as_user_head(&dir);
    let skin = &rig.head.meshes[0];
    for (label, sp) in &rig.feature_points.points {
        if sp.mesh != 0 {
            // The eyes' pupils, on the skin's surface in front of the eyeballs.
            fps.insert(
                label.to_string(),
                serde_json::json!(sp.position(&rig.head).to_array()),
            );
        }
    }
    let (a, b) = (
        rig.feature_points.position("9.1", &rig.head).unwrap(),
        rig.feature_points.position("9.2", &rig.head).unwrap(),
    );
    fps.insert("9.15".into(), serde_json::json!(((a + b) * 0.5).to_array()));
    std::fs::write(
        faplay::head::sidecar_path(&head_path),
        serde_json::json!({"feature_points": fps}).to_string(),
    )
    .unwrap();
    let fat_path = dir.join("face.fat.json");
    let (code, _, err) = common::faplay_output(&[
        "clone",
        "--head",
        head_path.to_str().unwrap(),
        "-o",
        fat_path.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("wrote") && fat_path.exists(), "{err}");
    let got = pose_jaw_open(&dir, &head_path, &fat_path);
    assert!(
        got[0].1[23][1] < skin.positions[23].y - 1.0,
        "the cloned open_jaw drops the chin"
    );
    assert!(
        (got[0].1[886][1] - skin.positions[886].y).abs() < 1e-3,
        "and leaves the brow"
    );
    // Load-time cloning: render straight from the head.
    let frames = dir.join("frames");
    let stream = repo("fap_streams/song/7_basic_emotion.fap");
    let (code, _, err) = common::faplay_output(&[
        "render",
        stream.to_str().unwrap(),
        "--head",
        head_path.to_str().unwrap(),
        "-o",
        frames.to_str().unwrap(),
        "--size",
        "64x64",
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(faplay::player::existing_frames(&frames), 7);
    // The motion through the back-mapping G, for a head that is a warp of the source: every
    // command that clones takes it; an unknown way is refused by name.
    let clone_with = |flags: &[&str], out: &std::path::Path| {
        let head = head_path.to_str().unwrap();
        let mut args = vec!["clone", "--head", head];
        args.extend_from_slice(flags);
        args.extend(["-o", out.to_str().unwrap()]);
        common::faplay_output(&args)
    };
    let through_g = dir.join("face-g.fat.json");
    for (motion, expect) in [("difference", 0), ("sideways", 2)] {
        let (code, _, err) = clone_with(&["--motion", motion], &through_g);
        assert_eq!(code, expect, "--motion {motion}: {err}");
        assert!(expect == 0 || err.contains("sideways"), "{err}");
    }
    // Through G (fitted with smoothing, so not the identity even here) the tables differ from
    // the default's, per FAPU: the flag reached the clone.
    let read = |p: &std::path::Path| std::fs::read_to_string(p).unwrap();
    assert_ne!(read(&through_g), read(&fat_path));
    // Every fold kept, for the same kind of head: accepted by `clone` (that it reaches the
    // clone is the unit test `keep_folds_turns_the_unfolding_off`).
    let folded = dir.join("face-folds.fat.json");
    let (code, _, err) = clone_with(&["--motion", "difference", "--keep-folds"], &folded);
    assert_eq!(code, 0, "--keep-folds: {err}");
    // The correspondence from the surface fit: other tables than the mapping's.
    let fitted = dir.join("face-fit.fat.json");
    let (code, _, err) = clone_with(&["--fit-surface"], &fitted);
    assert_eq!(code, 0, "--fit-surface: {err}");
    assert_ne!(read(&fitted), read(&fat_path));
}

/// `--force` replaces an output by renaming a finished temporary file over it (a new inode),
/// never by rewriting it in place, so an interrupted run cannot leave half a file where a
/// good one was; and no temporary is left behind.
#[test]
fn outputs_are_replaced_by_rename_never_rewritten_in_place() {
    use std::os::unix::fs::MetadataExt;
    let dir = scratch("rename");
    let inode = |p: &std::path::Path| std::fs::metadata(p).unwrap().ino();
    let frames = dir.join("frames");
    let (obj, json, glb) = (dir.join("o.obj"), dir.join("f.json"), dir.join("f.glb"));
    let cases: Vec<(Vec<&str>, std::path::PathBuf)> = vec![
        (vec!["pose", "-o", obj.to_str().unwrap()], obj.clone()),
        (vec!["export", "-o", json.to_str().unwrap()], json.clone()),
        (vec!["export", "-o", glb.to_str().unwrap()], glb.clone()),
        (
            vec!["render", "-o", frames.to_str().unwrap(), "--size", "16x16"],
            frames.join("000000.png"),
        ),
    ];
    for (args, file) in cases {
        let (code, _, err) = common::faplay_output(&args);
        assert_eq!(code, 0, "{args:?}: {err}");
        let first = inode(&file);
        let (code, _, err) = common::faplay_output(&[args.as_slice(), &["--force"]].concat());
        assert_eq!(code, 0, "{args:?} --force: {err}");
        assert_ne!(
            inode(&file),
            first,
            "{args:?}: {} rewritten in place",
            file.display()
        );
    }
    let leftovers: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .chain(std::fs::read_dir(&frames).unwrap())
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("partial"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn a_head_without_points_renders_neutral_with_a_warning_but_does_not_pose() {
    let dir = scratch("no-points");
    let head = one_triangle(&dir);
    let frames = dir.join("frames");
    let stream = repo("fap_streams/song/basic_emotion.fap");
    let (s, h, f) = (
        stream.to_str().unwrap(),
        head.to_str().unwrap(),
        frames.to_str().unwrap(),
    );
    let small = ["--size", "16x16", "--frames", "2"];
    let (code, _, err) =
        common::faplay_output(&[&["render", s, "--head", h, "-o", f], &small[..]].concat());
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("no feature points")
            && err.contains("h.obj.fp.json")
            && err.contains("shown neutral"),
        "{err}"
    );
    assert!(frames.join("000001.png").exists());
    let o = dir.join("o.obj");
    let (code, _, err) = common::faplay_output(&["pose", "--head", h, "-o", o.to_str().unwrap()]);
    assert_eq!(code, 3, "pose still needs points: {err}");
}

#[test]
fn info_reports_how_far_each_point_given_as_a_position_was_snapped() {
    let dir = scratch("snap-report");
    let head = repo("assets/ict-facekit/generic_neutral_mesh.obj");
    // The shipped sidecar with 2.1 given one unit in front of the chin (12 % of ES0 off the
    // curved surface).
    let text = std::fs::read_to_string(repo("assets/ict-facekit/generic_neutral_mesh.obj.fp.json"))
        .unwrap()
        .replace(
            "\"2.1\": {\n   \"mesh\": \"generic_neutral_mesh\",\n   \"vertex\": 966\n  }",
            "\"2.1\": [0.0, -7.5671, 11.432]",
        );
    assert!(text.contains("[0.0, -7.5671, 11.432]"));
    let fp = dir.join("h.fp.json");
    std::fs::write(&fp, text).unwrap();
    let (code, out, err) =
        common::faplay_output(&["info", head.to_str().unwrap(), "--fp", fp.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("snapped     3 points given as positions (ES0 6.5073; ! beyond 10 % of ES0"),
        "{out}"
    );
    assert!(
        out.contains("!2.1   0.7668 ( 11.8 %) onto the skin"),
        "{out}"
    );
    assert!(
        out.contains(" 3.5 ") && out.contains("onto the left eyeball"),
        "{out}"
    );
    assert!(
        err.contains("feature point 2.1 was 0.767 units (12 % of ES0)"),
        "{err}"
    );
}
