//! Feature points you can trust: snapped onto their own part, checked, read from Xface FDPs
//! made for any head file.
use crate::common;

use common::{repo, scratch};
use faplay::geometry::connected_components;
use faplay::head::{
    FeaturePoints, Head, Label, feature_points_from_json, load_head, read_feature_points,
    sidecar_path,
};
use faplay::rig::{FatOrigin, Rig, RigRequest, load_rig, song};
use glam::{Mat4, Vec3};
use std::path::{Path, PathBuf};

fn label(s: &str) -> Label {
    Label::parse(s).unwrap()
}

/// The connected piece (its smallest vertex) a point lies on, for a one-mesh head.
fn piece(head: &Head, fps: &FeaturePoints, l: &str, pieces: &[u32]) -> u32 {
    let sp = fps.points[&label(l)];
    pieces[head.meshes[0].triangles[sp.triangle as usize][0] as usize]
}

/// The bundled ICT-FaceKit neutral head and its hand-checked vertex-exact points.
fn ict_neutral() -> (Head, FeaturePoints) {
    let path = repo("assets/ict-facekit/generic_neutral_mesh.obj");
    let head = load_head(&path).unwrap().head;
    let exact = read_feature_points(&sidecar_path(&path), &head)
        .unwrap()
        .points;
    (head, exact)
}

#[test]
fn ict_lids_given_between_the_lids_snap_onto_the_lids_and_pupils_onto_the_eyeballs() {
    let (head, exact) = ict_neutral();
    let at = |l: &str| exact.position(l, &head).unwrap();
    // Every point as a landmark tool gives it, a bare position; each lid point a quarter of
    // the way towards the opposite lid: in the eye's opening, in front of the iris.
    let given = |l: &Label| -> Vec3 {
        let opposite = match l.to_string().as_str() {
            "3.1" => "3.3",
            "3.3" => "3.1",
            "3.2" => "3.4",
            "3.4" => "3.2",
            _ => return exact.points[l].position(&head),
        };
        let s = l.to_string();
        at(&s).lerp(at(opposite), 0.25)
    };
    let mut json: serde_json::Map<String, serde_json::Value> = exact
        .points
        .keys()
        .map(|l| (l.to_string(), serde_json::json!(given(l).to_array())))
        .collect();
    // The bottom of the upper teeth given between the lips, where the lips are nearest.
    let between_lips = at("2.2").lerp(at("2.3"), 0.5);
    json.insert("9.10".into(), serde_json::json!(between_lips.to_array()));
    let text = serde_json::json!({ "feature_points": json }).to_string();
    let mut loaded = feature_points_from_json(&text, "landmarks.fp.json", &head).unwrap();
    let nearest = loaded.points.clone();
    let notes = faplay::rig::snap_to_parts(&head, &mut loaded.points, &loaded.given);
    assert!(notes.is_empty(), "{notes:?}");
    let snapped = &loaded.points;

    let pieces = connected_components(head.meshes[0].positions.len(), &head.meshes[0].triangles);
    let skin = piece(&head, &exact, "2.1", &pieces);
    let es0 = at("3.5").distance(at("3.6"));
    for (lid, other) in [
        ("3.1", "3.3"),
        ("3.3", "3.1"),
        ("3.2", "3.4"),
        ("3.4", "3.2"),
    ] {
        let before = nearest.position(lid, &head).unwrap();
        let after = snapped.position(lid, &head).unwrap();
        eprintln!(
            "{lid}: nearest surface {:.3} from the lid vertex ({:.1} % ES0), on its part {:.3} ({:.1} % ES0)",
            before.distance(at(lid)),
            100.0 * before.distance(at(lid)) / es0,
            after.distance(at(lid)),
            100.0 * after.distance(at(lid)) / es0
        );
        assert_ne!(
            piece(&head, &nearest, lid, &pieces),
            skin,
            "{lid}: the iris, before"
        );
        assert_eq!(piece(&head, snapped, lid, &pieces), skin, "{lid}: the skin");
        // On its own lid: nearer its vertex-exact place than the opposite lid's, and within
        // 2 % of ES0 of it (the landmark's own error).
        assert!(after.distance(at(lid)) < 0.02 * es0, "{lid}: {after}");
        assert!(after.distance(at(lid)) < after.distance(at(other)), "{lid}");
    }
    let irisd0 = |f: &FeaturePoints| {
        f.position("3.1", &head).unwrap().y - f.position("3.3", &head).unwrap().y
    };
    let exact_irisd0 = irisd0(&exact);
    eprintln!(
        "IRISD0: vertex-exact {exact_irisd0:.4}, nearest surface {:.4}, by part {:.4}",
        irisd0(&nearest),
        irisd0(snapped)
    );
    assert!((irisd0(snapped) / exact_irisd0 - 1.0).abs() < 0.05);
    assert!(
        irisd0(&nearest) < 0.6 * exact_irisd0,
        "the iris shrinks IRISD0"
    );

    // The pupils, moved 0.3 forward of the eyeball, land back on it, not on the lids.
    for pupil in ["3.5", "3.6"] {
        let p = snapped.position(pupil, &head).unwrap();
        assert_ne!(piece(&head, snapped, pupil, &pieces), skin, "{pupil}");
        assert!(p.distance(at(pupil)) < 0.02 * es0, "{pupil}: {p}");
    }
    // The teeth point lands inside the mouth, behind the lips, not on them.
    let tooth = snapped.position("9.10", &head).unwrap();
    assert_eq!(
        piece(&head, &nearest, "9.10", &pieces),
        skin,
        "the lips, before"
    );
    assert_ne!(piece(&head, snapped, "9.10", &pieces), skin, "{tooth}");
    assert!(
        tooth.z < at("2.2").z - 0.05 * es0,
        "behind the lips: {tooth}"
    );
    let checks = faplay::head::check_points(&head, snapped, Some(faplay::rig::reference_points()));
    assert_eq!(checks.warnings(), Vec::<String>::new());
}

#[test]
fn ict_lid_points_from_landmark_midpoints_land_on_the_lids_and_keep_irisd0() {
    let (head, exact) = ict_neutral();
    let at = |l: &str| exact.position(l, &head).unwrap();
    let vertex = |v: usize| head.meshes[0].positions[v];
    // ICT-FaceKit's iBUG lid landmarks (its `vertex_indices.json`, landmarks 43/44, 37/38,
    // 46/47, 40/41, 1-based): each lid point given as the midpoint of its two, as landmark
    // tools give it, 2.1 % of ES0 inside the curved lid's contour and behind it.
    let lids = [
        ("3.1", [3751, 3756]),
        ("3.2", [1542, 1537]),
        ("3.3", [3725, 3732]),
        ("3.4", [1518, 1511]),
    ];
    let mut json: serde_json::Map<String, serde_json::Value> = exact
        .points
        .keys()
        .map(|l| {
            (
                l.to_string(),
                serde_json::json!(exact.points[l].position(&head).to_array()),
            )
        })
        .collect();
    for (l, [a, b]) in lids {
        json.insert(
            l.into(),
            serde_json::json!(vertex(a).lerp(vertex(b), 0.5).to_array()),
        );
    }
    let text = serde_json::json!({ "feature_points": json }).to_string();
    let mut loaded = feature_points_from_json(&text, "landmarks.fp.json", &head).unwrap();
    faplay::rig::snap_to_parts(&head, &mut loaded.points, &loaded.given);
    let es0 = at("3.5").distance(at("3.6"));
    for (l, [a, b]) in lids {
        let given = vertex(a).lerp(vertex(b), 0.5);
        let got = loaded.points.position(l, &head).unwrap();
        eprintln!(
            "{l}: given {:.1} % ES0 from the lid vertex, placed {:.1} % ({got})",
            100.0 * given.distance(at(l)) / es0,
            100.0 * got.distance(at(l)) / es0
        );
        assert!(got.distance(at(l)) < 0.012 * es0, "{l}: {got}");
    }
    let irisd0 = |f: &FeaturePoints, eye: [&str; 2]| {
        f.position(eye[0], &head).unwrap().y - f.position(eye[1], &head).unwrap().y
    };
    for eye in [["3.1", "3.3"], ["3.2", "3.4"]] {
        let (want, got) = (irisd0(&exact, eye), irisd0(&loaded.points, eye));
        eprintln!("IRISD0 {eye:?}: vertex-exact {want:.4}, from landmarks {got:.4}");
        assert!((got / want - 1.0).abs() < 0.03, "{eye:?}: {got} for {want}");
    }
}

/// Song written as OBJ (one `o` per mesh, as `faplay pose -o` writes it), its vertices
/// mapped by `turn`.
fn song_obj(dir: &Path, turn: Mat4) -> PathBuf {
    let song = song(Default::default()).unwrap();
    let posed: Vec<Vec<Vec3>> = song
        .head
        .meshes
        .iter()
        .map(|m| {
            m.head_positions()
                .iter()
                .map(|p| turn.transform_point3(*p))
                .collect()
        })
        .collect();
    let path = dir.join("song.obj");
    let mut f = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
    faplay::head::write_obj(&mut f, &song.head, &posed).unwrap();
    path
}

/// Song's FDP with every item naming the OBJ file, its indices counted over the whole file
/// (as a player that loads an OBJ as one mesh counts them).
fn fdp_naming_the_file(head: &Head) -> String {
    let start = |mesh: &str| -> u32 {
        let m = head.mesh_index(mesh).unwrap();
        head.meshes[..m]
            .iter()
            .map(|m| m.positions.len() as u32)
            .sum()
    };
    let mut offset = 0;
    let mut out = String::new();
    for line in faplay::rig::SONG_FDP.lines() {
        let t = line.trim_start();
        if t.starts_with("<fdp ") {
            let attr = |a: &str| {
                t.split(&format!("{a}=\""))
                    .nth(1)
                    .unwrap()
                    .split('"')
                    .next()
                    .unwrap()
            };
            offset = start(attr("affects"));
            let index: u32 = attr("index").parse().unwrap();
            out += &format!(
                "    <fdp name=\"{}\" index=\"{}\" affects=\"song.obj\">\n",
                attr("name"),
                index + offset
            );
        } else if let Some(list) = t.strip_prefix("<indices>") {
            let list = list.trim_end_matches("</indices>");
            let shifted: Vec<String> = list
                .split_whitespace()
                .map(|i| (i.parse::<u32>().unwrap() + offset).to_string())
                .collect();
            out += &format!("        <indices>{}</indices>\n", shifted.join(" "));
        } else {
            out += line;
            out += "\n";
        }
    }
    out
}

fn rig_with(head: &Path, fp: &Path) -> Rig {
    let request = RigRequest {
        head: Some(head.to_path_buf()),
        feature_points: Some(fp.to_path_buf()),
        ..Default::default()
    };
    load_rig(&request, &faplay::progress::no_progress).unwrap()
}

#[test]
fn an_xface_fdp_naming_the_obj_file_loads_every_point_and_plays_its_own_tables() {
    let dir = scratch("fdp-names-the-file");
    let bundled = song(Default::default()).unwrap();
    let obj = song_obj(&dir, Mat4::IDENTITY);
    // Both ways other players name the head: the skin by file name (local indices), and every
    // item by file name with file-global indices.
    let skin_only =
        faplay::rig::SONG_FDP.replace("affects=\"song_head-FACES\"", "affects=\"song.obj\"");
    for (name, text) in [
        ("skin.fdp", skin_only),
        ("global.fdp", fdp_naming_the_file(&bundled.head)),
    ] {
        let fdp = dir.join(name);
        std::fs::write(&fdp, text).unwrap();
        let rig = rig_with(&obj, &fdp);
        assert!(matches!(rig.fat_origin, FatOrigin::Fdp(_)), "{name}");
        let labels = |r: &Rig| r.feature_points.points.keys().copied().collect::<Vec<_>>();
        assert_eq!(labels(&rig), labels(&bundled), "{name}: every point");
        assert_eq!(
            rig.feature_points.anchors.len(),
            bundled.feature_points.anchors.len()
        );
        assert!(rig.fat.entry_count() > 0, "{name}: tables");
        assert_eq!(
            rig.fat.entry_count(),
            bundled.fat.entry_count(),
            "{name}: Song's own tables"
        );
        assert!(
            !rig.warnings
                .iter()
                .any(|w| w.contains("skipped") || w.contains("misplaced")),
            "{name}: {:?}",
            rig.warnings
        );
    }
}

#[test]
fn a_lower_lid_far_below_the_eye_is_named_in_a_warning() {
    let dir = scratch("fdp-misplaced-3.3");
    let obj = song_obj(&dir, Mat4::IDENTITY);
    // 3.3 on the chin's vertex (2.1's pivot): IRISD0 becomes many times the declared one.
    let text = faplay::rig::SONG_FDP
        .replace("affects=\"song_head-FACES\"", "affects=\"song.obj\"")
        .replace(
            "<fdp name=\"3.3\" index=\"315\" affects=\"song.obj\">",
            "<fdp name=\"3.3\" index=\"23\" affects=\"song.obj\">",
        );
    let fdp = dir.join("song.fdp");
    std::fs::write(&fdp, text).unwrap();
    let rig = rig_with(&obj, &fdp);
    let all = rig.warnings.join("\n");
    assert!(all.contains("IRISD0"), "{all}");
    assert!(
        all.contains("3.3 is the one its neighbours do not support"),
        "{all}"
    );
    assert!(all.contains("feature point 3.3 looks misplaced"), "{all}");
    // The command line shows the same warnings.
    let (code, _, err) =
        common::faplay_output(&["info", obj.to_str().unwrap(), "--fp", fdp.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("warning: ") && err.contains("3.3 looks misplaced"),
        "{err}"
    );
}

#[test]
fn the_fdp_headers_rotation_turns_the_head_as_xface_draws_it() {
    let dir = scratch("fdp-rotation");
    let bundled = song(Default::default()).unwrap();
    // The author's model is Song tipped back; the header turns it upright again, as Xface
    // would show it: by minus the angle about the axis.
    let (axis, angle) = (Vec3::new(-1.0, 0.2, 0.1).normalize(), 0.4f32);
    let tipped = Mat4::from_axis_angle(axis, angle);
    let obj = song_obj(&dir, tipped);
    let header = format!(
        "<rotation axis_x=\"{}\" axis_y=\"{}\" axis_z=\"{}\" axis_angle=\"{angle}\" />",
        axis.x, axis.y, axis.z
    );
    let text = faplay::rig::SONG_FDP
        .replace(
            "<rotation axis_x=\"0\" axis_y=\"0\" axis_z=\"0\" axis_angle=\"0\" />",
            &header,
        )
        .replace("affects=\"song_head-FACES\"", "affects=\"song.obj\"");
    assert!(text.contains(&header));
    let fdp = dir.join("song.fdp");
    std::fs::write(&fdp, text).unwrap();
    let rig = rig_with(&obj, &fdp);
    for (l, sp) in &bundled.feature_points.points {
        let want = sp.position(&bundled.head);
        let got = rig.feature_points.points[l].position(&rig.head);
        assert!(got.distance(want) < 1e-3, "{l}: {got} vs {want}");
    }
    // The tables turn with the model: Xface moves the chin along the model's own axes (its
    // -y for FAP 3) and draws the result turned by the header's rotation.
    let chin = |r: &Rig| -> Vec3 {
        let sp = r.feature_points.points[&label("2.1")];
        let v = sp.nearest_vertex(&r.head);
        r.fat
            .meshes
            .iter()
            .filter(|d| d.fap == 3 && d.mesh == sp.mesh)
            .filter_map(|d| {
                d.vertices
                    .binary_search(&v)
                    .ok()
                    .map(|i| d.displacements_of(i)[0])
            })
            .sum()
    };
    let turned = tipped.inverse().transform_vector3(chin(&bundled));
    eprintln!(
        "FAP 3 at the chin: {} (Song {})",
        chin(&rig),
        chin(&bundled)
    );
    assert!(
        chin(&rig).distance(turned) < 0.02 * turned.length(),
        "{} vs {turned}",
        chin(&rig)
    );
    assert!(
        rig.warnings.iter().all(|w| !w.contains("misplaced")),
        "{:?}",
        rig.warnings
    );
}

#[test]
fn cloning_drops_a_misplaced_point_with_a_warning_naming_it() {
    let dir = scratch("clone-drops-3.3");
    let head = repo("assets/ict-facekit/generic_neutral_mesh.obj");
    // ICT's sidecar with its lower left lid 3.3 given on the chin, far below the eye.
    let mut json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(sidecar_path(&head)).unwrap()).unwrap();
    json["feature_points"]["3.3"] = serde_json::json!([0.0, -7.5671, 10.432]);
    let fp = dir.join("ict.fp.json");
    std::fs::write(&fp, json.to_string()).unwrap();
    let rig = rig_with(&head, &fp);
    assert!(matches!(rig.fat_origin, FatOrigin::Cloned(_)));
    let all = rig.warnings.join("\n");
    assert!(all.contains("3.3 looks misplaced"), "{all}");
    assert!(all.contains("3.3 dropped from cloning"), "{all}");
    // IRISD0 comes from the right eye's lids instead.
    assert!(
        all.contains("IRISD0 from the right eye's lids 3.2 and 3.4"),
        "{all}"
    );
    let irisd0 = rig.fat.fapu.irisd * 1024.0;
    assert!((irisd0 - 0.9928).abs() < 1e-3, "{irisd0}");
}
