//! Ground-truth targets for the cloning benchmark: a head re-triangulated so that every new
//! vertex is a known point of the old surface, then bent by a smooth non-linear warp.
//!
//! Re-triangulation: 1 → 4 midpoint subdivision (as `subdivide_head.rs`), then every original
//! vertex moved to barycentric (0.8, 0.1, 0.1) of its first triangle, so no target vertex
//! coincides with a source vertex: a correspondence has to find points inside triangles, the
//! case where nearest-vertex correspondence loses motion.

use super::subdivide_head::{children, edges, split_ranges};
use faplay::head::{ClosestPoint, FeaturePoints, Head, Label, Mesh};
use glam::{Mat4, Vec3};

/// Where a re-triangulated vertex came from: `Σ weights[k] · old vertex corners[k]` of the
/// same mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Origin {
    pub corners: [u32; 3],
    pub weights: [f32; 3],
}

impl Origin {
    /// The point on `positions` (#V old positions of its mesh, any frame).
    pub fn locate(&self, positions: &[Vec3]) -> Vec3 {
        (0..3)
            .map(|k| self.weights[k] * positions[self.corners[k] as usize])
            .sum()
    }
}

/// A smooth non-linear map of the head frame, scaled to the head so that it bends every head
/// alike: `x ↦ c + L · w((x − c) / L)` with `c` the bounding-box centre, `L` its diagonal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Warp {
    pub kind: WarpKind,
    pub center: Vec3,
    pub diagonal: f32,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WarpKind {
    /// Anisotropic stretch (wider, shorter face), the face bent back at its sides and a
    /// sinusoidal ripple of 1.5 % of the diagonal.
    StretchBend,
    /// Twist about the vertical axis, growing with height (±9° over the head), plus a chin
    /// pushed forward.
    Twist,
}

impl WarpKind {
    pub fn name(&self) -> &'static str {
        match self {
            WarpKind::StretchBend => "stretch + bend",
            WarpKind::Twist => "twist",
        }
    }
}

impl Warp {
    pub fn for_head(kind: WarpKind, head: &Head) -> Warp {
        let (lo, hi) = head.bounds().unwrap_or((Vec3::ZERO, Vec3::ONE));
        Warp {
            kind,
            center: (lo + hi) * 0.5,
            diagonal: (hi - lo).length().max(f32::MIN_POSITIVE),
        }
    }

    /// Head frame → head frame. Both warps are orientation-preserving (Jacobian determinant
    /// > 0 over the head's box), so a warped head is a plausible other head.
    pub fn apply(&self, p: Vec3) -> Vec3 {
        let u = (p - self.center) / self.diagonal;
        use std::f32::consts::TAU;
        let w = match self.kind {
            WarpKind::StretchBend => Vec3::new(
                1.08 * u.x + 0.015 * (TAU * 0.9 * u.y + 0.4).sin(),
                0.94 * u.y + 0.01 * (TAU * 0.7 * u.x).sin(),
                1.02 * u.z - 0.6 * u.x * u.x + 0.015 * (TAU * 0.8 * u.y).sin(),
            ),
            WarpKind::Twist => {
                let a = 0.3 * u.y;
                let (s, c) = a.sin_cos();
                Vec3::new(
                    c * u.x + s * u.z,
                    u.y,
                    -s * u.x + c * u.z + 0.1 * (-u.y).max(0.0).powi(2),
                )
            }
        };
        self.center + self.diagonal * w
    }
}

/// A re-triangulated, warped head and where each of its vertices came from.
pub struct WarpedHead {
    /// Same meshes, names and order as the original; positions in the head frame
    /// (`head_from_mesh` = identity); no UVs (the benchmark does not render it).
    pub head: Head,
    /// Per mesh, per new vertex.
    pub origins: Vec<Vec<Origin>>,
    /// The original's feature points carried over: warped, then snapped to the new surface.
    pub feature_points: FeaturePoints,
}

/// Re-triangulates every mesh of `head` and warps it by `warp`.
pub fn warp_head(head: &Head, points: &FeaturePoints, warp: &Warp) -> WarpedHead {
    let mut meshes = Vec::with_capacity(head.meshes.len());
    let mut origins = Vec::with_capacity(head.meshes.len());
    for mesh in &head.meshes {
        let (triangles, origin) = retriangulate(mesh.positions.len(), &mesh.triangles);
        let old = mesh.head_positions();
        let positions = origin.iter().map(|o| warp.apply(o.locate(&old))).collect();
        let material_ranges = split_ranges(&mesh.material_ranges);
        meshes.push(Mesh {
            name: mesh.name.clone(),
            positions,
            triangles,
            uvs: Vec::new(),
            triangle_uvs: Vec::new(),
            materials: mesh.materials.clone(),
            material_ranges,
            head_from_mesh: Mat4::IDENTITY,
        });
        origins.push(origin);
    }
    let out = Head {
        source: format!("{} (re-triangulated, {})", head.source, warp.kind.name()),
        meshes,
    };
    let closest: Vec<Option<ClosestPoint>> = out
        .meshes
        .iter()
        .enumerate()
        .map(|(i, m)| ClosestPoint::new(i, m))
        .collect();
    let carry = |label: &Label, sp: &faplay::head::SurfacePoint| {
        let p = warp.apply(sp.position(head));
        closest[sp.mesh]
            .as_ref()
            .and_then(|c| c.query(p))
            .map(|(q, _)| (*label, q))
    };
    let feature_points = FeaturePoints {
        source: format!("{} (warped)", points.source),
        points: points
            .points
            .iter()
            .filter_map(|(l, sp)| carry(l, sp))
            .collect(),
        anchors: points
            .anchors
            .iter()
            .filter_map(|(l, sp)| carry(l, sp))
            .collect(),
        // The warp changes the face's proportions: the target measures its own.
        declared_fapu: None,
        snapped: Default::default(),
    };
    WarpedHead {
        head: out,
        origins,
        feature_points,
    }
}

/// Triangles and vertex origins of one re-triangulated mesh (`vertices` old vertices, #T old
/// triangles with indices in range): the children of `subdivide_head.rs`, old vertices keeping
/// their indices but moved into their first triangle, edge midpoints after them in first-seen
/// order.
pub(super) fn retriangulate(
    vertices: usize,
    triangles: &[[u32; 3]],
) -> (Vec<[u32; 3]>, Vec<Origin>) {
    let mut origin: Vec<Origin> = (0..vertices as u32)
        .map(|v| Origin {
            corners: [v; 3],
            weights: [1.0, 0.0, 0.0],
        })
        .collect();
    let mut moved = vec![false; vertices];
    for t in triangles {
        for k in 0..3 {
            let v = t[k] as usize;
            if !moved[v] {
                moved[v] = true;
                // NOTE: 0.8 keeps the moved vertex inside the triangle's corner child, away
                // from the neighbours' children, so no new triangle folds over.
                origin[v] = Origin {
                    corners: [t[k], t[(k + 1) % 3], t[(k + 2) % 3]],
                    weights: [0.8, 0.1, 0.1],
                };
            }
        }
    }
    let e = edges(triangles);
    origin.extend(e.ends.iter().map(|&[a, b]| Origin {
        corners: [a, b, b],
        weights: [0.5, 0.5, 0.0],
    }));
    let base = vertices as u32;
    let out = triangles
        .iter()
        .zip(&e.of_triangle)
        .flat_map(|(&t, m)| children(t, m.map(|i| base + i)))
        .collect();
    (out, origin)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> Head {
        let mesh = Mesh::new(
            "m",
            vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y],
            vec![[0, 1, 2], [0, 2, 3]],
        );
        Head {
            source: "square".into(),
            meshes: vec![mesh],
        }
    }

    #[test]
    fn no_new_vertex_is_an_old_one_and_every_one_lies_on_the_old_surface() {
        let head = square();
        let (tris, origin) = retriangulate(4, &head.meshes[0].triangles);
        assert_eq!(tris.len(), 8);
        assert_eq!(origin.len(), 4 + 5);
        let old = &head.meshes[0].positions;
        for (i, o) in origin.iter().enumerate() {
            let p = o.locate(old);
            assert!((o.weights.iter().sum::<f32>() - 1.0).abs() < 1e-6);
            assert!(p.z == 0.0 && (0.0..=1.0).contains(&p.x) && (0.0..=1.0).contains(&p.y));
            for q in old {
                assert!(
                    p.distance(*q) > 0.05,
                    "vertex {i} at {p} sits on an old vertex"
                );
            }
        }
    }

    #[test]
    fn warps_keep_orientation_over_the_head() {
        let head = square();
        for kind in [WarpKind::StretchBend, WarpKind::Twist] {
            let w = Warp::for_head(kind, &head);
            let h = 1e-3 * w.diagonal;
            for i in 0..=10 {
                for j in 0..=10 {
                    for k in 0..=10 {
                        let p = w.center
                            + w.diagonal * (Vec3::new(i as f32, j as f32, k as f32) / 10.0 - 0.5);
                        let d = |e: Vec3| (w.apply(p + h * e) - w.apply(p - h * e)) / (2.0 * h);
                        let det =
                            glam::Mat3::from_cols(d(Vec3::X), d(Vec3::Y), d(Vec3::Z)).determinant();
                        assert!(det > 0.5, "{kind:?} folds at {p}: det {det}");
                    }
                }
            }
        }
    }
}
