//! Non-rigid ICP: deform a template mesh onto a target surface, one affine transform per
//! template vertex, after Amberg, Romdhani & Vetter, "Optimal Step Nonrigid ICP Algorithms for
//! Surface Registration" (CVPR 2007).
//!
//! Unknowns are the #V affine transforms `X` (each 4 by 3, acting on `[x y z 1]`). Each step
//! minimises, for fixed closest-point correspondences `u`, the quadratic energy of the paper's
//! eq. 11 in closed form (eq. 12):
//!
//! `E(X) = ‖(α M ⊗ G) X‖² + ‖W (D X − U)‖² + β² ‖D_L X − U_L‖²`
//!
//! with `M` the template's edge–vertex incidence matrix, `G = diag(1, 1, 1, γ)`, `D` the
//! template vertices as rows `[x y z 1]`, `W` the data weights (0 for rejected matches) and
//! `(D_L, U_L)` the landmarks. The stiffness `α` decreases stage by stage (the paper's outer
//! loop, §3.1), each stage iterating correspondences until `X` stops moving.

use super::par_map;
use super::vertex_normals;
use faer::Mat;
use faer::Side;
use faer::linalg::solvers::SolveCore;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{SparseColMat, Triplet};
use glam::{DVec3, Vec3};
use parry3d::query::PointQueryWithLocation;
use parry3d::shape::TriMesh;
use std::collections::{HashMap, HashSet};

/// A template surface point pinned to a target position: `Σ weights[k] · template vertex
/// vertices[k]` (barycentric weights summing to 1) should land on `target` (target frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LandmarkPair {
    pub vertices: [u32; 3],
    pub weights: [f32; 3],
    pub target: Vec3,
}

impl LandmarkPair {
    /// Template vertex `vertex` pinned to `target`.
    pub fn vertex(vertex: u32, target: Vec3) -> LandmarkPair {
        LandmarkPair {
            vertices: [vertex; 3],
            weights: [1.0, 0.0, 0.0],
            target,
        }
    }
}

/// One stage of the stiffness schedule (the paper's outer loop).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NicpStage {
    /// α: weight of the stiffness term, for meshes scaled to a unit bounding-box diagonal.
    pub stiffness: f32,
    /// β: weight of the landmark term against a data term of weight 1 per vertex.
    pub landmark_weight: f32,
    /// Correspondence iterations at most before the next stage.
    pub max_iterations: usize,
}

/// How the fit runs; distances are fractions of the template's bounding-box diagonal.
#[derive(Clone, Debug, PartialEq)]
pub struct NicpOptions {
    /// Stiffness stages in order, usually decreasing.
    pub stages: Vec<NicpStage>,
    /// γ: weight of the translation part against the linear part in the stiffness term.
    pub gamma: f32,
    /// Matches farther than this are rejected (weight 0), as a fraction of the diagonal.
    pub max_distance: f32,
    /// Matches whose target normal is more than this many degrees from the deformed
    /// template's normal are rejected.
    pub max_normal_angle_deg: f32,
    /// A stage ends when no transform entry moves more than this (normalised units).
    pub tolerance: f32,
}

impl Default for NicpOptions {
    /// A schedule from near-global affine down to local detail, with landmarks relaxed as
    /// the stiffness drops (the paper's §4 lowers β with α so that landmark error does not
    /// pull the surface off the target once it is close).
    fn default() -> NicpOptions {
        let stages = [
            (100.0, 10.0),
            (50.0, 5.0),
            (20.0, 2.0),
            (10.0, 1.0),
            (5.0, 1.0),
            (2.0, 0.5),
            (1.0, 0.5),
        ]
        .map(|(stiffness, landmark_weight)| NicpStage {
            stiffness,
            landmark_weight,
            max_iterations: 8,
        })
        .to_vec();
        NicpOptions {
            stages,
            gamma: 1.0,
            max_distance: 0.1,
            max_normal_angle_deg: 60.0,
            tolerance: 1e-4,
        }
    }
}

/// The result of a fit.
#[derive(Clone, Debug, PartialEq)]
pub struct NicpFit {
    /// Fitted template positions, #V by 3, target frame.
    pub positions: Vec<Vec3>,
    /// Whether each template vertex had an accepted match in the last iteration (#V).
    pub matched: Vec<bool>,
    /// Correspondence iterations run, over all stages.
    pub iterations: usize,
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum NicpError {
    #[error("the {which} mesh has no triangles")]
    NoTriangles { which: &'static str },
    #[error("{which} triangle {triangle} names vertex {vertex}, but the mesh has {count}")]
    BadTriangle {
        which: &'static str,
        triangle: usize,
        vertex: u32,
        count: usize,
    },
    #[error("landmark {landmark} names template vertex {vertex}, but the template has {count}")]
    BadLandmark {
        landmark: usize,
        vertex: u32,
        count: usize,
    },
    #[error("{which} position {index} is not finite")]
    NotFinite { which: &'static str, index: usize },
    #[error("template weights: {given} given for {count} vertices")]
    WeightCount { given: usize, count: usize },
    #[error("the template's bounding box is a point")]
    Degenerate,
    #[error(
        "the normal equations are singular at stage {stage} (is every template piece matched or pinned?)"
    )]
    Singular { stage: usize },
}

/// Every cause is in the meshes or landmarks given.
impl crate::exit::ExitCode for NicpError {
    fn exit_code(&self) -> i32 {
        crate::exit::INPUT
    }
}

/// Deform `template_positions` (#V by 3, with #T by 3 `template_triangles`) onto the target
/// surface (`target_positions` #W by 3, `target_triangles`), pinned by `landmarks`.
/// `template_weights` (#V, in 0..=1, default all 1) scale each vertex's data term: 0 keeps a
/// vertex out of the data term (it follows its neighbours through the stiffness term), for
/// template parts the target lacks. The template should be roughly aligned with the target;
/// the first stiff stages with landmarks then act as a global affine alignment.
pub fn fit_nonrigid_icp(
    template_positions: &[Vec3],
    template_triangles: &[[u32; 3]],
    target_positions: &[Vec3],
    target_triangles: &[[u32; 3]],
    landmarks: &[LandmarkPair],
    template_weights: Option<&[f32]>,
    options: &NicpOptions,
) -> Result<NicpFit, NicpError> {
    let n = template_positions.len();
    check_mesh("template", template_positions, template_triangles)?;
    check_mesh("target", target_positions, target_triangles)?;
    for (l, lm) in landmarks.iter().enumerate() {
        if let Some(&v) = lm.vertices.iter().find(|&&v| v as usize >= n) {
            return Err(NicpError::BadLandmark {
                landmark: l,
                vertex: v,
                count: n,
            });
        }
    }
    if let Some(w) = template_weights
        && w.len() != n
    {
        return Err(NicpError::WeightCount {
            given: w.len(),
            count: n,
        });
    }

    // Work in a frame where the template's diagonal is 1, so that the weights and thresholds
    // mean the same on any mesh size.
    let (lo, hi) = bounds(template_positions);
    let center = (lo + hi) * 0.5;
    let scale = (hi - lo).length();
    if scale <= 0.0 || !scale.is_finite() {
        return Err(NicpError::Degenerate);
    }
    let to_unit = |p: Vec3| ((p - center) / scale).as_dvec3();
    let template: Vec<DVec3> = template_positions.iter().map(|&p| to_unit(p)).collect();
    let target_unit: Vec<Vec3> = target_positions
        .iter()
        .map(|&p| to_unit(p).as_vec3())
        .collect();
    let target = Target::new(target_unit, target_triangles);
    let edges = mesh_edges_sorted(template_triangles);

    // The matrix pattern is the same for every solve: a full 4×4 block per vertex and per
    // template edge, plus the blocks coupling each landmark's vertices (lower triangle only).
    let mut pairs: HashSet<(u32, u32)> = edges.iter().copied().collect();
    for lm in landmarks {
        for &a in &lm.vertices {
            for &b in &lm.vertices {
                if a > b {
                    pairs.insert((b, a));
                }
            }
        }
    }
    let mut pairs: Vec<(u32, u32)> = pairs.into_iter().collect();
    pairs.sort_unstable();

    // X starts as the identity transform of every vertex.
    let mut x = Mat::<f64>::zeros(4 * n, 3);
    for i in 0..n {
        for k in 0..3 {
            x[(4 * i + k, k)] = 1.0;
        }
    }
    let cos_max = options.max_normal_angle_deg.to_radians().cos();
    let mut symbolic: Option<SymbolicLlt<u32>> = None;
    let mut iterations = 0;
    let mut matched = vec![false; n];
    for (stage_index, stage) in options.stages.iter().enumerate() {
        for _ in 0..stage.max_iterations {
            iterations += 1;
            let deformed = apply(&x, &template);
            let deformed_f: Vec<Vec3> = deformed.iter().map(|p| p.as_vec3()).collect();
            let normals = vertex_normals(&deformed_f, template_triangles);
            // Closest points, rejected by distance, by normal (§3.2) and on the target's
            // border (a match there is where the target ends, not where the template lies).
            let matches: Vec<Option<DVec3>> = par_map(n, |i| {
                let weight = template_weights.map_or(1.0, |w| w[i]);
                if weight <= 0.0 {
                    return None;
                }
                let (p, normal, on_border) = target.closest(deformed_f[i]);
                let ok = p.distance(deformed_f[i]) <= options.max_distance
                    && normal.dot(normals[i]) >= cos_max
                    && !on_border;
                ok.then_some(p.as_dvec3())
            });
            for (m, s) in matched.iter_mut().zip(&matches) {
                *m = s.is_some();
            }
            let (a, b) = normal_equations(
                &template,
                &pairs,
                &edges,
                &matches,
                template_weights,
                landmarks,
                stage,
                options.gamma,
                &to_unit,
                &x,
            );
            let sym = match &symbolic {
                Some(s) => s.clone(),
                None => {
                    let s = SymbolicLlt::try_new(a.symbolic(), Side::Lower)
                        .map_err(|_| NicpError::Singular { stage: stage_index })?;
                    symbolic = Some(s.clone());
                    s
                }
            };
            let llt = Llt::try_new_with_symbolic(sym, a.as_ref(), Side::Lower)
                .map_err(|_| NicpError::Singular { stage: stage_index })?;
            let mut next = b;
            llt.solve_in_place_with_conj(faer::Conj::No, next.as_mut());
            let mut change = 0.0f64;
            for c in 0..3 {
                for r in 0..4 * n {
                    change = change.max((next[(r, c)] - x[(r, c)]).abs());
                }
            }
            x = next;
            if change < options.tolerance as f64 {
                break;
            }
        }
    }
    let positions = apply(&x, &template)
        .into_iter()
        .map(|p| p.as_vec3() * scale + center)
        .collect();
    Ok(NicpFit {
        positions,
        matched,
        iterations,
    })
}

/// The closed-form step (eq. 12): `AᵀA X = AᵀB`, assembled directly as the lower triangle of
/// `AᵀA` and as `AᵀB`. A small pull towards the current `x` keeps pieces of the template
/// with neither match nor landmark (and the per-vertex affine null space of a flat patch)
/// well posed.
#[allow(clippy::too_many_arguments)]
fn normal_equations(
    template: &[DVec3],
    pairs: &[(u32, u32)],
    edges: &[(u32, u32)],
    matches: &[Option<DVec3>],
    template_weights: Option<&[f32]>,
    landmarks: &[LandmarkPair],
    stage: &NicpStage,
    gamma: f32,
    to_unit: &impl Fn(Vec3) -> DVec3,
    x: &Mat<f64>,
) -> (SparseColMat<u32, f64>, Mat<f64>) {
    let n = template.len();
    // NOTE: 1e-6 is far below every real term (stiffness ≥ 1 per edge, data 1 per vertex)
    // and only matters where they vanish.
    const DAMPING: f64 = 1e-6;
    let alpha2 = (stage.stiffness as f64).powi(2);
    let beta2 = (stage.landmark_weight as f64).powi(2);
    let g2 = [1.0, 1.0, 1.0, (gamma as f64).powi(2)];
    let mut diag = vec![[[0.0f64; 4]; 4]; n];
    let mut off: HashMap<(u32, u32), [[f64; 4]; 4]> =
        pairs.iter().map(|&p| (p, [[0.0; 4]; 4])).collect();
    let mut rhs = Mat::<f64>::zeros(4 * n, 3);
    let hom = |p: DVec3| [p.x, p.y, p.z, 1.0];

    for &(i, j) in edges {
        for k in 0..4 {
            let w = alpha2 * g2[k];
            diag[i as usize][k][k] += w;
            diag[j as usize][k][k] += w;
            off.get_mut(&(i, j)).expect("edge in pattern")[k][k] -= w;
        }
    }
    for (i, m) in matches.iter().enumerate() {
        let Some(u) = m else { continue };
        let w = template_weights.map_or(1.0, |w| w[i] as f64).powi(2);
        let v = hom(template[i]);
        for r in 0..4 {
            for c in 0..4 {
                diag[i][r][c] += w * v[r] * v[c];
            }
            for (c, uc) in u.to_array().into_iter().enumerate() {
                rhs[(4 * i + r, c)] += w * v[r] * uc;
            }
        }
    }
    for lm in landmarks {
        let u = to_unit(lm.target).to_array();
        let terms: Vec<(usize, f64, [f64; 4])> = (0..3)
            .filter(|&k| lm.weights[k] != 0.0)
            .map(|k| {
                let v = lm.vertices[k] as usize;
                (v, lm.weights[k] as f64, hom(template[v]))
            })
            .collect();
        for &(a, wa, va) in &terms {
            for r in 0..4 {
                for (c, uc) in u.iter().enumerate() {
                    rhs[(4 * a + r, c)] += beta2 * wa * va[r] * uc;
                }
            }
            for &(b, wb, vb) in &terms {
                // Block (a, b) of D_Lᵀ D_L; store the lower triangle only.
                let block = if a == b {
                    &mut diag[a]
                } else if a < b {
                    off.get_mut(&(a as u32, b as u32)).expect("landmark pair")
                } else {
                    continue;
                };
                for r in 0..4 {
                    for c in 0..4 {
                        block[r][c] += beta2 * wa * wb * va[r] * vb[c];
                    }
                }
            }
        }
    }
    let mut triplets = Vec::with_capacity(10 * n + 16 * pairs.len());
    for (i, block) in diag.iter().enumerate() {
        for r in 0..4 {
            for c in 0..=r {
                let damping = if r == c { DAMPING } else { 0.0 };
                triplets.push(Triplet::new(
                    (4 * i + r) as u32,
                    (4 * i + c) as u32,
                    block[r][c] + damping,
                ));
            }
            for c in 0..3 {
                rhs[(4 * i + r, c)] += DAMPING * x[(4 * i + r, c)];
            }
        }
    }
    // Block (i, j) with i < j sits above the diagonal; its transpose (j, i) below.
    for &(i, j) in pairs {
        let block = &off[&(i, j)];
        for r in 0..4 {
            for c in 0..4 {
                triplets.push(Triplet::new(
                    (4 * j as usize + c) as u32,
                    (4 * i as usize + r) as u32,
                    block[r][c],
                ));
            }
        }
    }
    let a = SparseColMat::try_new_from_triplets(4 * n, 4 * n, &triplets)
        .expect("indices are in range by construction");
    (a, rhs)
}

/// Each vertex transformed by its own affine `X_iᵀ [v 1]`.
fn apply(x: &Mat<f64>, template: &[DVec3]) -> Vec<DVec3> {
    template
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let h = [v.x, v.y, v.z, 1.0];
            let col = |c: usize| (0..4).map(|r| h[r] * x[(4 * i + r, c)]).sum::<f64>();
            DVec3::new(col(0), col(1), col(2))
        })
        .collect()
}

/// The target surface with its BVH, vertex normals and border edges.
struct Target {
    trimesh: TriMesh,
    triangles: Vec<[u32; 3]>,
    normals: Vec<Vec3>,
    border: HashSet<(u32, u32)>,
}

impl Target {
    fn new(positions: Vec<Vec3>, triangles: &[[u32; 3]]) -> Target {
        let normals = vertex_normals(&positions, triangles);
        let border = super::border_edges(triangles).into_iter().collect();
        let trimesh = TriMesh::new(positions, triangles.to_vec())
            .expect("triangles were checked against the positions");
        Target {
            trimesh,
            triangles: triangles.to_vec(),
            normals,
            border,
        }
    }

    /// The nearest surface point, its interpolated normal, and whether it lies on a border
    /// edge or vertex.
    fn closest(&self, p: Vec3) -> (Vec3, Vec3, bool) {
        let (proj, (t, _)) = self.trimesh.project_local_point_and_get_location(p, false);
        let tri = self.triangles[t as usize];
        let [a, b, c] = tri.map(|v| self.trimesh.vertices()[v as usize]);
        let bary = barycentric(proj.point, a, b, c);
        let normal = (0..3)
            .map(|k| self.normals[tri[k] as usize] * bary[k])
            .sum::<Vec3>()
            .normalize_or_zero();
        // NOTE: a coordinate below 1e-4 puts the point on the opposite edge, up to rounding.
        let on_border = (0..3).any(|k| {
            bary[k] < 1e-4
                && self
                    .border
                    .contains(&sorted(tri[(k + 1) % 3], tri[(k + 2) % 3]))
        });
        (proj.point, normal, on_border)
    }
}

fn barycentric(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> [f32; 3] {
    let (v0, v1, v2) = (b - a, c - a, p - a);
    let (d00, d01, d11) = (v0.dot(v0), v0.dot(v1), v1.dot(v1));
    let (d20, d21) = (v2.dot(v0), v2.dot(v1));
    let den = d00 * d11 - d01 * d01;
    if den.abs() <= f32::MIN_POSITIVE {
        return [1.0, 0.0, 0.0];
    }
    let v = (d11 * d20 - d01 * d21) / den;
    let w = (d00 * d21 - d01 * d20) / den;
    [1.0 - v - w, v, w]
}

fn sorted(a: u32, b: u32) -> (u32, u32) {
    (a.min(b), a.max(b))
}

/// Unique undirected edges `(low, high)`, sorted.
fn mesh_edges_sorted(triangles: &[[u32; 3]]) -> Vec<(u32, u32)> {
    let mut e: Vec<(u32, u32)> = triangles
        .iter()
        .flat_map(|t| (0..3).map(move |k| sorted(t[k], t[(k + 1) % 3])))
        .filter(|(a, b)| a != b)
        .collect();
    e.sort_unstable();
    e.dedup();
    e
}

fn bounds(p: &[Vec3]) -> (Vec3, Vec3) {
    p.iter().fold((Vec3::MAX, Vec3::MIN), |(lo, hi), &q| {
        (lo.min(q), hi.max(q))
    })
}

fn check_mesh(
    which: &'static str,
    positions: &[Vec3],
    triangles: &[[u32; 3]],
) -> Result<(), NicpError> {
    if triangles.is_empty() {
        return Err(NicpError::NoTriangles { which });
    }
    if let Some(index) = positions.iter().position(|p| !p.is_finite()) {
        return Err(NicpError::NotFinite { which, index });
    }
    for (t, tri) in triangles.iter().enumerate() {
        if let Some(&v) = tri.iter().find(|&&v| v as usize >= positions.len()) {
            return Err(NicpError::BadTriangle {
                which,
                triangle: t,
                vertex: v,
                count: positions.len(),
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A UV sphere of radius 1: `rings` latitude bands, `segments` around.
    fn sphere(rings: u32, segments: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let mut p = vec![Vec3::Y];
        for r in 1..rings {
            let th = std::f32::consts::PI * r as f32 / rings as f32;
            for s in 0..segments {
                let ph = std::f32::consts::TAU * s as f32 / segments as f32;
                p.push(Vec3::new(
                    th.sin() * ph.cos(),
                    th.cos(),
                    th.sin() * ph.sin(),
                ));
            }
        }
        p.push(-Vec3::Y);
        let ring = |r: u32, s: u32| 1 + (r - 1) * segments + s % segments;
        let bottom = p.len() as u32 - 1;
        let mut t = Vec::new();
        for s in 0..segments {
            t.push([0, ring(1, s + 1), ring(1, s)]);
            t.push([bottom, ring(rings - 1, s), ring(rings - 1, s + 1)]);
        }
        for r in 1..rings - 1 {
            for s in 0..segments {
                let (a, b) = (ring(r, s), ring(r, s + 1));
                let (c, d) = (ring(r + 1, s), ring(r + 1, s + 1));
                t.push([a, b, d]);
                t.push([a, d, c]);
            }
        }
        (p, t)
    }

    /// The distance of `p` from the ellipsoid with semi-axes `axes`, approximated by the
    /// radial gap (exact on the axes, close enough for the near-spherical shapes here).
    fn ellipsoid_gap(p: Vec3, axes: Vec3) -> f32 {
        let k = (p / axes).length();
        (p - p / k).length()
    }

    #[test]
    fn a_sphere_lands_on_an_ellipsoid_with_its_landmarks_where_they_are_pinned() {
        let (template, tris) = sphere(16, 24);
        let axes = Vec3::new(1.3, 1.0, 0.8);
        // The target is a different tessellation, so that no vertex coincides.
        let (t, target_tris) = sphere(23, 31);
        let rot = glam::Quat::from_rotation_y(0.37);
        let target: Vec<Vec3> = t.iter().map(|&p| (rot * p) * axes).collect();
        // Pins: poles and four points on the equator, at their ellipsoid images.
        let ring = |s: u32| 1 + 7 * 24 + s; // ring 8 is the equator
        let pins: Vec<LandmarkPair> = [
            0u32,
            template.len() as u32 - 1,
            ring(0),
            ring(6),
            ring(12),
            ring(18),
        ]
        .into_iter()
        .map(|v| LandmarkPair::vertex(v, template[v as usize] * axes))
        .collect();
        let fit = fit_nonrigid_icp(
            &template,
            &tris,
            &target,
            &target_tris,
            &pins,
            None,
            &NicpOptions::default(),
        )
        .unwrap();
        let diag = 2.0 * axes.length();
        let worst = fit
            .positions
            .iter()
            .map(|&p| ellipsoid_gap(p, axes))
            .fold(0.0f32, f32::max);
        // The ellipsoid's own tessellation is a chord polygon: within 0.5 % of the diagonal.
        assert!(worst < 0.005 * diag, "worst gap {worst}, diagonal {diag}");
        let pin_err = pins
            .iter()
            .map(|lm| fit.positions[lm.vertices[0] as usize].distance(lm.target))
            .fold(0.0f32, f32::max);
        assert!(pin_err < 0.01 * diag, "landmark error {pin_err}");
        // Anatomy, not just surface: each vertex lands at its own ellipsoid image.
        let worst_corr = template
            .iter()
            .zip(&fit.positions)
            .map(|(&p, &q)| q.distance(p * axes))
            .fold(0.0f32, f32::max);
        assert!(
            worst_corr < 0.03 * diag,
            "correspondence error {worst_corr}"
        );
        assert!(fit.matched.iter().all(|&m| m));
    }

    #[test]
    fn a_warped_ict_patch_finds_each_vertex_on_its_warped_image() {
        let loaded = crate::head::load_head(std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/assets/ict-facekit/generic_neutral_mesh.obj"
        )))
        .unwrap();
        let mesh = &loaded.head.meshes[0];
        // The face around the nose tip (the frontmost vertex).
        let nose = mesh
            .positions
            .iter()
            .copied()
            .max_by(|a, b| a.z.total_cmp(&b.z))
            .unwrap();
        let (lo, hi) = bounds(&mesh.positions);
        let radius = 0.12 * (hi - lo).length();
        let keep: Vec<Option<u32>> = {
            let mut next = 0;
            mesh.positions
                .iter()
                .map(|p| {
                    (p.distance(nose) < radius).then(|| {
                        next += 1;
                        next - 1
                    })
                })
                .collect()
        };
        let patch: Vec<Vec3> = mesh
            .positions
            .iter()
            .zip(&keep)
            .filter_map(|(&p, k)| k.map(|_| p))
            .collect();
        let tris: Vec<[u32; 3]> = mesh
            .triangles
            .iter()
            .filter_map(|t| {
                let m = t.map(|v| keep[v as usize]);
                Some([m[0]?, m[1]?, m[2]?])
            })
            .collect();
        // A smooth warp: wider cheeks, a longer face, the nose pushed forward.
        let warp = |p: Vec3| {
            let d = (p - nose) / radius;
            p + radius
                * Vec3::new(
                    0.12 * d.x * (1.0 - d.y * d.y).max(0.0),
                    0.10 * d.y,
                    0.08 * (-4.0 * d.length_squared()).exp(),
                )
        };
        let warped: Vec<Vec3> = patch.iter().map(|&p| warp(p)).collect();
        // Pins on a coarse grid of patch vertices, as feature points would be.
        let pins: Vec<LandmarkPair> = (0..patch.len())
            .step_by(patch.len() / 24)
            .map(|v| LandmarkPair::vertex(v as u32, warped[v]))
            .collect();
        let fit = fit_nonrigid_icp(
            &patch,
            &tris,
            &warped,
            &tris,
            &pins,
            None,
            &NicpOptions::default(),
        )
        .unwrap();
        let diag = (hi - lo).length();
        let mut errors: Vec<f32> = fit
            .positions
            .iter()
            .zip(&warped)
            .map(|(p, q)| p.distance(*q) / diag)
            .collect();
        errors.sort_by(f32::total_cmp);
        let median = errors[errors.len() / 2];
        let p95 = errors[errors.len() * 95 / 100];
        // Before the fit the median is the warp itself.
        let before = {
            let mut e: Vec<f32> = patch
                .iter()
                .zip(&warped)
                .map(|(p, q)| p.distance(*q) / diag)
                .collect();
            e.sort_by(f32::total_cmp);
            e[e.len() / 2]
        };
        assert!(median < 0.1 * before, "median {median} vs warp {before}");
        // Measured 0.85 %: what is left is slip along the surface (the data term only pulls
        // across it), largest near the patch's border where matches are rejected.
        assert!(p95 < 0.015, "95th percentile {p95}");
    }

    #[test]
    fn a_template_part_far_from_the_target_is_left_unmatched_and_follows_its_neighbours() {
        // A flat 2×1 strip whose right half has no target under it.
        let mut p = Vec::new();
        for j in 0..3 {
            for i in 0..9 {
                p.push(Vec3::new(i as f32 * 0.25, j as f32 * 0.25, 0.0));
            }
        }
        let mut tris = Vec::new();
        for j in 0..2u32 {
            for i in 0..8u32 {
                let a = j * 9 + i;
                tris.push([a, a + 1, a + 10]);
                tris.push([a, a + 10, a + 9]);
            }
        }
        let target = vec![
            Vec3::new(-0.1, -0.1, 0.1),
            Vec3::new(1.0, -0.1, 0.1),
            Vec3::new(1.0, 0.6, 0.1),
            Vec3::new(-0.1, 0.6, 0.1),
        ];
        let target_tris = [[0, 1, 2], [0, 2, 3]];
        let fit = fit_nonrigid_icp(
            &p,
            &tris,
            &target,
            &target_tris,
            &[],
            None,
            &NicpOptions::default(),
        )
        .unwrap();
        // The matched half moved up onto the target; the rest is rejected as on its border
        // or too far, and rides along.
        assert!(fit.matched[0] && !fit.matched[8]);
        assert!(
            (fit.positions[0].z - 0.1).abs() < 1e-3,
            "{}",
            fit.positions[0]
        );
        assert!(fit.positions[8].z > 0.05, "{}", fit.positions[8]);
    }

    #[test]
    fn bad_input_names_what_is_wrong() {
        let (p, t) = sphere(4, 6);
        let err = fit_nonrigid_icp(
            &p,
            &t,
            &p,
            &t,
            &[LandmarkPair::vertex(999, Vec3::ZERO)],
            None,
            &NicpOptions::default(),
        )
        .unwrap_err();
        assert_eq!(
            err,
            NicpError::BadLandmark {
                landmark: 0,
                vertex: 999,
                count: p.len()
            }
        );
        let err = fit_nonrigid_icp(&p, &t, &p, &[], &[], None, &NicpOptions::default());
        assert_eq!(err.unwrap_err(), NicpError::NoTriangles { which: "target" });
        let err = fit_nonrigid_icp(&p, &t, &p, &t, &[], Some(&[1.0]), &NicpOptions::default());
        assert!(matches!(err, Err(NicpError::WeightCount { given: 1, .. })));
    }
}
