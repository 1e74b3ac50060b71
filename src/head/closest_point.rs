//! Closest point on a mesh's surface, through parry3d's BVH.

use super::surface_point::{SurfacePoint, barycentric};
use super::{Head, Mesh};
use glam::Vec3;
use parry3d::bounding_volume::Aabb;
use parry3d::query::{PointQuery, PointQueryWithLocation};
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
        let (t, q) = self.nearest(p)?;
        Some((self.located(t, q), q.distance(p)))
    }

    /// The BVH triangle nearest to `p` and the projection on it.
    fn nearest(&self, p: Vec3) -> Option<(u32, Vec3)> {
        if !p.is_finite() {
            return None;
        }
        let (proj, (t, _)) = self.trimesh.project_local_point_and_get_location(p, false);
        Some((t, proj.point))
    }

    /// Point `q` on BVH triangle `t` as a location on the mesh.
    fn located(&self, t: u32, q: Vec3) -> SurfacePoint {
        let tri = self.trimesh.triangle(t);
        SurfacePoint {
            mesh: self.mesh_index,
            triangle: self.subset.as_ref().map_or(t, |s| s[t as usize]),
            barycentric: barycentric(q, tri.a, tri.b, tri.c),
        }
    }

    /// Twice the area times the unit normal of BVH triangle `t`.
    fn area_normal(&self, t: u32) -> Vec3 {
        let tri = self.trimesh.triangle(t);
        (tri.b - tri.a).cross(tri.c - tri.a)
    }

    /// [`ClosestPoint::query`], but on a triangle facing the same way as `normal` (head frame;
    /// zero: any) where the nearest one faces away from it and a facing one lies no farther
    /// than the nearest distance plus `reach`: the two lips of a closed mouth are the same place on opposite
    /// sides of one slit, and only their orientation tells them apart. Falls back to the
    /// nearest triangle where none faces `normal` within `reach`.
    pub fn query_facing(&self, p: Vec3, normal: Vec3, reach: f32) -> Option<(SurfacePoint, f32)> {
        let (t, q) = self.nearest(p)?;
        let d = q.distance(p);
        let n = normal.normalize_or_zero();
        // NOTE: a clearly opposite face only (cosine below -0.5): a triangle seen edge-on, or a
        // normal bent by a coarse mesh, keeps the nearest point.
        if n == Vec3::ZERO || self.area_normal(t).normalize_or_zero().dot(n) >= -0.5 {
            return Some((self.located(t, q), d));
        }
        let r = d + reach;
        let aabb = Aabb::from_half_extents(p, Vec3::splat(r));
        let facing = self
            .trimesh
            .bvh()
            .intersect_aabb(&aabb)
            .filter(|&c| self.area_normal(c).dot(n) > 0.0)
            .map(|c| {
                let q = self.trimesh.triangle(c).project_local_point(p, false).point;
                (c, q, q.distance(p))
            })
            .filter(|&(_, _, e)| e <= r)
            .min_by(|a, b| a.2.total_cmp(&b.2));
        Some(match facing {
            Some((c, q, e)) => (self.located(c, q), e),
            None => (self.located(t, q), d),
        })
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

    #[test]
    fn a_facing_query_takes_the_sheet_that_faces_its_way() {
        // Two lips closed in space: the upper sheet at z = 0.01 faces −z, the lower at z = 0
        // faces +z. A point just above both is nearest the upper sheet.
        let (a, b, c, d) = (Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y);
        let up = Vec3::Z * 0.01;
        let mesh = Mesh::new(
            "lips",
            vec![a, b, c, d, a + up, b + up, c + up, d + up],
            vec![[0, 1, 2], [0, 2, 3], [4, 6, 5], [4, 7, 6]],
        );
        let cp = ClosestPoint::new(0, &mesh).unwrap();
        let p = Vec3::new(0.3, 0.6, 0.02);
        let (nearest, _) = cp.query(p).unwrap();
        assert!(nearest.triangle >= 2, "the upper sheet is nearer");
        let (facing, d) = cp.query_facing(p, Vec3::Z, 0.1).unwrap();
        assert!(facing.triangle < 2, "the lower sheet faces +z: {facing:?}");
        assert!((d - 0.02).abs() < 1e-5);
        // Facing the nearest sheet's way, without a normal, or with nothing facing in reach:
        // the nearest point.
        for (normal, reach) in [(-Vec3::Z, 0.1), (Vec3::ZERO, 0.1), (Vec3::Z, 0.001)] {
            let (sp, _) = cp.query_facing(p, normal, reach).unwrap();
            assert_eq!(sp, nearest, "{normal} within {reach}");
        }
        // Seen edge-on (cosine −0.5 or more), the nearest sheet is kept.
        let edge_on = Vec3::new(1.0, 0.0, 0.5).normalize();
        assert_eq!(cp.query_facing(p, edge_on, 0.1).unwrap().0, nearest);
        // Over a subset in another order, results still index the mesh's triangles.
        let subset = ClosestPoint::over(0, &mesh, vec![3, 1, 2, 0]).unwrap();
        let (facing_sub, _) = subset.query_facing(p, Vec3::Z, 0.1).unwrap();
        assert_eq!(facing_sub.triangle, facing.triangle);
        let (nearest_sub, _) = subset.query(p).unwrap();
        assert_eq!(nearest_sub.triangle, nearest.triangle);
    }
}
