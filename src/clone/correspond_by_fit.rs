//! A correspondence that follows the target's surface: the source face fitted onto the target
//! face by non-rigid ICP (`geometry::fit_nonrigid_icp`, Amberg et al. 2007), pinned at the
//! feature points. Each target vertex then reads the source point whose fitted image is
//! nearest, so it lands where its anatomy is rather than where an interpolant through a few
//! dozen points puts it (under the chin, inside the mouth, behind the lips).

use super::clone_error::CloneError;
use super::feature_pairs::Pair;
use crate::geometry::{LandmarkPair, NicpOptions, NicpStage, fit_nonrigid_icp};
use crate::head::Head;
use glam::Vec3;

/// The stiffness schedule: from near-affine to local, relaxing the feature points as it goes
/// (Amberg et al. §4). NOTE: three iterations per stage, stopping at α = 2, is where the
/// bench's ICT and Surrey cases stopped improving; more only costs time.
pub(super) fn schedule() -> NicpOptions {
    stages(
        &[
            (50.0, 5.0),
            (20.0, 2.0),
            (10.0, 1.0),
            (5.0, 1.0),
            (2.0, 0.5),
        ],
        3,
    )
}

/// Fit options of `(stiffness α, landmark weight β)` stages, `iterations` each.
pub(super) fn stages(alpha_beta: &[(f32, f32)], iterations: usize) -> NicpOptions {
    NicpOptions {
        stages: alpha_beta
            .iter()
            .map(|&(stiffness, landmark_weight)| NicpStage {
                stiffness,
                landmark_weight,
                max_iterations: iterations,
            })
            .collect(),
        ..NicpOptions::default()
    }
}

/// A copy of `source` whose skin mesh `source_skin` has its triangles `face` (the face's own
/// pieces) fitted onto the target's triangles `target_face` of `target_skin`; every other
/// vertex keeps its place. Same topology as the source, so a surface point found on the copy
/// is a surface point of the source.
pub(super) fn fit_source_to_target(
    source: &Head,
    source_skin: usize,
    face: &[u32],
    target: &Head,
    target_skin: usize,
    target_face: &[u32],
    pairs: &[Pair],
    schedule: &NicpOptions,
) -> Result<Head, CloneError> {
    let smesh = &source.meshes[source_skin];
    let positions = smesh.head_positions();
    // The face's vertices, renumbered for the template.
    let mut local = vec![u32::MAX; positions.len()];
    let mut template = Vec::new();
    let triangles: Vec<[u32; 3]> = face
        .iter()
        .map(|&t| {
            smesh.triangles[t as usize].map(|v| {
                if local[v as usize] == u32::MAX {
                    local[v as usize] = template.len() as u32;
                    template.push(positions[v as usize]);
                }
                local[v as usize]
            })
        })
        .collect();
    let tmesh = &target.meshes[target_skin];
    let target_triangles: Vec<[u32; 3]> = target_face
        .iter()
        .map(|&t| tmesh.triangles[t as usize])
        .collect();
    // The pupils lie on the eyeballs, which are not the face.
    let landmarks: Vec<LandmarkPair> = pairs
        .iter()
        .filter(|p| !["3.5", "3.6"].contains(&p.label.as_str()) && p.source.mesh == source_skin)
        .filter_map(|p| {
            let tri = smesh.triangles[p.source.triangle as usize];
            let vertices = tri.map(|v| local[v as usize]);
            (!vertices.contains(&u32::MAX)).then_some(LandmarkPair {
                vertices,
                weights: p.source.barycentric,
                target: p.t,
            })
        })
        .collect();
    let fit = fit_nonrigid_icp(
        &template,
        &triangles,
        &tmesh.head_positions(),
        &target_triangles,
        &landmarks,
        None,
        schedule,
    )
    .map_err(|source| CloneError::Fit {
        which: "the source face onto the target",
        source,
    })?;
    let mut fitted = source.clone();
    let mesh = &mut fitted.meshes[source_skin];
    let mesh_from_head = mesh.head_from_mesh.inverse();
    for (v, &l) in local.iter().enumerate() {
        if l != u32::MAX {
            mesh.positions[v] = mesh_from_head.transform_point3(fit.positions[l as usize]);
        }
    }
    Ok(fitted)
}

/// F through the fit, for any target point `p` (head frame): `p` moved by the fit's
/// displacement at its nearest fitted source point, `source − fitted` there.
pub(super) fn through_fit(
    source: &Head,
    fitted: &Head,
    nearest_fitted: &crate::head::ClosestPoint,
    p: Vec3,
) -> Option<Vec3> {
    let (c, _) = nearest_fitted.query(p)?;
    Some(p + c.position(source) - c.position(fitted))
}

#[cfg(test)]
mod tests {
    use super::super::CloneSource;
    use super::super::feature_pairs::feature_pairs;
    use super::super::test_face::{face, unit_fat};
    use super::*;

    #[test]
    fn a_face_fitted_onto_its_stretched_copy_lands_on_each_vertex_image() {
        let (head, fp) = face(&[]);
        let mut stretched = head.clone();
        stretched.map_positions(|p| Vec3::new(1.3 * p.x, 0.9 * p.y, p.z + 0.05 * p.x * p.x));
        let fat = unit_fat(Vec::new());
        let source = CloneSource {
            head: &head,
            fat: &fat,
            feature_points: &fp,
        };
        let pairs = feature_pairs(&source, 0, &stretched, &fp).unwrap().pairs;
        let all: Vec<u32> = (0..head.meshes[0].triangles.len() as u32).collect();
        let fitted =
            fit_source_to_target(&head, 0, &all, &stretched, 0, &all, &pairs, &schedule()).unwrap();
        let want = stretched.meshes[0].head_positions();
        let got = fitted.meshes[0].head_positions();
        let diag = stretched.diagonal();
        let worst = want
            .iter()
            .zip(&got)
            .map(|(a, b)| a.distance(*b))
            .fold(0.0f32, f32::max);
        // Measured 2.8 %, at the grid's border, where the target's border rejects matches.
        assert!(worst < 0.04 * diag, "worst {worst} of diagonal {diag}");
        // And F through the fit takes a target vertex back to its source vertex.
        let finder = crate::head::ClosestPoint::new(0, &fitted.meshes[0]).unwrap();
        let back = through_fit(&head, &fitted, &finder, want[7]).unwrap();
        let src = head.meshes[0].head_positions()[7];
        assert!(back.distance(src) < 0.02 * diag, "{back} vs {src}");
    }
}
