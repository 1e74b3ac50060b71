//! Feature points read off a template head: the template's face (a head whose points are
//! known) fitted onto the target's by non-rigid ICP (Amberg et al. 2007, through
//! [`super::correspond_by_fit`]), pinned at the target points already placed; each wanted
//! point is the template's point carried by the fit, then the closest point of the target's
//! face. For points no picture marks well, where a landmark's ray meets the surface at a
//! grazing angle or a part hides them (automatic placement takes the nostrils, the nose's
//! bottom and the upper lip's inner contour and outer midpoints from it).

use super::clone_error::CloneError;
use super::correspond::face_triangles;
use super::correspond_by_fit::{fit_source_to_target, stages};
use super::feature_pairs::Pair;
use crate::geometry::NicpOptions;
use crate::head::{ClosestPoint, FeaturePoints, Head, Label, SurfacePoint};
use std::collections::BTreeMap;

/// How far around the anchors the faces are fitted, in units of the farthest anchor's
/// distance from their centre.
const REACH: f32 = 1.5;

/// A point read off the template.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TemplatePoint {
    /// On the target's skin.
    pub surface: SurfacePoint,
    /// How far the fitted template lay off the target's surface there, in the target's units:
    /// near zero where the fit reached the surface.
    pub off_surface: f32,
}

/// The `wanted` labels of `template_points` (on `template`), carried onto `target` by fitting
/// the template's face onto the target's, pinned at `anchors` (points of `target` on its skin:
/// the caller leaves out points that are not the face's surface, such as pupils, which on a
/// head without eyeball meshes lie on the skin's mesh). At least 5 anchors the
/// template also has are needed, for the fit's first, near-affine stages to place the face;
/// labels the template lacks are not in the answer.
pub fn fit_template_points(
    template: &Head,
    template_points: &FeaturePoints,
    target: &Head,
    anchors: &FeaturePoints,
    wanted: &[Label],
) -> Result<BTreeMap<Label, TemplatePoint>, CloneError> {
    let template_skin = template_points.skin_mesh(template);
    let target_skin = anchors.skin_mesh(target);
    let pairs: Vec<Pair> = anchors
        .points
        .iter()
        .filter(|(l, sp)| sp.mesh == target_skin && !wanted.contains(l))
        .filter_map(|(l, tsp)| {
            let ssp = template_points.points.get(l)?;
            (ssp.mesh == template_skin).then(|| Pair {
                label: *l,
                source: *ssp,
                target: *tsp,
                s: ssp.position(template),
                t: tsp.position(target),
            })
        })
        .collect();
    // NOTE: 5 points fix a similarity with room to spare (3 do it exactly); the fit's stiff
    // first stage is an affine map through them.
    if pairs.len() < 5 {
        return Err(CloneError::TemplatePoints { found: pairs.len() });
    }
    // The template moved onto the target by the similarity through the anchors first: the
    // fit's distances are fractions of the template's size, so a template 6× smaller than
    // the target (ICT in cm, Surrey in mm) would match nothing and fold.
    let from: Vec<glam::Vec3> = pairs.iter().map(|p| p.s).collect();
    let to: Vec<glam::Vec3> = pairs.iter().map(|p| p.t).collect();
    let target_from_template = crate::geometry::fit_similarity(&from, &to)
        .ok_or(CloneError::TemplateAlign { found: pairs.len() })?;
    let mut aligned = template.clone();
    aligned.map_positions(|p| target_from_template.transform_point3(p));
    let template = &aligned;
    let pairs: Vec<Pair> = pairs
        .into_iter()
        .map(|p| Pair {
            s: target_from_template.transform_point3(p.s),
            ..p
        })
        .collect();
    // Only the face is fitted: triangles within 1.5× the anchors' reach of their centre. The
    // back of the head, the neck and the ears only cost time (ICT's skin is 5× its face),
    // and a target may have none of them (the Surrey model is a face mask).
    // NOTE: 1.5 lets the whole face down to the chin take part; not tuned (the nose, which
    // automatic placement reads, lies well inside any reach over 1).
    let centre = to.iter().copied().sum::<glam::Vec3>() / to.len() as f32;
    let reach = REACH * to.iter().map(|p| p.distance(centre)).fold(0.0f32, f32::max);
    let near = |head: &Head, mesh: usize, triangles: Vec<u32>| -> Vec<u32> {
        let m = &head.meshes[mesh];
        let at = m.head_positions();
        triangles
            .into_iter()
            .filter(|&t| {
                m.triangles[t as usize]
                    .iter()
                    .all(|&v| at[v as usize].distance(centre) <= reach)
            })
            .collect()
    };
    let template_face = near(
        template,
        template_skin,
        face_triangles(&template.meshes[template_skin], &pairs, |p| p.source),
    );
    let target_face = near(
        target,
        target_skin,
        face_triangles(&target.meshes[target_skin], &pairs, |p| p.target),
    );
    let fitted = fit_source_to_target(
        template,
        template_skin,
        &template_face,
        target,
        target_skin,
        &target_face,
        &pairs,
        &light_schedule(),
    )?;
    let finder = ClosestPoint::over(target_skin, &target.meshes[target_skin], target_face)
        .ok_or(CloneError::NoSkin { which: "target" })?;
    let mut out = BTreeMap::new();
    for label in wanted {
        let Some(sp) = template_points.points.get(label) else {
            continue;
        };
        if sp.mesh != template_skin {
            continue;
        }
        let carried = sp.position(&fitted);
        if let Some((surface, distance)) = finder.query(carried) {
            out.insert(
                *label,
                TemplatePoint {
                    surface,
                    off_surface: distance,
                },
            );
        }
    }
    Ok(out)
}

/// Three stages of one iteration each, from near-affine to local (Amberg et al. §4).
/// NOTE: the points read off came out within 1 % of ES0 of those from cloning's 15-iteration
/// schedule on every `bench fp` head, in a fifth of the time (0.8 against 4.1 s on Song);
/// measured when only the nose (9.1, 9.2, 9.15) came from the template, not re-measured for
/// the upper lip.
fn light_schedule() -> NicpOptions {
    stages(&[(50.0, 5.0), (10.0, 1.0), (2.0, 0.5)], 1)
}

#[cfg(test)]
mod tests {
    use super::super::test_face::face;
    use super::*;
    use glam::Vec3;

    /// The test face bent and stretched, its points moved with it: the points left out of
    /// the anchors come back within a few percent of the face's size.
    #[test]
    fn points_left_out_come_back_on_a_stretched_copy() {
        let (head, fp) = face(&[]);
        let mut stretched = head.clone();
        stretched.map_positions(|p| Vec3::new(1.25 * p.x, 0.9 * p.y + 0.1, p.z + 0.08 * p.x * p.x));
        // Same topology: the points are the same surface locations.
        let wanted: Vec<Label> = ["2.1", "8.3"]
            .iter()
            .filter_map(|s| Label::parse(s))
            .filter(|l| fp.points.contains_key(l))
            .collect();
        assert!(
            !wanted.is_empty(),
            "the test face has a chin or a mouth corner"
        );
        let got = fit_template_points(&head, &fp, &stretched, &fp, &wanted).unwrap();
        let diag = stretched.diagonal();
        for l in &wanted {
            let want = fp.points[l].position(&stretched);
            let at = got[l].surface.position(&stretched);
            assert!(
                at.distance(want) < 0.05 * diag,
                "{l}: {at} against {want} (diagonal {diag})"
            );
        }
    }

    #[test]
    fn too_few_shared_points_is_an_error_naming_the_count() {
        let (head, fp) = face(&[]);
        let few = FeaturePoints {
            points: fp.points.iter().take(3).map(|(l, p)| (*l, *p)).collect(),
            ..fp.clone()
        };
        let e = fit_template_points(&head, &fp, &head, &few, &[]).unwrap_err();
        assert!(e.to_string().contains("only 3 feature points"), "{e}");
    }
}
