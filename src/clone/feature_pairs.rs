//! Step 0: the correspondences — feature points both heads have on their skins, coincident
//! ones merged, misplaced ones an error — and the target's FAPU they define.

use super::CloneSource;
use super::clone_error::CloneError;
use crate::head::{FeaturePoints, Head, Label, SurfacePoint};
use crate::mpeg4::Fapu;
use glam::Vec3;

/// Fewest shared feature points worth cloning from.
pub const MIN_PAIRS: usize = 12;

/// Points whose FAPU distances the target needs unless it declares its FAPU.
const FAPU_POINTS: [&str; 8] = ["3.1", "3.3", "3.5", "3.6", "9.15", "2.2", "8.3", "8.4"];

/// Left/right twins whose x order (face's left is +x) must hold on the target.
const MIRROR_PAIRS: [(&str, &str); 8] = [
    ("2.4", "2.5"),
    ("3.5", "3.6"),
    ("8.3", "8.4"),
    ("4.1", "4.2"),
    ("4.5", "4.6"),
    ("3.7", "3.12"),
    ("5.1", "5.2"),
    ("10.1", "10.2"),
];

/// One correspondence.
#[derive(Debug, Clone, Copy)]
pub(super) struct Pair {
    pub label: Label,
    pub source: SurfacePoint,
    pub target: SurfacePoint,
    pub s: Vec3,
    pub t: Vec3,
}

/// The correspondences and what reading them found.
#[derive(Debug, Clone, Default)]
pub(super) struct FeaturePairs {
    pub pairs: Vec<Pair>,
    /// Labels dropped, with the reason.
    pub dropped: Vec<String>,
    pub warnings: Vec<String>,
}

/// The target's FAPU: declared, else from its points (all of [`FAPU_POINTS`] needed).
pub(super) fn target_fapu(target: &Head, tfp: &FeaturePoints) -> Result<Fapu, CloneError> {
    if tfp.declared_fapu.is_none() {
        let missing = tfp.missing(&FAPU_POINTS);
        if !missing.is_empty() {
            return Err(CloneError::MissingPoints(
                missing.iter().map(|s| s.to_string()).collect(),
            ));
        }
    }
    Ok(tfp.fapu(target)?)
}

/// Diagonal of the bounding box of `points`.
pub(super) fn extent(points: &[Vec3]) -> f32 {
    let lo = points.iter().fold(Vec3::splat(f32::MAX), |a, b| a.min(*b));
    let hi = points.iter().fold(Vec3::splat(f32::MIN), |a, b| a.max(*b));
    (hi - lo).length()
}

/// The feature points both heads have (on the source's skin `source_skin`); coincident ones
/// merged, ones coincident on one head only dropped (reported), misplaced ones an error, too
/// few an error.
pub(super) fn feature_pairs(
    source: &CloneSource<'_>,
    source_skin: usize,
    target: &Head,
    tfp: &FeaturePoints,
) -> Result<FeaturePairs, CloneError> {
    let sfp = source.feature_points;
    let mut shared: Vec<Pair> = Vec::new();
    for (label, &ssp) in &sfp.points {
        if ssp.mesh != source_skin {
            continue;
        }
        let Some(&tsp) = tfp.points.get(label) else {
            continue;
        };
        shared.push(Pair {
            label: *label,
            source: ssp,
            target: tsp,
            s: ssp.position(source.head),
            t: tsp.position(target),
        });
    }
    let mut out = FeaturePairs::default();
    out.pairs = merge_coincident(shared, &mut out.dropped);
    check_mirror_pairs(&out.pairs)?;
    if out.pairs.len() < MIN_PAIRS {
        return Err(CloneError::TooFewPairs {
            found: out.pairs.len(),
            needed: MIN_PAIRS,
        });
    }
    let absent: Vec<String> = sfp
        .points
        .keys()
        .filter(|l| !tfp.points.contains_key(l))
        .map(|l| l.to_string())
        .collect();
    if !absent.is_empty() {
        out.warnings.push(format!(
            "the target lacks feature points {} that the source has; their regions follow the nearest others",
            absent.join(" ")
        ));
    }
    Ok(out)
}

/// Pairs coincident on both heads are the same correspondence twice, merged; a pair coincident
/// with an earlier one on one head only is dropped, the reason pushed to `dropped`.
fn merge_coincident(pairs: Vec<Pair>, dropped: &mut Vec<String>) -> Vec<Pair> {
    let s: Vec<Vec3> = pairs.iter().map(|p| p.s).collect();
    let t: Vec<Vec3> = pairs.iter().map(|p| p.t).collect();
    // NOTE: 0.1 % of the feature-point extent: closer than any two distinct MPEG-4 points.
    let s_eps = 1e-3 * extent(&s).max(f32::MIN_POSITIVE);
    let t_eps = 1e-3 * extent(&t).max(f32::MIN_POSITIVE);
    let mut kept: Vec<Pair> = Vec::new();
    for p in pairs {
        match kept
            .iter()
            .position(|q| q.s.distance(p.s) < s_eps || q.t.distance(p.t) < t_eps)
        {
            None => kept.push(p),
            Some(i) => {
                let q = kept[i];
                let (s_same, t_same) = (q.s.distance(p.s) < s_eps, q.t.distance(p.t) < t_eps);
                if !(s_same && t_same) {
                    let on = if s_same { "source" } else { "target" };
                    dropped.push(format!(
                        "{} coincides with {} on the {on} head only; {} dropped",
                        p.label, q.label, p.label
                    ));
                }
            }
        }
    }
    kept
}

/// The face's left point of each of [`MIRROR_PAIRS`] must lie left (+x) of its twin on the
/// target: swapped sides would clone a mirrored face.
fn check_mirror_pairs(pairs: &[Pair]) -> Result<(), CloneError> {
    let at = |l: &str| pairs.iter().find(|p| p.label.to_string() == l).map(|p| p.t);
    for (left, right) in MIRROR_PAIRS {
        if let (Some(l), Some(r)) = (at(left), at(right))
            && l.x <= r.x
        {
            return Err(CloneError::Misplaced {
                label: format!("{left}/{right}"),
                why: format!(
                    "the face's left point {left} (x = {:.3}) is not left (+x) of {right} (x = {:.3})",
                    l.x, r.x
                ),
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::test_face::{POINTS, face, unit_fat};
    use super::*;

    fn pairs_onto(moved: &[(&str, i32, i32)]) -> Result<FeaturePairs, CloneError> {
        let (sh, sfp) = face(&[]);
        let (th, tfp) = face(moved);
        let fat = unit_fat(Vec::new());
        let source = CloneSource {
            head: &sh,
            fat: &fat,
            feature_points: &sfp,
        };
        feature_pairs(&source, 0, &th, &tfp)
    }

    #[test]
    fn a_head_onto_itself_pairs_every_point() {
        let got = pairs_onto(&[]).unwrap();
        assert_eq!(got.pairs.len(), POINTS.len());
        assert!(got.dropped.is_empty() && got.warnings.is_empty());
        assert!(got.pairs.iter().all(|p| p.s == p.t));
    }

    #[test]
    fn a_point_coincident_on_the_target_only_is_dropped() {
        let got = pairs_onto(&[("2.3", 0, 1)]).unwrap();
        assert_eq!(got.pairs.len(), POINTS.len() - 1);
        assert_eq!(
            got.dropped,
            ["2.3 coincides with 2.2 on the target head only; 2.3 dropped"]
        );
    }

    #[test]
    fn swapped_twins_are_misplaced() {
        let e = pairs_onto(&[("8.3", -2, 0), ("8.4", 2, 0)]).unwrap_err();
        assert!(matches!(e, CloneError::Misplaced { ref label, .. } if label == "8.3/8.4"));
    }

    #[test]
    fn the_extent_is_the_bounding_box_diagonal() {
        let e = extent(&[
            Vec3::ZERO,
            Vec3::new(3.0, 0.0, 0.0),
            Vec3::new(0.0, 4.0, 0.0),
        ]);
        assert_eq!(e, 5.0);
    }
}
