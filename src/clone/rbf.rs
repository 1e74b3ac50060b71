//! Radial basis function interpolation R³ → R³ with a linear polynomial term.
//!
//! `F(x) = Σ_i w_i φ(d(x, c_i)) + A x + b`, with `Σ w_i = 0`, `Σ w_i c_iᵀ = 0` (the side
//! conditions that make the system square and reproduce affine maps exactly). Dense solve with
//! faer (full-pivoting LU), in f64.

use faer::Mat;
use faer::linalg::solvers::Solve;
use glam::{DVec3, Vec3};

/// The radial function, applied to a distance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kernel {
    /// Wu's compactly supported ψ(r) = (1 − r)⁴₊ (4 + 16r + 12r² + 3r³), r = d / support: the
    /// paper's eq. (5) (Schaback's survey [6]); the printed formula lost its subscript `+`, and
    /// the paper writes r = ‖t − t_i‖² where the function wants the plain distance.
    Wu { support: f64 },
    /// Wendland's φ(r) = (1 − r)⁴₊ (4r + 1), r = d / support (Wendland 1995, C² in 3-D).
    Wendland { support: f64 },
    /// Hardy's multiquadric √(d² + c²), as in the paper's references.
    Multiquadric { c: f64 },
    /// Polyharmonic d³ ("cubic"), conditionally positive definite of order 2.
    Cubic,
}

impl Kernel {
    pub fn eval(&self, d: f64) -> f64 {
        match *self {
            Kernel::Wu { support } => {
                let r = d / support;
                if r >= 1.0 {
                    0.0
                } else {
                    (1.0 - r).powi(4) * (4.0 + 16.0 * r + 12.0 * r * r + 3.0 * r * r * r)
                }
            }
            Kernel::Wendland { support } => {
                let r = d / support;
                if r >= 1.0 {
                    0.0
                } else {
                    (1.0 - r).powi(4) * (4.0 * r + 1.0)
                }
            }
            Kernel::Multiquadric { c } => (d * d + c * c).sqrt(),
            Kernel::Cubic => d * d * d,
        }
    }
}

/// A fitted interpolant.
#[derive(Debug, Clone)]
pub struct Rbf {
    pub kernel: Kernel,
    pub centers: Vec<DVec3>,
    /// #centers weights, one 3-vector each.
    pub weights: Vec<DVec3>,
    /// Affine part: x ↦ linear · x + offset.
    pub linear: glam::DMat3,
    pub offset: DVec3,
    /// Ridge added to the kernel diagonal (0 unless the kernel matrix needed it).
    pub regularisation: f64,
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum RbfError {
    #[error(
        "{0} correspondences are too few for an RBF with a linear term (need at least 4 not coplanar)"
    )]
    TooFew(usize),
    #[error("the RBF system is singular (coincident or coplanar feature points?)")]
    Singular,
}

impl Rbf {
    /// Fits `F(centers[i]) = values[i]`. `distance(i, j)` gives the distance between centers
    /// (Euclidean or along the surface); `ridge` (≥ 0) is added to the kernel's diagonal, in
    /// units of its mean absolute entry, for systems that surface distances make indefinite.
    pub fn fit(
        kernel: Kernel,
        centers: &[Vec3],
        values: &[Vec3],
        distance: &dyn Fn(usize, usize) -> f64,
        ridge: f64,
    ) -> Result<Rbf, RbfError> {
        let n = centers.len();
        if n < 4 {
            return Err(RbfError::TooFew(n));
        }
        let c: Vec<DVec3> = centers.iter().map(|p| p.as_dvec3()).collect();
        let mut phi = vec![0.0f64; n * n];
        for i in 0..n {
            for j in 0..n {
                phi[i * n + j] = kernel.eval(distance(i, j));
            }
        }
        let scale = phi.iter().map(|v| v.abs()).sum::<f64>() / (n * n) as f64;
        let lambda = ridge * scale.max(f64::MIN_POSITIVE);
        let m = n + 4;
        let a = Mat::<f64>::from_fn(m, m, |i, j| match (i < n, j < n) {
            (true, true) => phi[i * n + j] + if i == j { lambda } else { 0.0 },
            (true, false) => poly(c[i], j - n),
            (false, true) => poly(c[j], i - n),
            (false, false) => 0.0,
        });
        let b = Mat::<f64>::from_fn(
            m,
            3,
            |i, k| if i < n { values[i].as_dvec3()[k] } else { 0.0 },
        );
        let lu = a.full_piv_lu();
        let x = lu.solve(&b);
        // Reject near-singular systems instead of returning garbage.
        let residual = (a.as_ref() * x.as_ref() - b.as_ref()).norm_max();
        if !x.norm_max().is_finite() || residual > 1e-6 * b.norm_max().max(1.0) {
            return Err(RbfError::Singular);
        }
        let row = |i: usize| DVec3::new(x[(i, 0)], x[(i, 1)], x[(i, 2)]);
        let weights = (0..n).map(row).collect();
        let offset = row(n);
        // Row n + 1 + j holds the coefficients of coordinate j for the three outputs: column j.
        let linear = glam::DMat3::from_cols(row(n + 1), row(n + 2), row(n + 3));
        Ok(Rbf {
            kernel,
            centers: c,
            weights,
            linear,
            offset,
            regularisation: lambda,
        })
    }

    /// Evaluates at `x` given its distances to every center (same metric as the fit).
    pub fn eval_with(&self, x: Vec3, distances: &[f64]) -> Vec3 {
        let x = x.as_dvec3();
        let mut y = self.linear * x + self.offset;
        for (w, &d) in self.weights.iter().zip(distances) {
            y += *w * self.kernel.eval(d);
        }
        y.as_vec3()
    }

    /// Evaluates at `x` with Euclidean distances.
    pub fn eval(&self, x: Vec3) -> Vec3 {
        // `eval_with`'s sum in the same order, without collecting the distances: cloning
        // evaluates G twice per table entry and interval.
        let xd = x.as_dvec3();
        let mut y = self.linear * xd + self.offset;
        for (w, c) in self.weights.iter().zip(&self.centers) {
            y += *w * self.kernel.eval(c.distance(xd));
        }
        y.as_vec3()
    }
}

/// Basis of the linear polynomial term: 1, x, y, z.
fn poly(p: DVec3, k: usize) -> f64 {
    match k {
        0 => 1.0,
        1 => p.x,
        2 => p.y,
        _ => p.z,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn points() -> Vec<Vec3> {
        (0..30)
            .map(|i| {
                let t = i as f32 * 0.61;
                Vec3::new(
                    t.sin() * 3.0,
                    (t * 1.7).cos() * 2.0,
                    (t * 0.37).sin() * 4.0 + i as f32 * 0.05,
                )
            })
            .collect()
    }

    #[test]
    fn every_kernel_reproduces_its_correspondences() {
        let c = points();
        let v: Vec<Vec3> = c
            .iter()
            .map(|p| Vec3::new(p.x * p.y, p.z.sin(), p.x + 0.3 * p.z * p.z))
            .collect();
        let euclid = |i: usize, j: usize| c[i].as_dvec3().distance(c[j].as_dvec3());
        for k in [
            Kernel::Wu { support: 6.0 },
            Kernel::Wendland { support: 6.0 },
            Kernel::Multiquadric { c: 1.0 },
            Kernel::Cubic,
        ] {
            let f = Rbf::fit(k, &c, &v, &euclid, 0.0).unwrap();
            for (p, want) in c.iter().zip(&v) {
                assert!(
                    f.eval(*p).distance(*want) < 1e-4,
                    "{k:?}: {} vs {want}",
                    f.eval(*p)
                );
            }
        }
    }

    #[test]
    fn affine_maps_are_reproduced_everywhere() {
        let c = points();
        let m = glam::Mat3::from_rotation_y(0.4) * 1.7;
        let t = Vec3::new(1.0, -2.0, 0.5);
        let v: Vec<Vec3> = c.iter().map(|p| m * *p + t).collect();
        let euclid = |i: usize, j: usize| c[i].as_dvec3().distance(c[j].as_dvec3());
        let f = Rbf::fit(Kernel::Wu { support: 5.0 }, &c, &v, &euclid, 0.0).unwrap();
        let q = Vec3::new(0.3, 0.2, -1.0);
        assert!(f.eval(q).distance(m * q + t) < 1e-4);
    }

    #[test]
    fn coincident_centers_are_singular() {
        let mut c = points();
        c[1] = c[0];
        let v = c.clone();
        let mut v2 = v.clone();
        v2[1] += Vec3::X;
        let euclid = |i: usize, j: usize| c[i].as_dvec3().distance(c[j].as_dvec3());
        assert_eq!(
            Rbf::fit(Kernel::Cubic, &c, &v2, &euclid, 0.0).unwrap_err(),
            RbfError::Singular
        );
        assert_eq!(
            Rbf::fit(Kernel::Cubic, &c[..3], &v[..3], &euclid, 0.0).unwrap_err(),
            RbfError::TooFew(3)
        );
    }
}
