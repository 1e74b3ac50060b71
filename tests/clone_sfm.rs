//! Cloning the bundled head (Song) onto Surrey Face Model identities: upper-lip FAPs must not
//! drag the lower lip along.
use crate::common;
use crate::testkit;

use faplay::clone::{CloneOptions, Distance, Interpolator, Motion, clone_fat};
use testkit::{SfmModel, sfm_feature_points};

fn model() -> SfmModel {
    SfmModel::read(&common::repo("assets/eos-sfm/sfm_shape_3448.bin")).unwrap()
}

#[test]
fn upper_lip_faps_barely_move_an_sfm_lower_lip() {
    let source = faplay::rig::song(Default::default()).unwrap();
    let m = model();
    // The mean and one drawn identity (first ten modes, in standard deviations).
    let drawn = [1.2, -0.8, 0.5, 1.5, -1.1, 0.3, -0.6, 0.9, -1.4, 0.7];
    let mut failures = Vec::new();
    for (who, coefficients) in [("mean", &[][..]), ("drawn", &drawn[..])] {
        let head = m.head(&m.identity(coefficients)).unwrap();
        let fp = sfm_feature_points(&head).unwrap();
        for (distance, interpolator) in [
            (Distance::Euclidean, Interpolator::Wu),
            (Distance::Euclidean, Interpolator::Bspline),
            (Distance::Surface, Interpolator::Wu),
        ] {
            let options = CloneOptions {
                distance,
                interpolator,
                // NOTE: as `faplay` does: surface distance interpolates exactly. With the
                // default smoothing (0.03) the drawn identity's closed lips lose FAP 55/56 here
                // (their feature point does not move): smoothing was measured with Euclidean
                // distance only.
                smoothing: match distance {
                    Distance::Surface => 0.0,
                    Distance::Euclidean => CloneOptions::default().smoothing,
                },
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
            // Control: the region is the lower lip, which FAP 5 (raise_b_midlip) does move.
            let (own, _) = common::lower_lip_bleed(&head, &fp, &fat, 5);
            assert!(
                own > 0.5,
                "{who} {distance:?} {interpolator:?}: FAP 5 moves the lower lip only {own}"
            );
            for fap in [4u8, 8, 9, 51, 55, 56] {
                let (bleed, up) = common::lower_lip_bleed(&head, &fp, &fat, fap);
                eprintln!(
                    "{who} {distance:?} {interpolator:?} FAP {fap}: upper lip moves {up:.3} mm, lower lip {:.4} % of that",
                    100.0 * bleed
                );
                if bleed.is_nan() || bleed >= 0.01 {
                    failures.push(format!(
                        "{who} {interpolator:?} FAP {fap}: {:.2} %",
                        100.0 * bleed
                    ));
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "the lower lip moves more than 1 % of the upper lip's motion: {failures:?}"
    );
}

/// The benchmark's Surrey identity 1 (case b1, the quick run's): the Surrey mean as source.
fn surrey_identity_1() -> testkit::FidelityCase {
    use testkit::{CloneBenchOptions, fidelity_cases};
    fidelity_cases(&CloneBenchOptions {
        quick: true,
        parts: "b".into(),
        ..Default::default()
    })
    .unwrap()
    .into_iter()
    .next()
    .expect("a Surrey case")
}

/// [`surrey_identity_1`] cloned with `options`: its name and median relative error.
fn surrey_identity_1_median(options: CloneOptions) -> (String, f32) {
    let case = surrey_identity_1();
    let score = testkit::score_case(&case, &options);
    assert!(score.failed.is_none(), "{:?}", score.failed);
    (case.name.clone(), score.median_relative())
}

#[test]
fn regression_surrey_mouth_corners_took_the_other_lips_motion() {
    // Surrey's mouth is open in the mesh and closed in space: by its corners a lower-lip vertex
    // behind the lip line lies above it, 1.8× as far from 2.2 as from 2.3 (short of the 2:1
    // that decides a side), so it took the side of the line, the upper lip, while its twin on
    // the upper lip lies 0.02 % of the diagonal away. Cloned, each took the other's motion:
    // FAP 3 (surprise, the jaw) 2.79 % of the diagonal off on identity 1, 6.25 % on identity 2.
    // Undecided band vertices now take the side of the nearest decided one along the surface.
    let case = surrey_identity_1();
    let score = testkit::score_case(&case, &CloneOptions::default());
    assert!(score.failed.is_none(), "{:?}", score.failed);
    let jaw = score
        .faps
        .iter()
        .find(|f| f.fap == 3)
        .expect("FAP 3 is a case");
    eprintln!(
        "{}: FAP 3 worst vertex {:.2} % of the diagonal, near {}",
        case.name, jaw.max_pct, jaw.worst_at
    );
    assert!(
        jaw.max_pct <= 2.0,
        "FAP 3's worst vertex is {:.2} % of the diagonal off, near {}",
        jaw.max_pct,
        jaw.worst_at
    );
}

#[test]
fn the_correspondence_onto_a_surrey_identity_lands_near_each_vertexs_own_place() {
    // Source and target share the model's topology, so where F and the closest point put each
    // target vertex on the source has a truth: the source's vertex of the same index. Measured
    // 2026-12-24 on identity 1: median 0.30 %, p99 2.8 % of the diagonal (README, "Other people").
    use testkit::landing;
    let case = surrey_identity_1();
    let l = landing(&case, &CloneOptions::default())
        .expect("the Surrey mean and its identities share a topology")
        .unwrap();
    let skin = case.target_points.skin_mesh(&case.target);
    assert_eq!(l.per_vertex.len(), case.target.meshes[skin].positions.len());
    assert!(
        l.per_vertex.iter().all(Option::is_some),
        "a vertex reads no skin"
    );
    let (median, p99) = (l.quantile(0.5), l.quantile(0.99));
    eprintln!(
        "{}: landing median {median:.3}, p99 {p99:.3} % of the diagonal",
        case.name
    );
    assert!(median < 0.5 && p99 < 5.0, "median {median}, p99 {p99}");
    // A head of another topology has no such truth.
    let song = testkit::song_with_nose_bottom().unwrap();
    let other = testkit::FidelityCase {
        source: song,
        ..case
    };
    assert!(landing(&other, &CloneOptions::default()).is_none());
}

#[test]
fn regression_the_bspline_cloned_other_people_three_times_worse_than_an_rbf() {
    // Near-interpolating (smoothness 1e-3), the B-spline's G bent its Jacobian between points
    // that differ by identity and carried each FAP's motion askew: Surrey identity 1 at 30 %
    // median error against Wendland's 9 %. As a smoothing spline it is within 1.1× of it.
    // The motion through G, which this regression was about (the default skips G since).
    let median = |interpolator| {
        surrey_identity_1_median(CloneOptions {
            interpolator,
            motion: Motion::Difference,
            ..Default::default()
        })
    };
    let ((name, rbf), (_, bspline)) = (
        median(Interpolator::Wendland),
        median(Interpolator::Bspline),
    );
    eprintln!("{name}: Wendland {rbf:.3}, B-spline {bspline:.3}");
    assert!(
        bspline < 1.3 * rbf,
        "the B-spline's median error {bspline:.3} is over 1.3× Wendland's {rbf:.3}"
    );
}

#[test]
fn regression_cloned_motion_followed_gs_stretch_between_two_people() {
    // Carried through G (source → target), each FAP's motion turned and stretched with G's
    // Jacobian, fitted between feature points that differ by identity: Surrey identity 1 at
    // 9.0 % median error, whose truth is the same expression delta on the other face. Carried
    // over per FAPU (the default) it is 3.9 % (docs/cloning.md).
    let median = |motion| {
        surrey_identity_1_median(CloneOptions {
            motion,
            ..Default::default()
        })
    };
    let ((name, through_g), (_, transported)) =
        (median(Motion::Difference), median(Motion::Transported));
    eprintln!("{name}: through G {through_g:.3}, per FAPU {transported:.3}");
    assert_eq!(CloneOptions::default().motion, Motion::Transported);
    assert!(
        transported < 0.05 && transported < 0.6 * through_g,
        "per FAPU {transported:.3} against {through_g:.3} through G"
    );
}

#[test]
fn regression_surrey_tear_misses_lay_across_its_closed_lids_and_lips() {
    // Song → the ten Surrey identities met the tear goal on 50–51 of 52 poses (bench clone,
    // 2026-12-23): strain p99.9 1.5–2.0× Song's at the middle brows (FAPs 33/34) and shift_jaw
    // (15). The edges past it lay across Surrey's closed lid and lip lines, where the upper lid
    // rises off the lower and the jaw slides the lower lip along the upper, by design; Song's
    // eyes and mouth are open, with no edges there. Left out of the strain, as `bench clone`
    // and `faplay info` measure, every one of those poses is within the goal; here on one
    // drawn identity (the bench draws its ten from all 63 modes), where the slits' edges must
    // still carry the top of the strain.
    use faplay::clone::SlitSides;
    use faplay::fat::{TEAR_FRACTION, one_fap, skin_tears, value_moving};
    let source = faplay::rig::song(Default::default()).unwrap();
    let m = model();
    let drawn = [1.2, -0.8, 0.5, 1.5, -1.1, 0.3, -0.6, 0.9, -1.4, 0.7];
    let head = m.head(&m.identity(&drawn)).unwrap();
    let fp = sfm_feature_points(&head).unwrap();
    let (fat, _) = clone_fat(
        &source.clone_source(),
        &head,
        &fp,
        &CloneOptions::default(),
        &faplay::progress::no_progress,
    )
    .unwrap();
    let skin = fp.skin_mesh(&head);
    let slits = SlitSides::of(&fp, &head, skin);
    let source_slits = SlitSides::of(&source.feature_points, &source.head, source.skin);
    let mut strained = Vec::new();
    for fap in [33u8, 34, 15] {
        let values = one_fap(
            fap,
            value_moving(&source.head, &source.fat, fap, TEAR_FRACTION),
        );
        let own = skin_tears(&source.head, &source.fat, source.skin, &values, &|a, b| {
            source_slits.apart(a, b)
        });
        let every = skin_tears(&head, &fat, skin, &values, &|_, _| false);
        let off = skin_tears(&head, &fat, skin, &values, &|a, b| slits.apart(a, b));
        eprintln!(
            "FAP {fap}: p99.9 {:.3} every edge, {:.3} with the {} across the slits left out; Song {:.3}",
            every.strain_p999, off.strain_p999, off.left_out, own.strain_p999
        );
        assert!(
            off.left_out > 0 && off.left_out < every.edges / 20,
            "{off:?}"
        );
        assert!(
            off.strain_p999 <= 1.5 * own.strain_p999 && off.flipped <= own.flipped,
            "FAP {fap}: {off:?} against Song's {own:?}"
        );
        // NOTE: since the lip sides follow an open mouth's edges (2026-12-24) this identity
        // meets the goal with every edge counted on both heads too (p99.9 0.98 / 1.01 / 0.89);
        // the slits' edges still carry the top of the strain (0.76 / 0.74 / 0.89 without
        // them), which is what leaving them out is for.
        if every.strain_p999 > 1.2 * off.strain_p999 {
            strained.push(fap);
        }
    }
    assert!(
        !strained.is_empty(),
        "the slits' edges must carry the strain's top on some pose: else the test shows nothing"
    );
}
