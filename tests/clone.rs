//! Cloning FATs (Vila Mani & Ostermann): identity and similarity invariance on Song.
mod common;

use faplay::clone::{CloneOptions, Distance, Interpolator, clone_fat};
use faplay::fat::Fat;
use faplay::head::{FeaturePoints, Head};
use faplay::mpeg4::Fapu;
use faplay::rig::{Rig, song};
use glam::{Mat3, Vec3};

/// Song's skin alone, moved by `m` (linear) and `t`, with its feature points and FAPU
/// scaled by `scale` (the FAPU of a similar head).
fn target(rig: &Rig, m: Mat3, t: Vec3, scale: f32) -> (Head, FeaturePoints) {
    let mut skin = rig.head.meshes[rig.skin].clone();
    skin.positions = skin.positions.iter().map(|p| m * *p + t).collect();
    let head = Head {
        source: "target".into(),
        meshes: vec![skin],
    };
    let mut fp = rig.feature_points.clone();
    fp.points.retain(|_, sp| sp.mesh == rig.skin);
    fp.points.values_mut().for_each(|sp| sp.mesh = 0);
    fp.anchors.clear();
    let f = rig.fat.fapu;
    fp.declared_fapu = Some(Fapu {
        irisd: f.irisd * scale,
        es: f.es * scale,
        ens: f.ens * scale,
        mns: f.mns * scale,
        mw: f.mw * scale,
    });
    (head, fp)
}

/// Max over every source skin entry of |d_target − R d_source|, relative to the largest |d|.
fn worst_relative_error(source: &Rig, cloned: &Fat, r: Mat3) -> f32 {
    let mut worst = 0f32;
    let mut biggest = 0f32;
    for def in source.fat.meshes.iter().filter(|d| d.mesh == source.skin) {
        let Some(c) = cloned.meshes.iter().find(|c| c.fap == def.fap) else {
            panic!("FAP {} was not cloned", def.fap)
        };
        for (k, &v) in def.vertices.iter().enumerate() {
            let want = r * def.displacements_of(k)[0];
            biggest = biggest.max(want.length());
            let got = c
                .vertices
                .binary_search(&v)
                .map_or(Vec3::ZERO, |i| c.displacements_of(i)[0]);
            worst = worst.max(got.distance(want));
        }
    }
    worst / biggest
}

#[test]
fn cloning_a_head_onto_itself_gives_its_own_tables() {
    let source = song(Default::default()).unwrap();
    let (head, fp) = target(&source, Mat3::IDENTITY, Vec3::ZERO, 1.0);
    for distance in [Distance::Euclidean, Distance::Surface] {
        let options = CloneOptions {
            distance,
            ..Default::default()
        };
        let (fat, report) = clone_fat(&source, &head, &fp, &options).unwrap();
        // 45 labels less the eyeballs (3.5, 3.6), the tongue (6.1-6.4) and 8.3/8.4, merged into 2.4/2.5.
        assert_eq!(report.pairs.len(), 37, "{:?}", report.pairs);
        assert!(
            report.dropped.is_empty(),
            "2.4/8.3 coincide on both heads: merged, not dropped: {:?}",
            report.dropped
        );
        let e = worst_relative_error(&source, &fat, Mat3::IDENTITY);
        assert!(
            e < 1e-3,
            "{distance:?}: identity clone off by {e} of the largest displacement"
        );
    }
}

#[test]
fn a_similar_head_gets_exactly_transformed_displacements() {
    let source = song(Default::default()).unwrap();
    let r = Mat3::from_rotation_y(0.35) * Mat3::from_rotation_x(-0.1);
    let scale = 2.5;
    let (head, fp) = target(&source, r * scale, Vec3::new(100.0, -20.0, 7.0), scale);
    for interpolator in [
        Interpolator::Wu,
        Interpolator::Wendland,
        Interpolator::Multiquadric,
        Interpolator::Cubic,
    ] {
        let options = CloneOptions {
            interpolator,
            ..Default::default()
        };
        let (fat, _) = clone_fat(&source, &head, &fp, &options).unwrap();
        let e = worst_relative_error(&source, &fat, r);
        assert!(e < 2e-3, "{interpolator:?}: off by {e}");
        assert_eq!(fat.fapu.mns, source.fat.fapu.mns * scale);
    }
}

#[test]
fn too_few_or_missing_points_are_named() {
    let source = song(Default::default()).unwrap();
    let (head, mut fp) = target(&source, Mat3::IDENTITY, Vec3::ZERO, 1.0);
    fp.declared_fapu = None;
    let e = clone_fat(&source, &head, &fp, &CloneOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("9.15"), "{e}");
    let (head, mut fp) = target(&source, Mat3::IDENTITY, Vec3::ZERO, 1.0);
    let keep: Vec<_> = fp.points.keys().copied().take(6).collect();
    fp.points.retain(|l, _| keep.contains(l));
    let e = clone_fat(&source, &head, &fp, &CloneOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("only 6 feature points"), "{e}");
}

#[test]
fn a_mirrored_target_is_an_error_naming_the_points() {
    let source = song(Default::default()).unwrap();
    let (head, fp) = target(
        &source,
        Mat3::from_diagonal(Vec3::new(-1.0, 1.0, 1.0)),
        Vec3::ZERO,
        1.0,
    );
    let e = clone_fat(&source, &head, &fp, &CloneOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("misplaced") && e.contains("2.4/2.5"), "{e}");
}
