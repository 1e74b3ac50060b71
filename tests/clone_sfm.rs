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
