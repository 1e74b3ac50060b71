//! ICT-FaceKit's authored shapes as a FAT (`assets/ict-facekit/ict_shapes.fat.json`): the file
//! loads onto the shipped neutral head and each FAP at its amplitude reproduces its shape.
use crate::common;

use faplay::rig::{FatOrigin, Rig, RigRequest, load_rig};
use glam::Vec3;

/// (FAP, amplitude, the shape's largest-moving vertex, its position in the shape OBJ). Copied
/// from ICT-FaceKit `FaceXModel/{jawOpen, mouthSmile_L, mouthFunnel, eyeBlink_L,
/// browInnerUp_L}.obj` @ da5f95a607f5e6b37755b38d3385d7f2853732e5 (MIT), which the repository
/// does not carry; amplitudes as `examples/import_ict_shapes.rs` chose them.
const SHAPES: [(u8, f32, usize, [f32; 3]); 5] = [
    (3, 1360.0, 964, [2.27374e-12, -9.48676, 8.11435]),
    (12, 474.0, 6156, [3.15815, -2.42488, 9.31287]),
    (16, 320.0, 5979, [-0.750166, -4.47832, 12.2443]),
    (19, 1024.0, 25452, [3.37856, 2.37915, 10.2625]),
    (31, 99.0, 4195, [2.04364, 5.94563, 10.5559]),
];

fn rig() -> Rig {
    load_rig(
        &RigRequest {
            head: Some(common::repo("assets/ict-facekit/generic_neutral_mesh.obj")),
            fat: Some(common::repo("assets/ict-facekit/ict_shapes.fat.json")),
            ..Default::default()
        },
        &faplay::progress::no_progress,
    )
    .unwrap()
}

fn posed_at(rig: &Rig, fap: u8, value: f32) -> Vec<Vec3> {
    let mut v = [0.0; faplay::mpeg4::NUM_CHANNELS];
    v[fap as usize - 1] = value;
    faplay::fat::pose_once(&rig.head, &rig.fat, &v).remove(0)
}

#[test]
fn each_fap_at_its_amplitude_is_its_shape() {
    let rig = rig();
    assert!(matches!(rig.fat_origin, FatOrigin::Json(_)));
    assert_eq!(rig.fat.faps(), [3, 12, 16, 19, 31]);
    let neutral = &rig.head.meshes[0].positions;
    for (fap, amplitude, vertex, truth) in SHAPES {
        let def = rig.fat.meshes.iter().find(|d| d.fap == fap).unwrap();
        assert!(
            (11_000..20_000).contains(&def.vertices.len()),
            "FAP {fap}: {} vertices",
            def.vertices.len()
        );
        let posed = posed_at(&rig, fap, amplitude);
        // The shape's own vertex, to the OBJ's 6 digits and the table's 6 significant digits.
        let got = posed[vertex];
        assert!(
            got.distance(Vec3::from(truth)) < 1e-4,
            "FAP {fap} vertex {vertex}: {got} vs the shape's {truth:?}"
        );
        // Every entry: posed − neutral = amplitude · FAPU · d; every other vertex stays.
        let scale = amplitude * rig.fat.fapu.for_fap(fap);
        let mut listed = vec![false; neutral.len()];
        for (k, &v) in def.vertices.iter().enumerate() {
            let want = neutral[v as usize] + scale * def.displacements_of(k)[0];
            assert!(posed[v as usize].distance(want) < 1e-5, "FAP {fap} v {v}");
            listed[v as usize] = true;
        }
        for (i, p) in posed.iter().enumerate() {
            assert!(listed[i] || *p == neutral[i], "FAP {fap}: vertex {i} moved");
        }
    }
}

#[test]
fn a_fap_moves_its_feature_point_by_its_value_in_fapu() {
    // MPEG-4's meaning, which the amplitudes were chosen to keep: value F moves the FAP's point
    // F FAPU along its direction (blink excepted: ICT's 3.1 is on the iris, which stays).
    let rig = rig();
    for fap in [3u8, 12, 16, 31] {
        let info = faplay::mpeg4::fap(fap).unwrap();
        let label = info.feature_points[0];
        let sp = rig.feature_points.points[&faplay::head::Label::parse(label).unwrap()];
        let posed = posed_at(&rig, fap, 100.0);
        let moved = sp.locate(&posed, &rig.head.meshes[0].triangles)
            - rig.feature_points.position(label, &rig.head).unwrap();
        let along = moved.dot(Vec3::from(info.direction).normalize()) / rig.fat.fapu.for_fap(fap);
        // Within the amplitude's rounding to an integer (under 0.5 of ~100-1400).
        assert!((along - 100.0).abs() < 0.6, "FAP {fap}: {along} FAPU");
    }
}

#[test]
fn faplay_pose_writes_jaw_open() {
    let dir = common::scratch("ict-shapes");
    let out = dir.join("jaw.obj");
    common::faplay_ok(&[
        "pose",
        "--head",
        common::repo("assets/ict-facekit/generic_neutral_mesh.obj")
            .to_str()
            .unwrap(),
        "--fat",
        common::repo("assets/ict-facekit/ict_shapes.fat.json")
            .to_str()
            .unwrap(),
        "--fap",
        "open_jaw=1360",
        "-o",
        out.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&out).unwrap();
    let v: Vec<Vec3> = text
        .lines()
        .filter_map(|l| l.strip_prefix("v "))
        .map(|l| {
            let c: Vec<f32> = l
                .split_whitespace()
                .take(3)
                .map(|x| x.parse().unwrap())
                .collect();
            Vec3::new(c[0], c[1], c[2])
        })
        .collect();
    assert_eq!(v.len(), 26_719);
    let (_, _, vertex, truth) = SHAPES[0];
    assert!(
        v[vertex].distance(Vec3::from(truth)) < 1e-4,
        "{}",
        v[vertex]
    );
}
