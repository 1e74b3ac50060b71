//! Least-squares sphere through points: eyeball centres and radii.

use glam::{DVec3, Vec3};

/// Centre, radius and RMS residual of the algebraic least-squares sphere through `points`
/// (#P ≥ 4, not coplanar). Solves |p|² = 2 c·p + (r² − |c|²) in the least-squares sense
/// (Kåsa's fit), in f64 about the centroid for conditioning.
pub fn fit_sphere(points: &[Vec3]) -> Option<(Vec3, f32, f32)> {
    if points.len() < 4 {
        return None;
    }
    let n = points.len() as f64;
    let mean = points.iter().map(|p| p.as_dvec3()).sum::<DVec3>() / n;
    // Normal equations of [2x 2y 2z 1] · [c; k] = |p|².
    let mut a = [[0f64; 4]; 4];
    let mut b = [0f64; 4];
    for p in points {
        let q = p.as_dvec3() - mean;
        let row = [2.0 * q.x, 2.0 * q.y, 2.0 * q.z, 1.0];
        let rhs = q.length_squared();
        for i in 0..4 {
            for j in 0..4 {
                a[i][j] += row[i] * row[j];
            }
            b[i] += row[i] * rhs;
        }
    }
    let x = solve4(a, b)?;
    let c = DVec3::new(x[0], x[1], x[2]);
    let r2 = x[3] + c.length_squared();
    if !(r2 > 0.0) {
        return None;
    }
    let r = r2.sqrt();
    let rms = (points
        .iter()
        .map(|p| ((p.as_dvec3() - mean - c).length() - r).powi(2))
        .sum::<f64>()
        / n)
        .sqrt();
    Some(((c + mean).as_vec3(), r as f32, rms as f32))
}

/// Gaussian elimination with partial pivoting; `None` when singular.
fn solve4(mut a: [[f64; 4]; 4], mut b: [f64; 4]) -> Option<[f64; 4]> {
    let scale = a.iter().flatten().fold(0f64, |m, v| m.max(v.abs()));
    for col in 0..4 {
        let piv = (col..4).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[piv][col].abs() <= 1e-12 * scale {
            return None;
        }
        a.swap(col, piv);
        b.swap(col, piv);
        for r in col + 1..4 {
            let f = a[r][col] / a[col][col];
            for c in col..4 {
                a[r][c] -= f * a[col][c];
            }
            b[r] -= f * b[col];
        }
    }
    let mut x = [0f64; 4];
    for r in (0..4).rev() {
        x[r] = (b[r] - (r + 1..4).map(|c| a[r][c] * x[c]).sum::<f64>()) / a[r][r];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_a_sampled_sphere() {
        let c = Vec3::new(16.36, 10.64, 26.69);
        let pts: Vec<Vec3> = (0..200)
            .map(|i| {
                let t = i as f32 * 0.7;
                let u = (i as f32 / 200.0) * 2.0 - 1.0;
                let s = (1.0 - u * u).sqrt();
                c + 12.91 * Vec3::new(s * t.cos(), s * t.sin(), u)
            })
            .collect();
        let (got, r, rms) = fit_sphere(&pts).unwrap();
        assert!(
            got.distance(c) < 1e-3 && (r - 12.91).abs() < 1e-3 && rms < 1e-3,
            "{got} {r} {rms}"
        );
    }

    #[test]
    fn coplanar_points_have_no_sphere() {
        let pts: Vec<Vec3> = (0..10)
            .map(|i| Vec3::new(i as f32, (i * i) as f32, 0.0))
            .collect();
        assert!(fit_sphere(&pts).is_none());
    }
}
