//! The bundled Song rig against an independent evaluation of its FDP (Xface raised cosine,
//! Crystal variant), plus the rigid parts faplay adds.

use faplay::fat::{FapValues, XfaceVariant, pose_once};
use faplay::mpeg4::{FAPS, Fapu};
use faplay::rig::{Rig, SONG_FDP, song};
use glam::Vec3;

fn rig() -> Rig {
    song(XfaceVariant::Crystal.into()).unwrap()
}

fn values(pairs: &[(u8, f32)]) -> FapValues {
    let mut v = [0.0; faplay::mpeg4::NUM_CHANNELS];
    for &(f, x) in pairs {
        v[f as usize - 1] = x;
    }
    v
}

/// Song's head-mesh motion for FAP `fap` = `value`, straight from the FDP XML: for each item
/// on the head and each influence of that FAP, w = c (1 + cos(π d / d_max)) over the AOI.
fn reference_skin_displacements(rig: &Rig, fap: u8, value: f32) -> Vec<Vec3> {
    let doc = roxmltree::Document::parse(SONG_FDP).unwrap();
    let fapu_el = doc.descendants().find(|n| n.has_tag_name("fapu")).unwrap();
    let f = |a: &str| fapu_el.attribute(a).unwrap().parse::<f32>().unwrap();
    let fapu = Fapu::from_distances(f("IRISD0"), f("ES0"), f("ENS0"), f("MNS0"), f("MW0"));
    let skin = rig.head.mesh_index("song_head-FACES").unwrap();
    let pos = &rig.head.meshes[skin].positions;
    let mut out = vec![Vec3::ZERO; pos.len()];
    let info = &FAPS[fap as usize - 1];
    let amplitude = value * fapu.get(info.fapu.unwrap());
    for item in doc.descendants().filter(|n| n.has_tag_name("fdp")) {
        if item.attribute("affects") != Some("song_head-FACES") {
            continue;
        }
        let pivot = pos[item.attribute("index").unwrap().parse::<usize>().unwrap()];
        let mut aoi: Vec<usize> = item
            .children()
            .find(|c| c.has_tag_name("indices"))
            .unwrap()
            .text()
            .unwrap()
            .split_whitespace()
            .map(|t| t.parse().unwrap())
            .collect();
        aoi.sort();
        aoi.dedup();
        for inf in item.children().filter(|c| c.has_tag_name("influence")) {
            if inf.attribute("fap").unwrap().parse::<u8>().unwrap() + 1 != fap {
                continue;
            }
            let c: f32 = inf.attribute("weight").unwrap().parse().unwrap();
            let dist = |p: Vec3| match inf.attribute("type").unwrap() {
                "RaisedCosInfluenceSph" => p.distance(pivot),
                "RaisedCosInfluenceWaveX" => (p.x - pivot.x).abs(),
                "RaisedCosInfluenceWaveY" => (p.y - pivot.y).abs(),
                "RaisedCosInfluenceWaveZ" => (p.z - pivot.z).abs(),
                t => panic!("{t}"),
            };
            let d_max = aoi.iter().map(|&i| dist(pos[i])).fold(0.0, f32::max);
            for &i in &aoi {
                let r = if d_max > 0.0 {
                    dist(pos[i]) / d_max
                } else {
                    0.0
                };
                let w = c * (1.0 + (std::f32::consts::PI * r).cos());
                out[i] += Vec3::from(info.direction) * (amplitude * w);
            }
        }
    }
    out
}

#[test]
fn skin_poses_match_an_independent_fdp_evaluation_for_every_fap() {
    let rig = rig();
    let skin = rig.head.mesh_index("song_head-FACES").unwrap();
    let tolerance = 1e-5 * rig.head.diagonal();
    let faps: Vec<u8> = {
        let mut f: Vec<u8> = rig
            .fat
            .meshes
            .iter()
            .filter(|d| d.mesh == skin)
            .map(|d| d.fap)
            .collect();
        f.dedup();
        f
    };
    let doc = roxmltree::Document::parse(SONG_FDP).unwrap();
    let mut in_fdp: Vec<u8> = doc
        .descendants()
        .filter(|n| n.has_tag_name("fdp") && n.attribute("affects") == Some("song_head-FACES"))
        .flat_map(|n| n.children().filter(|c| c.has_tag_name("influence")))
        .map(|i| i.attribute("fap").unwrap().parse::<u8>().unwrap() + 1)
        .collect();
    in_fdp.sort();
    in_fdp.dedup();
    assert_eq!(
        faps, in_fdp,
        "every FAP the FDP defines on the skin has a table, and no other"
    );
    assert_eq!(faps.len(), 50);
    for &fap in &faps {
        for value in [500.0, -300.0] {
            let want = reference_skin_displacements(&rig, fap, value);
            let posed = pose_once(&rig.head, &rig.fat, &values(&[(fap, value)]));
            let mut moved = 0;
            for (v, (p, d)) in posed[skin].iter().zip(&want).enumerate() {
                let rest = rig.head.meshes[skin].positions[v];
                let err = (*p - (rest + *d)).length();
                assert!(
                    err <= tolerance,
                    "FAP {fap} = {value}: vertex {v} off by {err}"
                );
                moved += (d.length() > 0.0) as usize;
            }
            assert!(moved > 0, "FAP {fap} moves something");
        }
    }
}

#[test]
fn open_jaw_moves_chin_and_lower_teeth_and_nothing_above_the_upper_lip() {
    let rig = rig();
    let posed = pose_once(&rig.head, &rig.fat, &values(&[(3, 500.0)]));
    let skin = rig.head.mesh_index("song_head-FACES").unwrap();
    let teeth = rig.head.mesh_index("song_teeth_lower-FACES").unwrap();
    let upper_lip_y = rig.feature_points.position("2.2", &rig.head).unwrap().y;
    let chin = rig.head.meshes[skin].positions[23];
    // 2c = 0.6 at the pivot × 500 × MNS (13.9485 / 1024).
    let drop = 0.6 * 500.0 * 13.9485 / 1024.0;
    assert!(
        (posed[skin][23] - (chin - Vec3::Y * drop)).length() < 1e-4,
        "{}",
        posed[skin][23]
    );
    let eps = 1e-5 * rig.head.diagonal();
    for (m, mesh) in rig.head.meshes.iter().enumerate() {
        for (v, &rest) in mesh.positions.iter().enumerate() {
            let moved = posed[m][v].distance(rest) > eps;
            if m == teeth {
                assert!(
                    (posed[m][v] - (rest - Vec3::Y * drop)).length() < 1e-4,
                    "lower teeth move rigidly with the chin"
                );
            } else if rest.y > upper_lip_y {
                assert!(!moved, "{} vertex {v} above the upper lip moved", mesh.name);
            }
        }
    }
}

#[test]
fn eyeballs_rotate_rigidly_about_their_centres_in_true_angle_units() {
    let rig = rig();
    let parts = rig.parts.as_ref().unwrap();
    let left = rig.head.mesh_index("song_eyeball_left-FACES").unwrap();
    let (mesh, centre, radius) = parts.eyes.iter().copied().find(|e| e.0 == left).unwrap();
    assert!(
        (radius - 12.91).abs() < 0.05 && centre.distance(Vec3::new(16.36, 10.64, 26.69)) < 0.05,
        "{centre} {radius}"
    );
    // yaw_l_eyeball = 0.2 rad to the face's left (AU = 1e-5 rad).
    let posed = pose_once(&rig.head, &rig.fat, &values(&[(23, 20000.0)]));
    let rest = &rig.head.meshes[mesh].positions;
    let rot = glam::Quat::from_rotation_y(0.2);
    for (p, r) in posed[mesh].iter().zip(rest) {
        let want = centre + rot * (*r - centre);
        assert!(p.distance(want) < 1e-3, "{p} vs {want}");
    }
    let pupil = rig.feature_points.position("3.5", &rig.head).unwrap();
    assert!(
        (pupil.distance(centre) - radius).abs() < 0.05,
        "the pupil lies on the eyeball"
    );
    assert!(
        (rot * (pupil - centre)).x > (pupil - centre).x,
        "positive yaw looks to the face's left (+x)"
    );
    // pitch_l_eyeball positive looks down.
    let posed = pose_once(&rig.head, &rig.fat, &values(&[(25, 20000.0)]));
    let v = rig.feature_points.points[&faplay::head::Label::parse("3.5").unwrap()]
        .nearest_vertex(&rig.head) as usize;
    assert!(posed[mesh][v].y < rest[v].y - 1.0);
    assert_eq!(posed[mesh].len(), rest.len());
}

#[test]
fn head_rotation_uses_mpeg4_units_and_signs_about_the_documented_pivot() {
    let rig = rig();
    let pivot = rig.parts.as_ref().unwrap().head_pivot;
    let nose = rig.feature_points.position("9.3", &rig.head).unwrap();
    let at = |fap: u8, value: f32| {
        let posed = pose_once(&rig.head, &rig.fat, &values(&[(fap, value)]));
        let sp = rig.feature_points.points[&faplay::head::Label::parse("9.3").unwrap()];
        sp.locate(&posed[sp.mesh], &rig.head.meshes[sp.mesh].triangles)
    };
    let a = 0.1f32; // 10000 AU
    let expect = |q: glam::Quat| pivot + q * (nose - pivot);
    assert!(
        at(48, 10000.0).distance(expect(glam::Quat::from_rotation_x(a))) < 1e-3,
        "pitch about +x"
    );
    assert!(
        at(48, 10000.0).y < nose.y,
        "positive head_pitch turns the nose down"
    );
    assert!(
        at(49, 10000.0).x > nose.x,
        "positive head_yaw turns the nose to the face's left"
    );
    let top = rig.head.bounds().unwrap().1.y;
    let crown = glam::Vec3::new(pivot.x, top, pivot.z);
    let rolled = glam::Quat::from_rotation_z(a) * (crown - pivot);
    assert!(
        rolled.x < 0.0,
        "positive head_roll tilts the top of the head to the face's right (-x)"
    );
    // Everything turns, hair and eyes included.
    let posed = pose_once(&rig.head, &rig.fat, &values(&[(49, 10000.0)]));
    for (m, mesh) in rig.head.meshes.iter().enumerate() {
        let p = mesh.positions[0];
        assert!(
            posed[m][0].distance(pivot + glam::Quat::from_rotation_y(a) * (p - pivot)) < 1e-3,
            "{}",
            mesh.name
        );
    }
}

#[test]
fn fdp_feature_points_keep_the_skin_placement_and_anchor_other_meshes() {
    let rig = rig();
    let fp = &rig.feature_points;
    assert_eq!(fp.points.len(), 45);
    let skin = rig.head.mesh_index("song_head-FACES").unwrap();
    let l23 = faplay::head::Label::parse("2.3").unwrap();
    assert_eq!(fp.points[&l23].mesh, skin);
    let anchored: Vec<&str> = fp
        .anchors
        .iter()
        .filter(|(l, _)| *l == l23)
        .map(|(_, s)| rig.head.meshes[s.mesh].name.as_str())
        .collect();
    assert_eq!(anchored, ["song_teeth_lower-FACES", "song_throat-FACES"]);
    assert!(
        fp.position("9.15", &rig.head).is_none(),
        "Song's FDP has no 9.15"
    );
    // 2.4 and 8.3 share vertex 159.
    assert_eq!(fp.position("2.4", &rig.head), fp.position("8.3", &rig.head));
    // Declared FAPU win over the points (ES0 35.31 declared, 32.72 from 3.5/3.6).
    assert!((rig.fat.fapu.es * 1024.0 - 35.3143).abs() < 1e-3);
    let es_from_points =
        fp.position("3.5", &rig.head).unwrap().x - fp.position("3.6", &rig.head).unwrap().x;
    assert!((es_from_points - 32.72).abs() < 0.01, "{es_from_points}");
}

#[test]
fn xface10_variant_moves_the_upper_eyelid_differently() {
    let crystal = rig();
    let x10 = song(XfaceVariant::Xface10.into()).unwrap();
    let v = values(&[(19, 500.0)]);
    let a = pose_once(&crystal.head, &crystal.fat, &v);
    let b = pose_once(&x10.head, &x10.fat, &v);
    let skin = crystal.head.mesh_index("song_head-FACES").unwrap();
    let max_a = a[skin]
        .iter()
        .zip(&crystal.head.meshes[skin].positions)
        .map(|(p, r)| p.distance(*r))
        .fold(0.0, f32::max);
    let max_b = b[skin]
        .iter()
        .zip(&x10.head.meshes[skin].positions)
        .map(|(p, r)| p.distance(*r))
        .fold(0.0, f32::max);
    // Xface's model run on Song at FAP 19 = 500 (an independent reimplementation): 1.660
    // (Crystal, IRISD) vs 4.569 (Xface 1.0, MNS + z term); Song's declared FAPU differ slightly
    // from that run's, hence the tolerance.
    assert!((max_a - 1.660).abs() < 0.05, "{max_a}");
    assert!((max_b - 4.569).abs() < 0.15, "{max_b}");
}
