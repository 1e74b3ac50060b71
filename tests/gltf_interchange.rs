//! glTF interchange: a head's FATs exported as FAP-named morph targets import back as a head
//! with the same animation.
use crate::common;

use faplay::fat::{FapValues, pose_once, write_gltf};
use faplay::rig::{FatOrigin, RigRequest, load_rig, song};

fn values() -> FapValues {
    let mut v = [0.0; faplay::mpeg4::NUM_CHANNELS];
    for (f, x) in [
        (3, 500.0),
        (4, -200.0),
        (12, 300.0),
        (13, 300.0),
        (19, 400.0),
        (31, 250.0),
        (44, 100.0),
        (23, 20000.0),
        (49, 15000.0),
    ] {
        v[f - 1] = x;
    }
    v
}

#[test]
fn export_then_import_poses_the_same() {
    let song = song(Default::default()).unwrap();
    let dir = common::scratch("gltf-roundtrip");
    for name in ["song.gltf", "song.glb"] {
        let path = dir.join(name);
        write_gltf(&path, &song.fat, &song.head, &song.feature_points).unwrap();
        let back = load_rig(
            &RigRequest {
                head: Some(path.clone()),
                ..Default::default()
            },
            &faplay::progress::no_progress,
        )
        .unwrap();
        assert!(
            matches!(back.fat_origin, FatOrigin::Morphs(_)),
            "{:?}",
            back.fat_origin
        );
        assert_eq!(back.head.meshes.len(), song.head.meshes.len());
        assert_eq!(
            back.fat.fapu, song.fat.fapu,
            "the FAPU travel in mesh.extras.fapu"
        );
        let a = pose_once(&song.head, &song.fat, &values());
        let b = pose_once(&back.head, &back.fat, &values());
        let tolerance = 1e-4 * song.head.diagonal();
        for (m, mesh) in song.head.meshes.iter().enumerate() {
            assert_eq!(back.head.meshes[m].name, mesh.name);
            assert_eq!(
                back.head.meshes[m].positions, mesh.positions,
                "{name}: vertices in file order, exactly"
            );
            let worst = a[m]
                .iter()
                .zip(&b[m])
                .map(|(p, q)| p.distance(*q))
                .fold(0.0, f32::max);
            assert!(
                worst < tolerance,
                "{name}: {} differs by {worst}",
                mesh.name
            );
        }
    }
}

#[test]
fn morph_names_may_be_aliases_or_numbers_in_any_case() {
    // Export, then rename the targets in the JSON: BIFS alias, fapN, upper case.
    let song = song(Default::default()).unwrap();
    let (mut doc, bin) = faplay::fat::gltf_document(&song.fat, &song.head, &song.feature_points);
    let names = doc["meshes"][0]["extras"]["targetNames"]
        .as_array_mut()
        .unwrap();
    let mut renamed = 0;
    for n in names.iter_mut() {
        let new = match n.as_str().unwrap() {
            "stretch_l_cornerlip" => "stretch_l_corner".to_string(),
            "open_jaw" => "FAP3".to_string(),
            "raise_l_i_eyebrow" => "RAISE_L_I_EYEBROW".to_string(),
            _ => continue,
        };
        *n = serde_json::json!(new);
        renamed += 1;
    }
    assert_eq!(renamed, 3);
    let dir = common::scratch("gltf-aliases");
    let path = dir.join("renamed.glb");
    let out = faplay::fat::glb_bytes(&doc, &bin).unwrap();
    std::fs::write(&path, out).unwrap();
    let back = load_rig(
        &RigRequest {
            head: Some(path),
            ..Default::default()
        },
        &faplay::progress::no_progress,
    )
    .unwrap();
    let faps = back.fat.faps();
    for f in [3u8, 6, 31] {
        assert!(
            faps.contains(&f),
            "FAP {f} imported under its alias/number/upper-case name"
        );
    }
}

/// The Khronos glTF Validator's verdict on `file`: (errors, warnings, messages).
fn validate(file: &std::path::Path) -> (u64, u64, String) {
    let out = std::process::Command::new("node")
        .arg(common::repo("tests/tools/validate_gltf.js"))
        .arg(file)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "the validator did not run ({}); scripts/setup installs it into tests/tools",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    (
        v["errors"].as_u64().unwrap(),
        v["warnings"].as_u64().unwrap(),
        v["messages"].to_string(),
    )
}

#[test]
fn exports_pass_the_khronos_validator_with_normals_and_sparse_targets() {
    if !common::require_tool("node") {
        return;
    }
    assert!(
        common::repo("tests/tools/node_modules/gltf-validator").exists()
            || std::env::var_os("CI").is_none(),
        "scripts/setup installs the validator into tests/tools"
    );
    if !common::repo("tests/tools/node_modules/gltf-validator").exists() {
        eprintln!("SKIPPED: no gltf-validator in tests/tools (scripts/setup installs it)");
        return;
    }
    let dir = common::scratch("gltf-validate");
    let song = song(Default::default()).unwrap();
    let ict = common::ict_cloned();
    for (rig, name) in [(&song, "song.glb"), (&song, "song.gltf"), (&ict, "ict.glb")] {
        let path = dir.join(name);
        write_gltf(&path, &rig.fat, &rig.head, &rig.feature_points).unwrap();
        let (errors, warnings, messages) = validate(&path);
        assert_eq!((errors, warnings), (0, 0), "{name}: {messages}");
        let doc = gltf::Gltf::open(&path).unwrap();
        for mesh in doc.meshes() {
            for prim in mesh.primitives() {
                assert!(
                    prim.get(&gltf::Semantic::Normals).is_some(),
                    "{name}: normals"
                );
                assert!(prim.material().double_sided(), "{name}: double-sided");
                for t in prim.morph_targets() {
                    let p = t.positions().expect("a target moves positions");
                    assert!(p.sparse().is_some() || p.view().is_some(), "{name}");
                    assert!(t.normals().is_some(), "{name}: normal deltas");
                }
            }
        }
    }
    // Sparse targets keep the cloned ICT head small (16.3 MB when every target was dense).
    let size = std::fs::metadata(dir.join("ict.glb")).unwrap().len();
    assert!(size < 3_000_000, "{size} bytes");
}

#[test]
fn a_head_of_many_materials_and_uv_seams_exports_one_primitive_per_material_and_imports_the_same() {
    let ict = common::ict_cloned();
    let dir = common::scratch("gltf-materials");
    let path = dir.join("ict.glb");
    write_gltf(&path, &ict.fat, &ict.head, &ict.feature_points).unwrap();
    let doc = gltf::Gltf::open(&path).unwrap();
    let mesh = doc.meshes().next().unwrap();
    let (src, written) = (&ict.head.meshes[0], mesh.primitives().count());
    assert_eq!(
        written,
        src.materials.len(),
        "one primitive per OBJ material group"
    );
    let names: Vec<String> = doc
        .materials()
        .filter_map(|m| m.name().map(str::to_string))
        .collect();
    assert!(names.iter().any(|n| n.contains("Teeth")), "{names:?}");
    let prim = mesh.primitives().next().unwrap();
    let written_vertices = prim.get(&gltf::Semantic::Positions).unwrap().count();
    assert!(
        written_vertices > src.positions.len(),
        "seam vertices copied after the file's"
    );
    let back = load_rig(
        &RigRequest {
            head: Some(path),
            ..Default::default()
        },
        &faplay::progress::no_progress,
    )
    .unwrap();
    assert_eq!(
        back.head.meshes.len(),
        1,
        "the primitives import as one mesh"
    );
    let b = &back.head.meshes[0];
    assert_eq!(
        b.positions, src.positions,
        "the file's vertices, in order, exactly"
    );
    assert_eq!(b.triangles.len(), src.triangles.len());
    assert_eq!(b.materials.len(), src.materials.len());
    // Every corner keeps the UV it had.
    let corner_uv =
        |m: &faplay::head::Mesh, t: usize, k: usize| m.uvs[m.triangle_uvs[t][k] as usize];
    let mut by_triangle: std::collections::HashMap<[u32; 3], usize> = Default::default();
    for (t, tri) in b.triangles.iter().enumerate() {
        by_triangle.insert(*tri, t);
    }
    for (t, tri) in src.triangles.iter().enumerate().step_by(97) {
        let u = by_triangle[tri];
        for k in 0..3 {
            let (x, y) = (corner_uv(src, t, k), corner_uv(b, u, k));
            assert!(
                (x - y).length() < 1e-6,
                "triangle {t} corner {k}: {x} vs {y}"
            );
        }
    }
    let a = pose_once(&ict.head, &ict.fat, &values());
    let c = pose_once(&back.head, &back.fat, &values());
    let worst = a[0]
        .iter()
        .zip(&c[0])
        .map(|(p, q)| p.distance(*q))
        .fold(0.0, f32::max);
    assert!(
        worst < 1e-4 * ict.head.diagonal(),
        "posed differently by {worst}"
    );
}

#[test]
fn a_stream_exports_as_morph_weights_equal_to_its_values_over_each_targets_amplitude() {
    let dir = common::scratch("gltf-animation");
    let out = dir.join("joy.glb");
    let stream = common::repo("fap_streams/xface/joy.fap");
    let err = common::faplay_ok(&[
        "export",
        "-o",
        out.to_str().unwrap(),
        "--animation",
        stream.to_str().unwrap(),
    ]);
    assert!(
        err.contains("unit: 0.001 m per file unit (guessed"),
        "Song is in mm: {err}"
    );
    let s = faplay::fap::read_fap_file(&stream).unwrap();
    let tl = faplay::fap::Timeline::new(&s, faplay::fap::MaskedPolicy::Hold, false, None);
    let (doc, buffers, _) = gltf::import(&out).unwrap();
    let anim = doc.animations().next().expect("an animation");
    assert_eq!(anim.name(), Some("joy"));
    let mut checked = 0;
    for channel in anim.channels() {
        if channel.target().property() != gltf::animation::Property::MorphTargetWeights {
            continue; // the eyeballs' and head's turns, checked by the pose test
        }
        let node = channel.target().node();
        let mesh = node.mesh().unwrap();
        let extras: serde_json::Value =
            serde_json::from_str(mesh.extras().as_ref().unwrap().get()).unwrap();
        let names: Vec<String> = extras["targetNames"]
            .as_array()
            .unwrap()
            .iter()
            .map(|n| n.as_str().unwrap().into())
            .collect();
        let reader = channel.reader(|b| Some(&buffers[b.index()]));
        let times: Vec<f32> = reader.read_inputs().unwrap().collect();
        let weights: Vec<f32> = match reader.read_outputs().unwrap() {
            gltf::animation::util::ReadOutputs::MorphTargetWeights(w) => w.into_f32().collect(),
            _ => panic!("weights expected"),
        };
        assert_eq!(times.len(), tl.frame_count());
        assert_eq!(weights.len(), times.len() * names.len());
        for (k, &t) in times.iter().enumerate() {
            assert!((t as f64 - tl.times()[k]).abs() < 1e-6);
            for (j, name) in names.iter().enumerate() {
                let fap = faplay::mpeg4::fap_slot(name).unwrap();
                let want = tl.values()[k][fap] / 1024.0;
                assert!(
                    (weights[k * names.len() + j] - want).abs() < 1e-6,
                    "frame {k} {name}"
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 1000, "{checked} samples");
    // Negative FAPs are in the keyframes, so Blender widens the shape keys' range.
    assert!(tl.values().iter().any(|v| v.iter().any(|&x| x < 0.0)));
    if common::on_path("node") && common::repo("tests/tools/node_modules/gltf-validator").exists() {
        let (errors, warnings, messages) = validate(&out);
        assert_eq!((errors, warnings), (0, 0), "{messages}");
    }
}

#[test]
fn the_unit_is_guessed_from_the_heads_height() {
    let song = song(Default::default()).unwrap();
    assert_eq!(faplay::fat::guess_unit(&song.head).1, "mm");
    let ict = faplay::head::load_head(&common::repo("assets/ict-facekit/generic_neutral_mesh.obj"))
        .unwrap();
    assert_eq!(faplay::fat::guess_unit(&ict.head).1, "cm");
}

#[test]
fn an_animated_export_poses_every_frame_as_faplay_does_eyes_and_head_turns_included() {
    use glam::{Mat4, Quat, Vec3};
    let song = song(Default::default()).unwrap();
    let dir = common::scratch("gltf-animated-pose");
    let out = dir.join("joy.glb");
    let stream = faplay::fap::read_fap_file(&common::repo("fap_streams/xface/joy.fap")).unwrap();
    let tl = faplay::fap::Timeline::new(&stream, faplay::fap::MaskedPolicy::Hold, false, None);
    let options = faplay::fat::ExportOptions {
        metres_per_unit: Some(1.0),
        animations: vec![faplay::fat::WeightAnimation {
            name: "joy".into(),
            times: tl.times().iter().map(|&t| t as f32).collect(),
            values: tl.values().to_vec(),
        }],
    };
    faplay::fat::write_gltf_with(&out, &song.fat, &song.head, &song.feature_points, &options)
        .unwrap();
    let (doc, buffers, _) = gltf::import(&out).unwrap();
    let anim = doc.animations().next().unwrap();
    // Per node: the sampled outputs of each animated path.
    let mut weights: std::collections::HashMap<usize, Vec<f32>> = Default::default();
    let mut rotations: std::collections::HashMap<usize, Vec<[f32; 4]>> = Default::default();
    let mut translations: std::collections::HashMap<usize, Vec<[f32; 3]>> = Default::default();
    for c in anim.channels() {
        let node = c.target().node().index();
        let r = c.reader(|b| Some(&buffers[b.index()]));
        match r.read_outputs().unwrap() {
            gltf::animation::util::ReadOutputs::MorphTargetWeights(w) => {
                weights.insert(node, w.into_f32().collect());
            }
            gltf::animation::util::ReadOutputs::Rotations(q) => {
                rotations.insert(node, q.into_f32().collect());
            }
            gltf::animation::util::ReadOutputs::Translations(t) => {
                translations.insert(node, t.collect());
            }
            _ => {}
        }
    }
    let turned_heads = doc
        .nodes()
        .filter(|n| rotations.contains_key(&n.index()))
        .count();
    assert!(
        turned_heads >= 3,
        "eyeballs and the head turn: {turned_heads} nodes"
    );
    let tolerance = 1e-4 * song.head.diagonal();
    for k in [0, 20, 35, 60, tl.frame_count() - 1] {
        let want = pose_once(&song.head, &song.fat, &tl.values()[k]);
        for node in doc.nodes() {
            let Some(mesh) = node.mesh() else { continue };
            let m = song.head.mesh_index(mesh.name().unwrap()).unwrap();
            let prim = mesh.primitives().next().unwrap();
            let reader = prim.reader(|b| Some(&buffers[b.index()]));
            let n = song.head.meshes[m].positions.len();
            let mut p: Vec<Vec3> = reader
                .read_positions()
                .unwrap()
                .take(n)
                .map(Vec3::from)
                .collect();
            if let Some(w) = weights.get(&node.index()) {
                let targets: Vec<Vec<Vec3>> = reader
                    .read_morph_targets()
                    .map(|(pos, _, _)| pos.unwrap().take(n).map(Vec3::from).collect())
                    .collect();
                let per = targets.len();
                for (j, t) in targets.iter().enumerate() {
                    for (v, d) in t.iter().enumerate() {
                        p[v] += w[k * per + j] * *d;
                    }
                }
            }
            let local = Mat4::from_cols_array_2d(&node.transform().matrix());
            let parent = doc
                .nodes()
                .find(|q| q.children().any(|c| c.index() == node.index()))
                .unwrap();
            let motion = match (
                rotations.get(&parent.index()),
                translations.get(&parent.index()),
            ) {
                (Some(r), Some(t)) => {
                    Mat4::from_rotation_translation(Quat::from_array(r[k]), Vec3::from(t[k]))
                }
                _ => Mat4::IDENTITY,
            };
            let worst = p
                .iter()
                .zip(&want[m])
                .map(|(a, b)| (motion * local).transform_point3(*a).distance(*b))
                .fold(0.0, f32::max);
            assert!(
                worst < tolerance,
                "frame {k}, {}: off by {worst}",
                mesh.name().unwrap()
            );
        }
    }
}

#[test]
fn an_exported_animation_imports_back_as_the_stream_it_came_from_and_renders_by_name() {
    let dir = common::scratch("gltf-animation-back");
    let out = dir.join("joy.glb");
    let stream = common::repo("fap_streams/xface/joy.fap");
    common::faplay_ok(&[
        "export",
        "-o",
        out.to_str().unwrap(),
        "--animation",
        stream.to_str().unwrap(),
    ]);
    let loaded = faplay::head::load_head(&out).unwrap();
    assert_eq!(loaded.animations.len(), 1);
    let back = &loaded.animations[0];
    assert_eq!(back.name, "joy");
    let s = faplay::fap::read_fap_file(&stream).unwrap();
    let a = faplay::fap::Timeline::new(&s, faplay::fap::MaskedPolicy::Hold, false, None);
    let b = faplay::fap::Timeline::new(&back.stream, faplay::fap::MaskedPolicy::Hold, false, None);
    assert_eq!(b.fps(), 25.0);
    assert_eq!(a.frame_count(), b.frame_count());
    let faps: Vec<u8> = back.stream.frames[0].mask.iter().collect();
    assert!(faps.len() > 40, "{faps:?}");
    for k in 0..a.frame_count() {
        assert!((a.times()[k] - b.times()[k]).abs() < 1e-5);
        for &f in &faps {
            let (x, y) = (a.values()[k][f as usize - 1], b.values()[k][f as usize - 1]);
            assert!(
                (x - y).abs() <= 1e-3 * x.abs().max(1.0),
                "frame {k} FAP {f}: {x} vs {y}"
            );
        }
    }
    assert!(
        loaded.warnings.iter().any(|w| w.contains("node turns")),
        "{:?}",
        loaded.warnings
    );
    let frames = dir.join("frames");
    common::faplay_ok(&[
        "render",
        "--head",
        out.to_str().unwrap(),
        "--animation",
        "joy",
        "-o",
        frames.to_str().unwrap(),
        "--size",
        "32x32",
    ]);
    assert_eq!(faplay::player::existing_frames(&frames), a.frame_count());
}
