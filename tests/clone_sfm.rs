//! Cloning the bundled head (Song) onto Surrey Face Model identities: upper-lip FAPs must not
//! drag the lower lip along.
mod common;
#[path = "../testkit/mod.rs"]
mod testkit;

use faplay::clone::{CloneOptions, Distance, Interpolator, clone_fat};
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

#[test]
fn regression_the_bspline_cloned_other_people_three_times_worse_than_an_rbf() {
    // Near-interpolating (smoothness 1e-3), the B-spline's G bent its Jacobian between points
    // that differ by identity and carried each FAP's motion askew: Surrey identity 1 at 30 %
    // median error against Wendland's 9 %. As a smoothing spline it is within 1.1× of it.
    use testkit::{CloneBenchOptions, fidelity_cases, score_case};
    let cases = fidelity_cases(&CloneBenchOptions {
        quick: true,
        parts: "b".into(),
        ..Default::default()
    })
    .unwrap();
    let case = &cases[0];
    let median = |interpolator| {
        let score = score_case(
            case,
            &CloneOptions {
                interpolator,
                ..Default::default()
            },
        );
        assert!(score.failed.is_none(), "{:?}", score.failed);
        score.median_relative()
    };
    let (rbf, bspline) = (
        median(Interpolator::Wendland),
        median(Interpolator::Bspline),
    );
    eprintln!("{}: Wendland {rbf:.3}, B-spline {bspline:.3}", case.name);
    assert!(
        bspline < 1.3 * rbf,
        "the B-spline's median error {bspline:.3} is over 1.3× Wendland's {rbf:.3}"
    );
}
