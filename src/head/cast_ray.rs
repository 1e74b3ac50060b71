//! The first surface point a ray meets: where a click on a drawn head lands.

use super::Head;
use super::surface_point::{SurfacePoint, barycentric};
use glam::Vec3;
use parry3d::query::{Ray, RayCast};
use parry3d::shape::TriMesh;

/// Every mesh of a head (head frame, or given posed positions) with its BVH, built once for
/// many rays.
pub struct RayCaster {
    /// (mesh index, triangles) for each mesh with triangles.
    meshes: Vec<(usize, TriMesh)>,
}

impl RayCaster {
    /// The head at rest.
    pub fn new(head: &Head) -> RayCaster {
        let positions: Vec<Vec<Vec3>> = head.meshes.iter().map(|m| m.head_positions()).collect();
        RayCaster::posed(head, positions)
    }

    /// The head with its vertices at `positions` (per mesh, #V by 3, head frame), as a pose
    /// draws it.
    pub fn posed(head: &Head, positions: Vec<Vec<Vec3>>) -> RayCaster {
        let meshes = head
            .meshes
            .iter()
            .zip(positions)
            .enumerate()
            .filter(|(_, (m, p))| !m.triangles.is_empty() && p.len() == m.positions.len())
            .filter_map(|(i, (m, p))| Some((i, TriMesh::new(p, m.triangles.clone()).ok()?)))
            .collect();
        RayCaster { meshes }
    }

    /// The nearest surface point along the ray from `origin` in direction `dir` (head frame),
    /// and its distance in units of `dir`'s length; `None` when the ray meets nothing. Either
    /// side of a triangle counts.
    pub fn cast(&self, origin: Vec3, dir: Vec3) -> Option<(SurfacePoint, f32)> {
        if !origin.is_finite() || !dir.is_finite() || dir == Vec3::ZERO {
            return None;
        }
        let ray = Ray::new(origin, dir);
        self.meshes
            .iter()
            .filter_map(|(m, trimesh)| {
                let hit = trimesh.cast_local_ray_and_get_normal(&ray, f32::MAX, false)?;
                let t = hit.subshape;
                let tri = trimesh.triangle(t);
                let p = origin + dir * hit.time_of_impact;
                let sp = SurfacePoint {
                    mesh: *m,
                    triangle: t,
                    barycentric: barycentric(p, tri.a, tri.b, tri.c),
                };
                Some((sp, hit.time_of_impact))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::head::Mesh;

    fn quads() -> Head {
        let quad = |z: f32| {
            Mesh::new(
                format!("z{z}"),
                vec![
                    Vec3::new(0.0, 0.0, z),
                    Vec3::new(1.0, 0.0, z),
                    Vec3::new(1.0, 1.0, z),
                    Vec3::new(0.0, 1.0, z),
                ],
                vec![[0, 1, 2], [0, 2, 3]],
            )
        };
        Head {
            source: "quads".into(),
            meshes: vec![quad(0.0), quad(1.0)],
        }
    }

    #[test]
    fn a_ray_lands_on_the_nearest_triangle_under_it() {
        let head = quads();
        let caster = RayCaster::new(&head);
        let (sp, t) = caster
            .cast(Vec3::new(0.25, 0.75, 5.0), Vec3::new(0.0, 0.0, -1.0))
            .unwrap();
        assert_eq!(
            (sp.mesh, sp.triangle),
            (1, 1),
            "the front quad, upper-left triangle"
        );
        assert!((t - 4.0).abs() < 1e-5);
        assert!(sp.position(&head).distance(Vec3::new(0.25, 0.75, 1.0)) < 1e-5);
        assert!(caster.cast(Vec3::new(3.0, 0.5, 5.0), -Vec3::Z).is_none());
    }

    #[test]
    fn a_posed_caster_follows_the_pose() {
        let head = quads();
        let mut posed: Vec<Vec<Vec3>> = head.meshes.iter().map(|m| m.head_positions()).collect();
        posed[1].iter_mut().for_each(|p| p.x += 10.0);
        let caster = RayCaster::posed(&head, posed);
        let (sp, _) = caster.cast(Vec3::new(0.25, 0.75, 5.0), -Vec3::Z).unwrap();
        assert_eq!(sp.mesh, 0, "the front quad moved away");
    }
}
