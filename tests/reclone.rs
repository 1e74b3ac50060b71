//! The editor's re-clone (`faplay::clone::Recloner`) on a real head: after each edit its
//! tables are those of a full `clone_fat` of the same points. Regression: the first
//! incremental re-clone kept correspondences F had moved "little" and differed by 12 %.
use crate::common;

use faplay::clone::{CloneOptions, Recloner, clone_fat};
use faplay::fat::Fat;
use faplay::head::{ClosestPoint, FeaturePoints, Label};
use faplay::rig::{self, RigRequest};

/// Largest difference of any entry between two FATs, over their largest entry; a vertex or a
/// table in one only fails.
fn deviation(a: &Fat, b: &Fat) -> f32 {
    assert_eq!(a.meshes.len(), b.meshes.len(), "as many tables");
    let (mut worst, mut largest) = (0.0f32, 0.0f32);
    for (s, t) in a.meshes.iter().zip(&b.meshes) {
        assert_eq!(
            (s.fap, s.mesh, &s.interval_borders, &s.vertices),
            (t.fap, t.mesh, &t.interval_borders, &t.vertices),
            "the same table"
        );
        for (x, y) in s.displacements.iter().zip(&t.displacements) {
            largest = largest.max(x.length());
            worst = worst.max(x.distance(*y));
        }
    }
    assert!(largest > 0.0);
    worst / largest
}

#[test]
fn re_cloned_tables_equal_a_full_clone_after_each_edit_of_ict() {
    let request = RigRequest {
        head: Some(common::repo("assets/ict-facekit/generic_neutral_mesh.obj")),
        ..Default::default()
    };
    let target = rig::load_rig(&request, &faplay::progress::no_progress).unwrap();
    let source = rig::load_source(&request, &faplay::progress::no_progress).unwrap();
    let options = CloneOptions::default();
    let full = |points: &FeaturePoints| {
        clone_fat(
            &source.clone_source(),
            &target.head,
            points,
            &options,
            &|_| {},
        )
        .unwrap()
        .0
    };
    let es0 = target.feature_points.fapu(&target.head).unwrap().es * 1024.0;
    let mut recloner = Recloner::new(source.clone_source(), &target.head, options);
    let mut points = target.feature_points.clone();
    let (first, _) = recloner.reclone(&points).unwrap();
    // NOTE: 1e-4 of the largest entry, as the editor's goal states; the re-clone runs the
    // same steps on the same inputs, so it is in fact exact.
    let tol = 1e-4;
    assert!(deviation(&full(&points), &first) <= tol);
    // The chin, then a lip midpoint (the lips' sides are found again), each 2 % of ES0 off.
    for label in ["2.1", "2.2"] {
        let l = Label::parse(label).unwrap();
        let sp = points.points[&l];
        let finder = ClosestPoint::new(sp.mesh, &target.head.meshes[sp.mesh]).unwrap();
        let moved = sp.position(&target.head) + glam::Vec3::new(0.02 * es0, 0.01 * es0, 0.0);
        points.points.insert(l, finder.query(moved).unwrap().0);
        let (again, _) = recloner.reclone(&points).unwrap();
        let d = deviation(&full(&points), &again);
        assert!(d <= tol, "after moving {label}: {d}");
    }
    // A removed point changes the pairs.
    points.points.remove(&Label::parse("4.6").unwrap());
    let (third, _) = recloner.reclone(&points).unwrap();
    assert!(
        deviation(&full(&points), &third) <= tol,
        "after removing 4.6"
    );
}
