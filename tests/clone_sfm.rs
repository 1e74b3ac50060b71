//! Cloning the bundled head (Song) onto Surrey Face Model identities: upper-lip FAPs must not
//! drag the lower lip along.
mod common;

use faplay::bench::{SfmModel, sfm_feature_points};
use faplay::clone::{CloneOptions, Distance, Interpolator, clone_fat};
use faplay::fat::Fat;
use faplay::head::{FeaturePoints, Head};

fn model() -> SfmModel {
    SfmModel::read(&common::repo("assets/eos-sfm/sfm_shape_3448.bin")).unwrap()
}

/// Largest motion of the SFM's lower-lip vertices for an upper-lip FAP at value 300, relative
/// to the motion of that FAP's own point. Lower lip as in `tests/clone.rs`: vertices clearly
/// below the line where the lips meet (through 2.5, the middle of 2.2/2.3, and 2.4; margin 2 %
/// of the mouth width) and above the outer lower lip 8.2, inside 80 % of the corners' span, in
/// front of the corners.
fn lower_lip_bleed(head: &Head, fp: &FeaturePoints, fat: &Fat, fap: u8) -> (f32, f32) {
    let at = |l: &str| fp.position(l, head).unwrap();
    let (lower_out, left, right) = (at("8.2"), at("2.4"), at("2.5"));
    let middle = (at("2.2") + at("2.3")) * 0.5;
    let width = left.x - right.x;
    let line_y = |x: f32| {
        let (a, b) = if x < middle.x {
            (right, middle)
        } else {
            (middle, left)
        };
        a.y + (b.y - a.y) * ((x - a.x) / (b.x - a.x)).clamp(0.0, 1.0)
    };
    let mut v = [0.0; 68];
    v[fap as usize - 1] = 300.0;
    let posed = faplay::fat::pose_once(head, fat, &v);
    let mesh = &head.meshes[0];
    // The upper-lip point this FAP moves (2.2 for FAP 4, 2.6 for 8, 8.1 for 51, ...).
    let label = faplay::mpeg4::fap(fap).unwrap().feature_points[0];
    let up_sp = fp.points[&faplay::head::Label::parse(label).unwrap()];
    let up_motion = up_sp.locate(&posed[0], &mesh.triangles).distance(at(label));
    let mut worst = 0f32;
    let mut count = 0;
    for (i, p) in mesh.positions.iter().enumerate() {
        let lower = (p.x - middle.x).abs() < 0.4 * width
            && p.y < line_y(p.x) - 0.02 * width
            && p.y > lower_out.y
            && p.z > left.z;
        if lower {
            count += 1;
            worst = worst.max(posed[0][i].distance(*p));
        }
    }
    // The mean's lower lip has about 60 vertices in this box.
    assert!(count > 20, "only {count} lower-lip vertices found");
    (worst / up_motion, up_motion)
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
                ..Default::default()
            };
            let (fat, _) = clone_fat(&source, &head, &fp, &options).unwrap();
            // Control: the region is the lower lip, which FAP 5 (raise_b_midlip) does move.
            let (own, _) = lower_lip_bleed(&head, &fp, &fat, 5);
            assert!(
                own > 0.5,
                "{who} {distance:?} {interpolator:?}: FAP 5 moves the lower lip only {own}"
            );
            for fap in [4u8, 8, 9, 51, 55, 56] {
                let (bleed, up) = lower_lip_bleed(&head, &fp, &fat, fap);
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
