//! A discrete mean-curvature magnitude per vertex.

use glam::Vec3;

/// Umbrella-operator curvature per vertex: |v − mean of its neighbours| / mean edge², a
/// discrete mean-curvature magnitude (Desbrun et al. 1999, uniform weights).
pub fn umbrella_curvature(positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec<f32> {
    let mut sum = vec![Vec3::ZERO; positions.len()];
    let mut count = vec![0u32; positions.len()];
    let mut edge = (0f64, 0usize);
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (t[k] as usize, t[(k + 1) % 3] as usize);
            sum[a] += positions[b];
            sum[b] += positions[a];
            count[a] += 1;
            count[b] += 1;
            edge.0 += positions[a].distance(positions[b]) as f64;
            edge.1 += 1;
        }
    }
    let e = (edge.0 / edge.1.max(1) as f64) as f32;
    (0..positions.len())
        .map(|v| {
            if count[v] == 0 {
                0.0
            } else {
                (positions[v] - sum[v] / count[v] as f32).length() / (e * e).max(f32::MIN_POSITIVE)
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fan of `n` triangles around vertex 0, its rim at height `h`.
    fn fan(n: usize, h: f32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let mut p = vec![Vec3::ZERO];
        for k in 0..n {
            let a = k as f32 / n as f32 * std::f32::consts::TAU;
            p.push(Vec3::new(a.cos(), a.sin(), h));
        }
        let t = (0..n as u32)
            .map(|k| [0, 1 + k, 1 + (k + 1) % n as u32])
            .collect();
        (p, t)
    }

    #[test]
    fn a_flat_fan_has_no_curvature_at_its_centre_and_a_raised_rim_has() {
        let (p, t) = fan(8, 0.0);
        assert!(umbrella_curvature(&p, &t)[0] < 1e-6);
        let (p, t) = fan(8, 0.5);
        assert!(umbrella_curvature(&p, &t)[0] > 0.1);
    }

    #[test]
    fn a_vertex_on_no_triangle_has_zero() {
        let (mut p, t) = fan(6, 0.3);
        p.push(Vec3::splat(9.0));
        assert_eq!(*umbrella_curvature(&p, &t).last().unwrap(), 0.0);
    }
}
