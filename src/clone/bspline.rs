//! The paper's "B-splines with weights", read in 3-D: an affine map plus a cubic B-spline
//! free-form deformation (a uniform lattice of control displacements) fitted to the
//! correspondences by least squares with a smoothness term whose weight follows the surface's
//! curvature.
//!
//! Vila Mani & Ostermann describe weighted splines in 1-D only (de Boor's weighted splines,
//! where weights stiffen or relax the spline locally). Our reading: minimise
//! Σ_i |A x_i + b + u(x_i) − y_i|² + λ Σ_k w_k |Δ² c_k|², where u is the FFD, c its control
//! displacements, Δ² second differences along each lattice axis, and w_k = 1 / (1 + κ_k / κ̄)
//! with κ_k the mean curvature of the domain surface near control point k (κ̄ its mean over
//! the lattice): curved regions (lips, eyelids, nose) bend more freely, flat ones (cheeks,
//! forehead) stay smooth. The affine part is fitted first, so similar heads map exactly.

use super::rbf::RbfError;
use faer::Mat;
use faer::linalg::solvers::Solve;
use glam::{DMat3, DVec3, Vec3};

/// Control points per axis.
pub const LATTICE: usize = 6;

/// The smoothness term's weight, relative to the data term (by their traces): a smoothing
/// spline (Wahba 1990, ch. 1), as the RBFs' ridge is. NOTE: it was 1e-3, near interpolation,
/// and the B-spline cloned other people 2-3× worse than every RBF (`faplay bench clone`,
/// Surrey identities 21-48 % median, ICT identities 3.9-10.6 %). The mapping G was the cause,
/// not F (the B-spline as F only with Wendland's G: 12-20 % on Surrey; as G only: 22-48 %): it
/// carries each FAP's motion onto the target through its Jacobian, and fitted exactly through
/// points that differ by identity, not by a smooth warp, that Jacobian bent between them. Not
/// the lattice's clamping at its box (extrapolating changed < 1 point) nor the smoothness' missing
/// mixed terms (< 3 points); a finer lattice (10 per axis) helped Surrey but doubled the error
/// on the ICT identities and the warps. At 1: Surrey 9.6-16.9 %, ICT identities 2.6-4.7 %, the
/// warps of Song 1.4 / 0.8 % (from 1.4 / 1.3), the warped ICT 2.7 % (from 1.1). At 3 and 10
/// people improve a little more and the stretched Song worsens (2.5 %, 4.1 %), where the
/// B-spline is the best interpolator.
const SMOOTHING: f64 = 1.0;

#[derive(Debug, Clone)]
pub struct BsplineFfd {
    linear: DMat3,
    offset: DVec3,
    lo: DVec3,
    h: DVec3,
    /// LATTICE³ control displacements, x fastest.
    coeffs: Vec<DVec3>,
}

/// Uniform cubic B-spline basis at fraction `f` of a cell (de Boor).
fn basis(f: f64) -> [f64; 4] {
    let g = 1.0 - f;
    [
        g * g * g / 6.0,
        (3.0 * f * f * f - 6.0 * f * f + 4.0) / 6.0,
        (-3.0 * f * f * f + 3.0 * f * f + 3.0 * f + 1.0) / 6.0,
        f * f * f / 6.0,
    ]
}

/// The lattice's smoothness term: squared second differences along each axis, each control
/// point's rows weighted by 1 / (1 + its curvature / the mean), so the lattice bends more
/// freely where the domain surface is curved.
fn smoothness(lo: DVec3, h: DVec3, curvature: &dyn Fn(DVec3) -> f64) -> Mat<f64> {
    let nc = LATTICE.pow(3);
    // Curvature weights per control point, normalised by their mean.
    let idx = |i: usize, j: usize, k: usize| i + LATTICE * (j + LATTICE * k);
    let centre = |i: usize, j: usize, k: usize| {
        lo + DVec3::new(i as f64 - 1.0, j as f64 - 1.0, k as f64 - 1.0) * h
    };
    let kappa: Vec<f64> = (0..nc)
        .map(|c| {
            curvature(centre(
                c % LATTICE,
                (c / LATTICE) % LATTICE,
                c / (LATTICE * LATTICE),
            ))
            .max(0.0)
        })
        .collect();
    let mean = kappa.iter().sum::<f64>() / nc as f64;
    let weight: Vec<f64> = kappa
        .iter()
        .map(|k| 1.0 / (1.0 + k / mean.max(f64::MIN_POSITIVE)))
        .collect();
    let mut smooth = Mat::<f64>::zeros(nc, nc);
    for k in 0..LATTICE {
        for j in 0..LATTICE {
            for i in 0..LATTICE {
                for axis in 0..3 {
                    let step = |d: i64| -> Option<usize> {
                        let (mut a, mut b, mut c) = (i as i64, j as i64, k as i64);
                        match axis {
                            0 => a += d,
                            1 => b += d,
                            _ => c += d,
                        }
                        let l = LATTICE as i64;
                        (a >= 0 && a < l && b >= 0 && b < l && c >= 0 && c < l)
                            .then(|| idx(a as usize, b as usize, c as usize))
                    };
                    if let (Some(m0), Some(p1)) = (step(-1), step(1)) {
                        let c0 = idx(i, j, k);
                        let w = weight[c0];
                        let row = [(m0, 1.0), (c0, -2.0), (p1, 1.0)];
                        for &(a, va) in &row {
                            for &(b, vb) in &row {
                                smooth[(a, b)] += w * va * vb;
                            }
                        }
                    }
                }
            }
        }
    }
    smooth
}

impl BsplineFfd {
    /// Fits `x_i ↦ y_i`. `curvature(p)` gives the domain surface's curvature near `p` (any
    /// consistent unit); `domain` points (e.g. the domain head's vertices) set the lattice's box.
    pub fn fit(
        x: &[Vec3],
        y: &[Vec3],
        domain: &[Vec3],
        curvature: &dyn Fn(DVec3) -> f64,
    ) -> Result<BsplineFfd, RbfError> {
        let n = x.len();
        if n < 4 {
            return Err(RbfError::TooFew(n));
        }
        // Affine part by least squares: [x 1] · M = y.
        let a = Mat::<f64>::from_fn(n, 4, |i, j| if j < 3 { x[i].as_dvec3()[j] } else { 1.0 });
        let b = Mat::<f64>::from_fn(n, 3, |i, k| y[i].as_dvec3()[k]);
        let ata = a.transpose() * &a;
        let atb = a.transpose() * &b;
        let m = ata.full_piv_lu().solve(&atb);
        if !m.norm_max().is_finite() {
            return Err(RbfError::Singular);
        }
        let col = |j: usize| DVec3::new(m[(j, 0)], m[(j, 1)], m[(j, 2)]);
        let linear = DMat3::from_cols(col(0), col(1), col(2));
        let offset = col(3);
        // Lattice over the domain's box, with a margin of one cell.
        let pts = if domain.is_empty() { x } else { domain };
        let lo = pts
            .iter()
            .fold(DVec3::splat(f64::MAX), |a, p| a.min(p.as_dvec3()));
        let hi = pts
            .iter()
            .fold(DVec3::splat(f64::MIN), |a, p| a.max(p.as_dvec3()));
        let h = ((hi - lo) / (LATTICE - 3) as f64).max(DVec3::splat(1e-9));
        let mut ffd = BsplineFfd {
            linear,
            offset,
            lo,
            h,
            coeffs: vec![DVec3::ZERO; LATTICE.pow(3)],
        };
        let residual: Vec<DVec3> = x
            .iter()
            .zip(y)
            .map(|(p, q)| q.as_dvec3() - ffd.affine(p.as_dvec3()))
            .collect();
        if residual.iter().all(|r| r.length() < 1e-12) {
            return Ok(ffd);
        }
        let nc = ffd.coeffs.len();
        let mut normal = Mat::<f64>::zeros(nc, nc);
        let mut rhs = Mat::<f64>::zeros(nc, 3);
        for (p, r) in x.iter().zip(&residual) {
            let w = ffd.weights(p.as_dvec3());
            for &(a, wa) in &w {
                for &(b, wb) in &w {
                    normal[(a, b)] += wa * wb;
                }
                for k in 0..3 {
                    rhs[(a, k)] += wa * r[k];
                }
            }
        }
        let smooth = smoothness(lo, h, curvature);
        // NOTE: λ balances the two terms by their traces, times SMOOTHING (see there).
        let tr = |m: &Mat<f64>| (0..nc).map(|i| m[(i, i)]).sum::<f64>();
        let lambda = SMOOTHING * tr(&normal) / tr(&smooth).max(f64::MIN_POSITIVE);
        let system = Mat::<f64>::from_fn(nc, nc, |a, b| normal[(a, b)] + lambda * smooth[(a, b)]);
        let c = system.full_piv_lu().solve(&rhs);
        if !c.norm_max().is_finite() {
            return Err(RbfError::Singular);
        }
        ffd.coeffs = (0..nc)
            .map(|i| DVec3::new(c[(i, 0)], c[(i, 1)], c[(i, 2)]))
            .collect();
        Ok(ffd)
    }

    fn affine(&self, p: DVec3) -> DVec3 {
        self.linear * p + self.offset
    }

    /// The 64 control points that influence `p`, with their weights.
    fn weights(&self, p: DVec3) -> Vec<(usize, f64)> {
        let t = ((p - self.lo) / self.h).clamp(DVec3::ZERO, DVec3::splat((LATTICE - 3) as f64));
        let cell = t.floor().min(DVec3::splat((LATTICE - 4) as f64));
        let f = t - cell;
        let (bx, by, bz) = (basis(f.x), basis(f.y), basis(f.z));
        let mut out = Vec::with_capacity(64);
        for (c, wz) in bz.iter().enumerate() {
            for (b, wy) in by.iter().enumerate() {
                for (a, wx) in bx.iter().enumerate() {
                    let i = cell.x as usize + a;
                    let j = cell.y as usize + b;
                    let k = cell.z as usize + c;
                    out.push((i + LATTICE * (j + LATTICE * k), wx * wy * wz));
                }
            }
        }
        out
    }

    pub fn eval(&self, p: Vec3) -> Vec3 {
        let q = p.as_dvec3();
        let u: DVec3 = self
            .weights(q)
            .iter()
            .map(|&(c, w)| self.coeffs[c] * w)
            .sum();
        (self.affine(q) + u).as_vec3()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cloud() -> Vec<Vec3> {
        (0..40)
            .map(|i| {
                let t = i as f32 * 0.7;
                Vec3::new(t.sin() * 5.0, (t * 1.3).cos() * 4.0, (t * 0.4).sin() * 3.0)
            })
            .collect()
    }

    #[test]
    fn affine_maps_are_exact() {
        let x = cloud();
        let m = glam::Mat3::from_rotation_z(0.3) * 2.0;
        let y: Vec<Vec3> = x
            .iter()
            .map(|p| m * *p + Vec3::new(1.0, 2.0, 3.0))
            .collect();
        let f = BsplineFfd::fit(&x, &y, &x, &|_| 1.0).unwrap();
        let q = Vec3::new(0.5, -1.0, 0.25);
        assert!(f.eval(q).distance(m * q + Vec3::new(1.0, 2.0, 3.0)) < 1e-4);
    }

    #[test]
    fn a_smooth_warp_is_followed_closely_at_the_points() {
        let x = cloud();
        let warp = |p: Vec3| {
            p + Vec3::new(
                0.3 * (p.y * 0.4).sin(),
                0.2 * (p.x * 0.3).cos(),
                0.1 * p.x * p.y / 20.0,
            )
        };
        let y: Vec<Vec3> = x.iter().map(|p| warp(*p)).collect();
        let f = BsplineFfd::fit(&x, &y, &x, &|_| 1.0).unwrap();
        let worst = x
            .iter()
            .map(|p| f.eval(*p).distance(warp(*p)))
            .fold(0.0, f32::max);
        // The warp moves points by up to 0.3; the fit leaves a small fraction of that.
        assert!(worst < 0.05, "{worst}");
    }
}
