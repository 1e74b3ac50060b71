//! The similarity (rotation, one scale, translation) that best maps points onto others in the
//! least-squares sense: Umeyama, "Least-squares estimation of transformation parameters
//! between two point patterns" (IEEE PAMI 13(4), 1991), eqs. 34–43.

use faer::Mat;
use glam::{DMat3, DVec3, Mat4, Vec3};

/// `b_from_a` minimising Σ |b_i − (s R a_i + t)|² over rotations R (no reflection), scales
/// s > 0 and translations t; `a` and `b` are #P by 3 with #P ≥ 3. `None` when the points are
/// too few, of different counts, not finite, or all on one point.
pub fn fit_similarity(a: &[Vec3], b: &[Vec3]) -> Option<Mat4> {
    if a.len() != b.len() || a.len() < 3 {
        return None;
    }
    let n = a.len() as f64;
    let mean = |p: &[Vec3]| p.iter().map(|v| v.as_dvec3()).sum::<DVec3>() / n;
    let (ma, mb) = (mean(a), mean(b));
    // Σ_ab (eq. 38) and σ_a² (eq. 36).
    let mut cov = Mat::<f64>::zeros(3, 3);
    let mut var_a = 0.0;
    for (pa, pb) in a.iter().zip(b) {
        let (da, db) = (pa.as_dvec3() - ma, pb.as_dvec3() - mb);
        var_a += da.length_squared() / n;
        for r in 0..3 {
            for c in 0..3 {
                cov[(r, c)] += db[r] * da[c] / n;
            }
        }
    }
    if !(var_a > 0.0 && var_a.is_finite()) {
        return None;
    }
    let svd = cov.svd().ok()?;
    let (u, v, d) = (svd.U(), svd.V(), svd.S().column_vector());
    let to_mat3 = |m: faer::MatRef<'_, f64>| {
        DMat3::from_cols_array(&[
            m[(0, 0)],
            m[(1, 0)],
            m[(2, 0)],
            m[(0, 1)],
            m[(1, 1)],
            m[(2, 1)],
            m[(0, 2)],
            m[(1, 2)],
            m[(2, 2)],
        ])
    };
    let (u, v) = (to_mat3(u), to_mat3(v));
    // S = diag(1, 1, −1) when U Vᵀ would reflect (eq. 43).
    let flip = if u.determinant() * v.determinant() < 0.0 {
        -1.0
    } else {
        1.0
    };
    let s_diag = DVec3::new(1.0, 1.0, flip);
    let rotation = u * DMat3::from_diagonal(s_diag) * v.transpose();
    let trace = d[0] * s_diag.x + d[1] * s_diag.y + d[2] * s_diag.z;
    let scale = trace / var_a;
    if !(scale > 0.0 && scale.is_finite()) {
        return None;
    }
    let translation = mb - scale * (rotation * ma);
    let linear = (rotation * scale).as_mat3();
    Some(Mat4::from_cols(
        linear.x_axis.extend(0.0),
        linear.y_axis.extend(0.0),
        linear.z_axis.extend(0.0),
        translation.as_vec3().extend(1.0),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Quat;

    #[test]
    fn a_scaled_turned_and_moved_copy_is_undone_exactly() {
        let a = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 2.0, 0.0),
            Vec3::new(0.0, 0.0, 3.0),
            Vec3::new(1.0, 1.0, 1.0),
        ];
        let turn = Quat::from_euler(glam::EulerRot::YXZ, 0.7, -0.4, 2.5);
        let b_from_a = Mat4::from_scale_rotation_translation(
            Vec3::splat(6.5),
            turn,
            Vec3::new(10.0, -3.0, 4.0),
        );
        let b: Vec<Vec3> = a.iter().map(|&p| b_from_a.transform_point3(p)).collect();
        let fit = fit_similarity(&a, &b).unwrap();
        for (pa, pb) in a.iter().zip(&b) {
            assert!(fit.transform_point3(*pa).distance(*pb) < 1e-4);
        }
    }

    #[test]
    fn a_mirror_image_gets_a_rotation_not_a_reflection() {
        let a = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(0.0, 0.0, 1.0),
        ];
        let b: Vec<Vec3> = a.iter().map(|p| Vec3::new(-p.x, p.y, p.z)).collect();
        let fit = fit_similarity(&a, &b).unwrap();
        assert!(glam::Mat3::from_mat4(fit).determinant() > 0.0);
    }

    #[test]
    fn points_all_in_one_place_have_no_similarity() {
        let a = [Vec3::ONE; 4];
        assert!(fit_similarity(&a, &a).is_none());
        assert!(fit_similarity(&a[..2], &a[..2]).is_none());
    }
}
