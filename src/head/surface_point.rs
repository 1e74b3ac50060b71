//! Locations on a head's surface that survive deformation.

use super::{Head, Mesh};
use glam::Vec3;

/// A point on one triangle of one mesh, in barycentric coordinates. Unlike a position it
/// follows the surface when the mesh deforms.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfacePoint {
    /// Index into `Head::meshes`.
    pub mesh: usize,
    /// Index into that mesh's `triangles`.
    pub triangle: u32,
    /// Weights of the triangle's three corners; they sum to 1.
    pub barycentric: [f32; 3],
}

impl SurfacePoint {
    /// The point at vertex `vertex` of mesh `mesh_index`: on the first triangle that uses it.
    /// `None` when no triangle uses the vertex.
    pub fn at_vertex(mesh_index: usize, mesh: &Mesh, vertex: u32) -> Option<SurfacePoint> {
        mesh.triangles.iter().enumerate().find_map(|(t, tri)| {
            let k = tri.iter().position(|&v| v == vertex)?;
            let mut barycentric = [0.0; 3];
            barycentric[k] = 1.0;
            Some(SurfacePoint {
                mesh: mesh_index,
                triangle: t as u32,
                barycentric,
            })
        })
    }

    /// [`SurfacePoint::at_vertex`] for every vertex at once (#V), in one pass over the
    /// triangles: per-vertex calls cost O(#T) each, quadratic over a dense head.
    pub fn at_vertices(mesh_index: usize, mesh: &Mesh) -> Vec<Option<SurfacePoint>> {
        let mut out: Vec<Option<SurfacePoint>> = vec![None; mesh.positions.len()];
        for (t, tri) in mesh.triangles.iter().enumerate() {
            for (k, &v) in tri.iter().enumerate() {
                if let Some(slot) = out.get_mut(v as usize).filter(|s| s.is_none()) {
                    let mut barycentric = [0.0; 3];
                    barycentric[k] = 1.0;
                    *slot = Some(SurfacePoint {
                        mesh: mesh_index,
                        triangle: t as u32,
                        barycentric,
                    });
                }
            }
        }
        out
    }

    /// Position in mesh-local coordinates, given the mesh's (possibly deformed) #V positions.
    pub fn locate(&self, positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec3 {
        let tri = triangles[self.triangle as usize];
        (0..3)
            .map(|k| positions[tri[k] as usize] * self.barycentric[k])
            .sum()
    }

    /// Position in the head frame on the undeformed head.
    pub fn position(&self, head: &Head) -> Vec3 {
        let mesh = &head.meshes[self.mesh];
        mesh.head_from_mesh
            .transform_point3(self.locate(&mesh.positions, &mesh.triangles))
    }

    /// The corner vertex with the largest weight (the nearest vertex of the triangle).
    pub fn nearest_vertex(&self, head: &Head) -> u32 {
        let tri = head.meshes[self.mesh].triangles[self.triangle as usize];
        let k = (0..3)
            .max_by(|&a, &b| self.barycentric[a].total_cmp(&self.barycentric[b]))
            .unwrap_or(0);
        tri[k]
    }
}

/// Barycentric coordinates of `p` (assumed in the triangle's plane) in triangle `a b c`;
/// degenerate triangles give the nearest corner.
pub fn barycentric(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> [f32; 3] {
    // Christer Ericson, Real-Time Collision Detection §3.4.
    let (v0, v1, v2) = (b - a, c - a, p - a);
    let (d00, d01, d11) = (v0.dot(v0), v0.dot(v1), v1.dot(v1));
    let (d20, d21) = (v2.dot(v0), v2.dot(v1));
    let denom = d00 * d11 - d01 * d01;
    if denom.abs() <= f32::EPSILON * d00.max(d11).max(f32::MIN_POSITIVE) * d00.max(d11) {
        let d = [
            p.distance_squared(a),
            p.distance_squared(b),
            p.distance_squared(c),
        ];
        let k = (0..3).min_by(|&i, &j| d[i].total_cmp(&d[j])).unwrap_or(0);
        let mut w = [0.0; 3];
        w[k] = 1.0;
        return w;
    }
    let v = (d11 * d20 - d01 * d21) / denom;
    let w = (d00 * d21 - d01 * d20) / denom;
    [1.0 - v - w, v, w]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn at_vertices_is_at_vertex_for_every_vertex() {
        // Vertex 4 is on no triangle; 5 is out of every triangle's range too.
        let mesh = Mesh::new(
            "m",
            vec![Vec3::ZERO; 6],
            vec![[0, 1, 2], [2, 1, 3], [3, 0, 2]],
        );
        let all = SurfacePoint::at_vertices(0, &mesh);
        for v in 0..6u32 {
            assert_eq!(
                all[v as usize],
                SurfacePoint::at_vertex(0, &mesh, v),
                "vertex {v}"
            );
        }
    }

    #[test]
    fn barycentric_reproduces_the_point() {
        let (a, b, c) = (
            Vec3::ZERO,
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(0.0, 3.0, 1.0),
        );
        let p = a * 0.2 + b * 0.5 + c * 0.3;
        let w = barycentric(p, a, b, c);
        for (got, want) in w.iter().zip([0.2, 0.5, 0.3]) {
            assert!((got - want).abs() < 1e-6, "{w:?}");
        }
    }

    #[test]
    fn a_vertex_location_follows_deformation() {
        let mesh = Mesh::new(
            "m",
            vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::ONE],
            vec![[0, 1, 2], [1, 3, 2]],
        );
        let sp = SurfacePoint::at_vertex(0, &mesh, 3).unwrap();
        assert_eq!(sp.triangle, 1);
        let moved: Vec<Vec3> = mesh.positions.iter().map(|p| *p + Vec3::Z).collect();
        assert_eq!(sp.locate(&moved, &mesh.triangles), Vec3::ONE + Vec3::Z);
        assert!(SurfacePoint::at_vertex(0, &Mesh::new("e", vec![Vec3::ZERO], vec![]), 0).is_none());
    }
}
