//! Area-weighted vertex normals: the sum of the incident triangles' cross products,
//! normalised, as faplay's renderer computes them every frame (`shaders/normals.wgsl`).

use glam::Vec3;

/// Unit normal per vertex (#V), from #T triangles of indices into `positions` (#V by 3);
/// a vertex in no triangle, or only in degenerate ones, gets +z.
pub fn vertex_normals(positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec<Vec3> {
    let mut n = vec![Vec3::ZERO; positions.len()];
    for t in triangles {
        let [a, b, c] = t.map(|i| positions[i as usize]);
        let face = (b - a).cross(c - a);
        for &i in t {
            n[i as usize] += face;
        }
    }
    n.into_iter()
        .map(|v| v.try_normalize().unwrap_or(Vec3::Z))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_folded_quad_averages_its_faces_by_area_and_a_lone_vertex_points_up() {
        let p = [
            Vec3::ZERO,
            Vec3::X,
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(0.0, -2.0, 2.0),
            Vec3::splat(9.0),
        ];
        let n = vertex_normals(&p, &[[0, 1, 2], [1, 0, 3]]);
        assert!((n[2] - Vec3::Z).length() < 1e-6);
        // Vertex 0 sees both faces, each by its cross product (twice its area): the second,
        // (0, 2, 2), weighs 2√2 against the first's 1.
        let expect = (Vec3::Z + Vec3::new(0.0, 2.0, 2.0)).normalize();
        assert!((n[0] - expect).length() < 1e-6, "{:?}", n[0]);
        assert_eq!(n[4], Vec3::Z);
    }
}
