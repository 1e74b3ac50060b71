//! Cloning FATs (Vila Mani & Ostermann): identity and similarity invariance on Song.
use crate::common;
use crate::testkit;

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
        let (fat, report) = clone_fat(
            &source.clone_source(),
            &head,
            &fp,
            &options,
            &faplay::progress::no_progress,
        )
        .unwrap();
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
        Interpolator::Bspline,
    ] {
        let options = CloneOptions {
            interpolator,
            ..Default::default()
        };
        let (fat, _) = clone_fat(
            &source.clone_source(),
            &head,
            &fp,
            &options,
            &faplay::progress::no_progress,
        )
        .unwrap();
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
    let e = clone_fat(
        &source.clone_source(),
        &head,
        &fp,
        &CloneOptions::default(),
        &faplay::progress::no_progress,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("9.15"), "{e}");
    let (head, mut fp) = target(&source, Mat3::IDENTITY, Vec3::ZERO, 1.0);
    let keep: Vec<_> = fp.points.keys().copied().take(6).collect();
    fp.points.retain(|l, _| keep.contains(l));
    let e = clone_fat(
        &source.clone_source(),
        &head,
        &fp,
        &CloneOptions::default(),
        &faplay::progress::no_progress,
    )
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
    let e = clone_fat(
        &source.clone_source(),
        &head,
        &fp,
        &CloneOptions::default(),
        &faplay::progress::no_progress,
    )
    .unwrap_err()
    .to_string();
    // Every left/right twin is on the wrong side and no fit can tell which: all are dropped,
    // and the midline points left are too few.
    assert!(e.contains("dropped as misplaced: 2.4 2.5"), "{e}");
}

/// ICT-FaceKit (shipped, with points from its iBUG landmarks), cloned from Song.
fn ict(distance: Distance, interpolator: Interpolator) -> faplay::rig::Rig {
    let request = faplay::rig::RigRequest {
        head: Some(common::repo("assets/ict-facekit/generic_neutral_mesh.obj")),
        clone: CloneOptions {
            distance,
            interpolator,
            ..Default::default()
        },
        ..Default::default()
    };
    faplay::rig::load_rig(&request, &faplay::progress::no_progress).unwrap()
}

#[test]
fn upper_lip_faps_barely_move_ictfacekits_lower_lip() {
    // Regression: plain closest-point correspondence let FAP 8 move ICT's lower lip by 74 % of
    // the upper lip's motion; the lip-side-aware projection keeps it under 1 %. Surface distance
    // alone did not help on ICT (139 % for FAP 4 before that fix): its mouth socket joins the
    // inner sides of both lips, so edge paths from 2.2 reach the lower lip's inside quickly.
    // NOTE: unfolding the folds at the bench's amplitude (`CloneOptions::unfold`) lets the
    // B-spline's FAP 55 move the lower lip 1.15 % (Wu and the default Wendland stay under 1 %):
    // vertices off the lips' sides, between the corners, average with the upper lip's.
    for (interpolator, most) in [
        (Interpolator::Wu, 0.01),
        (Interpolator::Wendland, 0.01),
        (Interpolator::Bspline, 0.012),
    ] {
        let rig = ict(Distance::Euclidean, interpolator);
        for fap in [4u8, 8, 9, 51, 55, 56] {
            let (bleed, _) = common::lower_lip_bleed(&rig.head, &rig.feature_points, &rig.fat, fap);
            assert!(
                bleed < most,
                "{interpolator:?} FAP {fap}: the lower lip moves {:.2} % of the upper lip's",
                100.0 * bleed
            );
        }
    }
}

/// The fidelity benchmark's case (a1) at test size: Song cloned onto a re-triangulated,
/// warped copy of itself, scored against the warp of its own motion, so the motion is carried
/// by the back-mapping G as the warp carries it (`Motion::Difference`).
fn warped_song_scores(interpolator: Interpolator) -> testkit::ComboScore {
    use testkit::*;
    let song = song_with_nose_bottom().unwrap();
    let faps = [4u8, 5, 19, 20, 21, 22, 31, 51, 52];
    let case = warped_case(
        "a1",
        "Song",
        "Song",
        song,
        WarpKind::StretchBend,
        &faps,
        &|rig, fap| value_moving(rig, fap, 0.03),
        false,
    );
    // Unfolding off: the truth is the warp of Song's own motion, folds and all, and the
    // warped copy's denser triangles would have FAP 21's fold past closure taken out (15.8 %
    // off with it; bench clone measures what unfolding costs the warps).
    score_case(
        &case,
        &CloneOptions {
            interpolator,
            motion: faplay::clone::Motion::Difference,
            unfold: false,
            ..Default::default()
        },
    )
}

#[test]
fn regression_songs_eyelid_meshes_stayed_still_when_cloned() {
    // Cloning only the skin left Song's separate eyelid meshes still: FAPs 19-22 were 33 % off.
    // Every mesh now takes the tables of the source mesh of its role.
    let score = warped_song_scores(Interpolator::Wu);
    for s in score.faps.iter().filter(|s| (19..=22).contains(&s.fap)) {
        assert!(
            s.relative < 0.1,
            "FAP {}: {:.1} % off",
            s.fap,
            100.0 * s.relative
        );
    }
}

#[test]
fn regression_lip_contact_vertices_took_the_other_lips_motion() {
    // Vertices where Song's lips meet lay just below the straight lip line and took the lower
    // lip's motion (13 % bleed for FAP 5, 46 % error for FAP 4); surface distance from 2.2 and
    // 2.3 now decides their side.
    for interpolator in [Interpolator::Wu, Interpolator::Bspline] {
        let score = warped_song_scores(interpolator);
        assert!(score.failed.is_none(), "{:?}", score.failed);
        for s in &score.faps {
            assert!(
                s.bleed.is_none_or(|b| b < 0.01),
                "{interpolator:?} FAP {}: bleed {:?}",
                s.fap,
                s.bleed
            );
            // Before the fix: FAP 4 46 %, FAP 5 31 % off.
            if [4, 5].contains(&s.fap) {
                assert!(
                    s.relative < 0.1,
                    "{interpolator:?} FAP {}: {:.1} % off",
                    s.fap,
                    100.0 * s.relative
                );
            }
        }
        // Goal of the benchmark: no vertex off by more than 2 % of the diagonal (these FAPs).
        assert!(
            score.max_pct() < 2.0,
            "{interpolator:?}: max error {:.2} % of the diagonal",
            score.max_pct()
        );
    }
}

/// ICT-FaceKit (its authored tables set aside) cloned from the default Song with `options`,
/// and Song.
fn ict_cloned(options: CloneOptions) -> (Rig, Fat, Rig) {
    let ict = faplay::rig::load_rig(
        &faplay::rig::RigRequest {
            head: Some(common::repo("assets/ict-facekit/generic_neutral_mesh.obj")),
            fat: Some(common::repo("assets/ict-facekit/ict_shapes.fat.json")),
            ..Default::default()
        },
        &faplay::progress::no_progress,
    )
    .unwrap();
    let source = song(Default::default()).unwrap();
    let (fat, _) = clone_fat(
        &source.clone_source(),
        &ict.head,
        &ict.feature_points,
        &options,
        &faplay::progress::no_progress,
    )
    .unwrap();
    (ict, fat, source)
}

/// Tear metrics of `values` on `rig`'s skin posed by `fat`, edges across its lid and lip
/// lines left out of the strain (as `bench clone` and `faplay info` measure).
fn skin_tears(
    rig: &Rig,
    fat: &Fat,
    values: &faplay::fat::FapValues,
) -> faplay::geometry::TearMetrics {
    let slits = faplay::clone::SlitSides::of(&rig.feature_points, &rig.head, rig.skin);
    faplay::fat::skin_tears(&rig.head, fat, rig.skin, values, &|a, b| slits.apart(a, b))
}

/// The smile (FAPs 12 + 13 = 300) on ICT-FaceKit cloned from the default Song: its
/// tears with the edges across the lip and lid lines left out, and over every edge (as the
/// issue measured).
fn ict_smile_tears(
    options: CloneOptions,
) -> (faplay::geometry::TearMetrics, faplay::geometry::TearMetrics) {
    let (ict, fat, _) = ict_cloned(options);
    let mut smile = [0.0; faplay::mpeg4::NUM_CHANNELS];
    smile[11] = 300.0;
    smile[12] = 300.0;
    let every = faplay::fat::skin_tears(&ict.head, &fat, ict.skin, &smile, &|_, _| false);
    (skin_tears(&ict, &fat, &smile), every)
}

#[test]
fn cloning_adds_no_tear_to_a_smile_on_ictfacekit() {
    // Measured (bench clone, docs/cloning.md "Tears"): 163 flipped triangles and strain p99.9
    // 5.6 from Song's exact tables by the paper's steps alone; 0 and 0.43 with the mappings
    // smoothed; with the motion transported per FAPU (no G), 0 and 0.51 before smoothing where
    // rougher than the source and 0 and 0.40 after. ICT's own authored smile, scaled alike: 3
    // and 0.24. The goal: at most 4 flips and p99.9 at most twice the authored smile's
    // 0.29.
    let paper = CloneOptions {
        smooth_jumps: false,
        unfold: false,
        ..Default::default()
    };
    let ((raw, _), (smoothed, every)) =
        (ict_smile_tears(paper), ict_smile_tears(Default::default()));
    assert!(
        smoothed.strain_p999 < 0.85 * raw.strain_p999 && smoothed.flipped <= raw.flipped,
        "smoothing must lower the tears: {raw:?} → {smoothed:?}"
    );
    // The goal as the issue measured it, over every edge.
    assert!(
        every.flipped <= 4 && every.strain_p999 <= 2.0 * 0.29,
        "{every:?}"
    );
    // NOTE: over every edge the largest strain (one edge, across the lip line) rose from 0.73
    // to 1.37 once the folds at the bench's amplitude were unfolded (ICT's authored smile:
    // 1.22), and p99.9 fell to 0.29; off the lip line, 0.49 and 0.20.
    assert!(
        smoothed.strain_p999 <= 2.0 * 0.20 && smoothed.strain_max < 0.75,
        "{smoothed:?}"
    );
}

#[test]
fn regression_cloned_mouth_corner_folded_98_triangles_where_song_folds_12() {
    // Song → ICT-FaceKit at the tear bench's amplitude (Song's most-moved vertex 3 % of its
    // diagonal) turned 98 triangles over at FAP 12 and 111 at FAP 55 where Song turns 12 and
    // 15: a fold on Song's coarse mesh lands on many more of ICT's dense triangles, and F
    // squeezes some of ICT's into one of Song's. Unfolding leaves none more than Song's.
    let (ict, fat, source) = ict_cloned(Default::default());
    for fap in [10u8, 12, 55, 61] {
        let value =
            faplay::fat::value_moving(&source.head, &source.fat, fap, faplay::fat::TEAR_FRACTION);
        let values = faplay::fat::one_fap(fap, value);
        let own = skin_tears(&source, &source.fat, &values);
        let cloned = skin_tears(&ict, &fat, &values);
        assert!(
            cloned.flipped <= own.flipped,
            "FAP {fap} = {value:.0}: {} flipped on the clone, {} on Song",
            cloned.flipped,
            own.flipped
        );
    }
    // Unfolding off, the fold is there: the test can fail.
    let (_, folded, _) = ict_cloned(CloneOptions {
        unfold: false,
        ..Default::default()
    });
    let value =
        faplay::fat::value_moving(&source.head, &source.fat, 12, faplay::fat::TEAR_FRACTION);
    let values = faplay::fat::one_fap(12, value);
    assert!(skin_tears(&ict, &folded, &values).flipped > 24);
}

#[test]
fn bench_clone_reads_shared_data_from_the_folder_it_is_given_and_says_what_it_skipped() {
    // The ICT identities come from --data; an empty folder skips case (d) and the
    // sensitivity with a note naming what is missing, instead of reading a fixed path.
    let empty = common::scratch("bench-shared");
    let report = testkit::run_clone_bench(&testkit::CloneBenchOptions {
        quick: true,
        data: Some(empty.clone()),
        parts: "ds".into(),
        ..Default::default()
    })
    .unwrap();
    assert!(report.cases.is_empty() && report.sensitivity.is_empty());
    assert!(
        report.notes.iter().any(|n| n.contains("skipped")
            && n.contains(&empty.join("ict-facekit").display().to_string())),
        "{:?}",
        report.notes
    );
}
