//! Step 0: the correspondences — feature points both heads have on their skins, coincident
//! ones merged, implausible ones dropped — and the target's FAPU they define.

use super::CloneSource;
use super::clone_error::CloneError;
use crate::head::{FeaturePoints, Head, Label, SurfacePoint, check_points};
use crate::mpeg4::Fapu;
use glam::Vec3;
use std::collections::BTreeMap;

/// Fewest shared feature points worth cloning from.
pub const MIN_PAIRS: usize = 12;

/// Points whose FAPU distances the target needs unless it declares its FAPU.
const FAPU_POINTS: [&str; 8] = ["3.1", "3.3", "3.5", "3.6", "9.15", "2.2", "8.3", "8.4"];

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
#[derive(Debug, Clone)]
pub(super) struct FeaturePairs {
    pub pairs: Vec<Pair>,
    /// Target points found implausible and dropped.
    pub implausible: Vec<Label>,
    /// The target's points less the implausible ones: what the rest of cloning uses.
    pub target_points: FeaturePoints,
    /// Labels dropped, with the reason.
    pub dropped: Vec<String>,
    pub warnings: Vec<String>,
}

/// The target's FAPU: declared, else from its points (all of [`FAPU_POINTS`] needed; one
/// dropped as implausible counts as missing, and says so). IRISD0 comes from the right eye's
/// lids when a left one is missing, with a note saying so.
pub(super) fn target_fapu(
    target: &Head,
    found: &FeaturePairs,
) -> Result<(Fapu, Option<String>), CloneError> {
    let tfp = &found.target_points;
    if tfp.declared_fapu.is_some() {
        return Ok((tfp.fapu(target)?, None));
    }
    let right_lids =
        !tfp.missing(&["3.1", "3.3"]).is_empty() && tfp.missing(&["3.2", "3.4"]).is_empty();
    // The right lids stand in for the left ones; IRISD0 is the only unit that reads those.
    fn swap(right_lids: bool, l: &str) -> &str {
        match (right_lids, l) {
            (true, "3.1") => "3.2",
            (true, "3.3") => "3.4",
            _ => l,
        }
    }
    let missing: Vec<String> = FAPU_POINTS
        .iter()
        .filter(|l| !tfp.missing(&[swap(right_lids, l)]).is_empty())
        .map(
            |s| match found.implausible.iter().any(|l| l.to_string() == *s) {
                true => format!("{s} (dropped as misplaced)"),
                false => s.to_string(),
            },
        )
        .collect();
    if !missing.is_empty() {
        return Err(CloneError::MissingPoints(missing));
    }
    let fapu = Fapu::from_points(|l| {
        tfp.position(swap(right_lids, l), target)
            .map(|p| p.to_array())
    })?;
    let note = right_lids.then(|| {
        "the target's left lids 3.1 and 3.3 are not both usable: IRISD0 from the right eye's lids 3.2 and 3.4".to_string()
    });
    Ok((fapu, note))
}

/// Diagonal of the bounding box of `points`.
pub(super) fn extent(points: &[Vec3]) -> f32 {
    let lo = points.iter().fold(Vec3::splat(f32::MAX), |a, b| a.min(*b));
    let hi = points.iter().fold(Vec3::splat(f32::MIN), |a, b| a.max(*b));
    (hi - lo).length()
}

/// The feature points both heads have (on the source's skin `source_skin`); implausible
/// target points ([`check_points`] against the source's) dropped with their reasons,
/// coincident ones merged, ones coincident on one head only dropped (reported); too few left
/// an error naming what is missing.
pub(super) fn feature_pairs(
    source: &CloneSource<'_>,
    source_skin: usize,
    target: &Head,
    tfp: &FeaturePoints,
) -> Result<FeaturePairs, CloneError> {
    let sfp = source.feature_points;
    let reference: BTreeMap<Label, Vec3> = sfp
        .points
        .iter()
        .filter(|(_, sp)| sp.mesh == source_skin)
        .map(|(l, sp)| (*l, sp.position(source.head)))
        .collect();
    let checks = check_points(target, tfp, Some(&reference));
    let implausible = checks.implausible();
    let mut out = FeaturePairs {
        pairs: Vec::new(),
        target_points: tfp.clone(),
        implausible: implausible.clone(),
        dropped: Vec::new(),
        warnings: Vec::new(),
    };
    for f in &checks.findings {
        match f.implausible.is_empty() {
            true => out.warnings.push(f.message.clone()),
            false => {
                let labels: Vec<String> = f.implausible.iter().map(|l| l.to_string()).collect();
                out.dropped.push(format!(
                    "{}; {} dropped from cloning",
                    f.message,
                    labels.join(" and ")
                ));
            }
        }
    }
    out.target_points
        .points
        .retain(|l, _| !implausible.contains(l));
    let tfp = &out.target_points;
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
    out.pairs = merge_coincident(shared, &mut out.dropped);
    let absent: Vec<String> = sfp
        .points
        .keys()
        .filter(|l| !tfp.points.contains_key(l) && !implausible.contains(l))
        .map(|l| l.to_string())
        .collect();
    if out.pairs.len() < MIN_PAIRS {
        return Err(CloneError::TooFewPairs {
            found: out.pairs.len(),
            needed: MIN_PAIRS,
            missing: absent,
            misplaced: implausible.iter().map(|l| l.to_string()).collect(),
        });
    }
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
        // Two grid steps is an eye separation here: the fit finds it misplaced first.
        let got = pairs_onto(&[("2.3", 0, 1)]).unwrap();
        assert_eq!(got.pairs.len(), POINTS.len() - 1);
        assert_eq!(got.dropped.len(), 1, "{:?}", got.dropped);
        assert!(got.dropped[0].contains("2.3 dropped"), "{:?}", got.dropped);
    }

    #[test]
    fn swapped_twins_are_dropped_and_named() {
        let got = pairs_onto(&[("8.3", -2, 0), ("8.4", 2, 0)]).unwrap();
        assert_eq!(got.pairs.len(), POINTS.len() - 2);
        assert!(
            got.dropped
                .iter()
                .any(|d| d.contains("8.3 and 8.4 dropped from cloning")),
            "{:?}",
            got.dropped
        );
    }

    #[test]
    fn too_few_points_left_name_the_missing_and_the_misplaced() {
        let (sh, sfp) = face(&[]);
        let (th, mut tfp) = face(&[("3.5", -4, -4)]);
        tfp.points
            .retain(|l, _| !["4.5", "4.6", "5.1", "5.2"].contains(&l.to_string().as_str()));
        let fat = unit_fat(Vec::new());
        let source = CloneSource {
            head: &sh,
            fat: &fat,
            feature_points: &sfp,
        };
        let e = feature_pairs(&source, 0, &th, &tfp)
            .unwrap_err()
            .to_string();
        assert!(e.contains("only 11 feature points"), "{e}");
        assert!(e.contains("missing on the target: 4.5 4.6 5.1 5.2"), "{e}");
        assert!(e.contains("dropped as misplaced: 3.5"), "{e}");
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
