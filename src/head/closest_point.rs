//! Closest point on a mesh's surface, through parry3d's BVH.

use super::surface_point::{SurfacePoint, barycentric};
use super::{Head, Mesh};
use glam::Vec3;
use parry3d::query::PointQueryWithLocation;
use parry3d::shape::TriMesh;

/// A mesh's triangles in the head frame, with the BVH built once for many queries.
pub struct ClosestPoint {
    mesh_index: usize,
    trimesh: TriMesh,
    /// Mesh triangle of each BVH triangle, when built over a subset.
    subset: Option<Vec<u32>>,
}

impl ClosestPoint {
    /// `None` for a mesh with no triangles (nothing to project onto).
    pub fn new(mesh_index: usize, mesh: &Mesh) -> Option<ClosestPoint> {
        if mesh.triangles.is_empty() {
            return None;
        }
        let trimesh = TriMesh::new(mesh.head_positions(), mesh.triangles.clone()).ok()?;
        Some(ClosestPoint {
            mesh_index,
            trimesh,
            subset: None,
        })
    }

    /// Over the mesh triangles `triangles` only; results still index the whole mesh.
    pub fn over(mesh_index: usize, mesh: &Mesh, triangles: Vec<u32>) -> Option<ClosestPoint> {
        if triangles.is_empty() {
            return None;
        }
        let tris = triangles
            .iter()
            .map(|&t| mesh.triangles[t as usize])
            .collect();
        let trimesh = TriMesh::new(mesh.head_positions(), tris).ok()?;
        Some(ClosestPoint {
            mesh_index,
            trimesh,
            subset: Some(triangles),
        })
    }

    /// The surface point nearest to `p` (head frame) and its distance; `None` for non-finite `p`.
    pub fn query(&self, p: Vec3) -> Option<(SurfacePoint, f32)> {
        if !p.is_finite() {
            return None;
        }
        let (proj, (triangle, _)) = self.trimesh.project_local_point_and_get_location(p, false);
        let tri = self.trimesh.triangle(triangle);
        let bary = barycentric(proj.point, tri.a, tri.b, tri.c);
        let triangle = self
            .subset
            .as_ref()
            .map_or(triangle, |s| s[triangle as usize]);
        let sp = SurfacePoint {
            mesh: self.mesh_index,
            triangle,
            barycentric: bary,
        };
        Some((sp, proj.point.distance(p)))
    }
}

/// The nearest surface point to `p` over the given meshes of `head` (all when `meshes` is empty).
pub fn closest_point_on_head(
    head: &Head,
    meshes: &[usize],
    p: Vec3,
) -> Option<(SurfacePoint, f32)> {
    let all: Vec<usize>;
    let meshes = if meshes.is_empty() {
        all = (0..head.meshes.len()).collect();
        &all
    } else {
        meshes
    };
    meshes
        .iter()
        .filter_map(|&m| ClosestPoint::new(m, &head.meshes[m])?.query(p))
        .min_by(|a, b| a.1.total_cmp(&b.1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projects_onto_the_nearest_triangle_interior() {
        let mesh = Mesh::new(
            "quad",
            vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y],
            vec![[0, 1, 2], [0, 2, 3]],
        );
        let cp = ClosestPoint::new(0, &mesh).unwrap();
        let (sp, d) = cp.query(Vec3::new(0.25, 0.75, 2.0)).unwrap();
        assert!((d - 2.0).abs() < 1e-5);
        assert_eq!(sp.triangle, 1);
        let p = sp.locate(&mesh.positions, &mesh.triangles);
        assert!(p.distance(Vec3::new(0.25, 0.75, 0.0)) < 1e-5, "{p}");
    }
}
