//! The bundled ICT-FaceKit source (`--source ict`): its FAPs keep MPEG-4's meaning of a value,
//! play ICT's authored shapes, and clone onto another head.
use crate::common;

use faplay::head::Label;
use glam::Vec3;

fn posed(rig: &faplay::rig::Rig, fap: u8, value: f32) -> Vec<Vec3> {
    let mut v = [0.0; faplay::mpeg4::NUM_CHANNELS];
    v[fap as usize - 1] = value;
    faplay::fat::pose_once(&rig.head, &rig.fat, &v).swap_remove(rig.skin)
}

#[test]
fn each_fap_moves_its_point_by_its_value_in_fapu() {
    let (rig, amplitudes) = faplay::rig::ict().unwrap();
    assert!(rig.warnings.is_empty(), "{:?}", rig.warnings);
    // Every side of the mapping got an amplitude (none was left out).
    let sides: usize = faplay::rig::ICT_FAPS
        .iter()
        .map(|m| usize::from(!m.positive.is_empty()) + usize::from(!m.negative.is_empty()))
        .sum();
    assert_eq!(amplitudes.len(), sides);
    let rest = rig.head.meshes[rig.skin].head_positions();
    let triangles = &rig.head.meshes[rig.skin].triangles;
    for a in &amplitudes {
        let map = faplay::rig::ICT_FAPS
            .iter()
            .find(|m| m.fap == a.fap)
            .unwrap();
        let info = faplay::mpeg4::fap(a.fap).unwrap();
        let label = match map.point {
            faplay::fat::AmplitudePoint::Own => info.feature_points[0],
            faplay::fat::AmplitudePoint::Other(l) => l,
            faplay::fat::AmplitudePoint::Farthest => continue,
        };
        let sp = rig.feature_points.points[&Label::parse(label).unwrap()];
        let p = posed(&rig, a.fap, a.amplitude);
        let moved = sp.locate(&p, triangles) - sp.locate(&rest, triangles);
        let along = moved.dot(Vec3::from(info.direction).normalize());
        let unit = rig.fat.fapu.for_fap(a.fap);
        // A is rounded to an integer: off by at most half a FAPU, plus the shapes' quantization.
        assert!(
            (along - a.amplitude * unit).abs() <= 0.5 * unit + 1e-3,
            "FAP {} at {}: {label} moved {along} along its direction, want {}",
            a.fap,
            a.amplitude,
            a.amplitude * unit
        );
    }
}

#[test]
fn the_smile_fap_plays_icts_authored_smile() {
    let (rig, amplitudes) = faplay::rig::ict().unwrap();
    let a = amplitudes
        .iter()
        .find(|a| a.fap == 12 && a.amplitude > 0.0)
        .unwrap()
        .amplitude;
    // mouthSmile_L's largest-moving vertex, as `FaceXModel/mouthSmile_L.obj` @ da5f95a (MIT)
    // has it (tests/ict_shapes.rs); the bundled file keeps 16 bits and drops motion under
    // 1/1000 of the largest (1.576).
    let p = posed(&rig, 12, a)[6156];
    assert!(
        p.distance(Vec3::new(3.15815, -2.42488, 9.31287)) < 2e-3,
        "{p}"
    );
    // FAP 12's negative side is the frown, not the smile reversed.
    let frown = posed(&rig, 12, -100.0)[6156] - rig.head.meshes[rig.skin].head_positions()[6156];
    let smile = posed(&rig, 12, 100.0)[6156] - rig.head.meshes[rig.skin].head_positions()[6156];
    assert!(frown.y < 0.0 && smile.y > 0.0 && (frown + smile).length() > 0.1 * smile.length());
}

#[test]
fn ict_clones_onto_song() {
    let (ict, _) = faplay::rig::ict().unwrap();
    let song = faplay::rig::song(Default::default()).unwrap();
    let (fat, _) = faplay::clone::clone_fat(
        &ict.clone_source(),
        &song.head,
        &song.feature_points,
        &Default::default(),
        &faplay::progress::no_progress,
    )
    .unwrap();
    let mut v = [0.0; faplay::mpeg4::NUM_CHANNELS];
    v[11] = 300.0;
    let p = faplay::fat::pose_once(&song.head, &fat, &v);
    let corner = song.feature_points.points[&Label::parse("2.4").unwrap()];
    let mesh = &song.head.meshes[corner.mesh];
    // pose_once gives the head frame.
    let rest = corner.locate(&mesh.head_positions(), &mesh.triangles);
    let now = corner.locate(&p[corner.mesh], &mesh.triangles);
    let unit = fat.fapu.for_fap(12);
    // raise_l_cornerlip 300 raises Song's left corner, by the order of 300 of its FAPU.
    let up = (now - rest).y;
    assert!(
        up > 100.0 * unit && up < 600.0 * unit,
        "{up} vs {}",
        300.0 * unit
    );
}

#[test]
fn clone_with_source_ict_carries_icts_faps_not_songs() {
    let dir = common::scratch("ict-source-cli");
    let out = dir.join("cloned.json");
    let head = common::repo("assets/ict-facekit/generic_neutral_mesh.obj");
    common::faplay_ok(&[
        "clone",
        "--head",
        head.to_str().unwrap(),
        "--source",
        "ict",
        "-o",
        out.to_str().unwrap(),
    ]);
    let target = faplay::head::load_head(&head).unwrap().head;
    let fat = faplay::fat::read_fat_json(&out, &target).unwrap();
    let faps = fat.faps();
    // ICT's mapping has the smile but no outer-lip FAPs (51–60), which Song has.
    assert!(faps.contains(&12), "{faps:?}");
    assert!(!faps.contains(&51), "{faps:?}");
}
