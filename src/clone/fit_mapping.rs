//! Step 1: the mappings F: target → source with F(T_i) = S_i and G: source → target with
//! G(S_i) = T_i over the feature points both heads have — RBFs (Euclidean or surface
//! distance) or a B-spline free-form deformation — and their evaluation on and off the skin.

use super::bspline::BsplineFfd;
use super::clone_error::CloneError;
use super::feature_pairs::extent;
use super::options::{CloneOptions, Distance, Interpolator};
use super::rbf::{Kernel, Rbf, RbfError};
use crate::geometry::{FastMarching, umbrella_curvature};
use crate::head::{Head, SurfacePoint};
use glam::Vec3;

/// Distances from each pair's point to every vertex of a skin, by fast marching.
fn surface_distance_rows(
    head: &Head,
    skin: usize,
    points: &[SurfacePoint],
    cutoff: f32,
) -> Vec<Vec<f32>> {
    let mesh = &head.meshes[skin];
    let positions = mesh.head_positions();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    FastMarching::new(&positions, &mesh.triangles)
        .rows_from(mesh, &positions, points, cutoff, threads)
}

/// What [`row_distance`] returns when a corner of the point's triangle is unreachable.
const UNREACHABLE: f64 = 1e30;

/// Distance of a surface point to pair `i` from vertex rows, by barycentric interpolation.
fn row_distance(rows: &[Vec<f32>], i: usize, head: &Head, sp: &SurfacePoint) -> f64 {
    let tri = head.meshes[sp.mesh].triangles[sp.triangle as usize];
    let mut d = 0.0f64;
    for k in 0..3 {
        let v = rows[i][tri[k] as usize];
        if !v.is_finite() {
            return UNREACHABLE;
        }
        d += sp.barycentric[k] as f64 * v as f64;
    }
    d
}

fn kernel_for(options: &CloneOptions, extent: f32) -> Kernel {
    let support = (options.support * extent) as f64;
    match options.interpolator {
        Interpolator::Wu => Kernel::Wu { support },
        Interpolator::Wendland => Kernel::Wendland { support },
        // NOTE: c = 10 % of the extent, Hardy's usual choice of the order of the point spacing.
        Interpolator::Multiquadric => Kernel::Multiquadric {
            c: 0.1 * extent as f64,
        },
        // The B-spline does not use a kernel; fit_mapping branches before this matters.
        Interpolator::Cubic | Interpolator::Bspline => Kernel::Cubic,
    }
}

/// The distance that stands for "unreachable along the surface" under `kernel`: beyond the
/// support for compact kernels, so they vanish; `None` for global kernels.
fn far_distance(kernel: Kernel) -> Option<f64> {
    match kernel {
        Kernel::Wu { support } | Kernel::Wendland { support } => Some(2.0 * support),
        _ => None,
    }
}

/// An interpolant plus the metric it was fitted with.
pub(super) struct Mapping {
    fit: Fit,
    /// Surface-distance rows on the domain head's skin, one per center.
    rows: Option<Vec<Vec<f32>>>,
    /// The distance that stands for "unreachable along the surface" (another piece of the
    /// skin, or beyond the cutoff): beyond the support for compact kernels, so they vanish;
    /// `None` for global kernels (multiquadric, r³), which take the Euclidean distance there
    /// instead, a finite lower bound, rather than an infinity that turns their sums into NaN.
    far: Option<f64>,
}

enum Fit {
    Rbf(Rbf),
    Ffd(BsplineFfd),
}

impl Mapping {
    /// Evaluates at a point of the domain skin (`on`), optionally offset from it by `offset`.
    /// The paper leaves G at displaced points undefined, where surface distance does not
    /// exist. Here each distance field is continued off the surface to first order: along the
    /// surface by its gradient on `on`'s triangle (the field is linear there), across it as a
    /// height, `d(on + m) = √((d(on) + ∇d·m)² + (n·m)²)`. It equals the surface distance on
    /// the surface and, unlike `d(on) + |m|`, grows only as far as the motion leads away from
    /// a centre, so it adds no bias to motion of any direction.
    pub fn eval(&self, head: &Head, on: &SurfacePoint, offset: Vec3) -> Vec3 {
        let base = on.position(head);
        let x = base + offset;
        let rbf = match &self.fit {
            Fit::Ffd(ffd) => return ffd.eval(x),
            Fit::Rbf(rbf) => rbf,
        };
        let Some(rows) = &self.rows else {
            return rbf.eval(x);
        };
        let mesh = &head.meshes[on.mesh];
        let tri = mesh.triangles[on.triangle as usize];
        let p = tri.map(|v| {
            mesh.head_from_mesh
                .transform_point3(mesh.positions[v as usize])
        });
        let area2 = (p[1] - p[0]).cross(p[2] - p[0]);
        let normal = area2.normalize_or_zero();
        // ∇d = Σ_k d_k (n × e_k) / 2A, e_k the edge opposite corner k, counter-clockwise.
        let rot: [Vec3; 3] = std::array::from_fn(|k| {
            let e = p[(k + 2) % 3] - p[(k + 1) % 3];
            normal.cross(e) / area2.length().max(f32::MIN_POSITIVE)
        });
        let (m_t, m_n) = (offset - normal * normal.dot(offset), normal.dot(offset));
        let d: Vec<f64> = (0..rows.len())
            .map(|i| {
                let r = row_distance(rows, i, head, on);
                if r >= UNREACHABLE {
                    return self
                        .far
                        .unwrap_or_else(|| x.as_dvec3().distance(rbf.centers[i]));
                }
                let grad: Vec3 = (0..3).map(|k| rows[i][tri[k] as usize] * rot[k]).sum();
                let along = (r + grad.dot(m_t) as f64).max(0.0);
                (along * along + (m_n * m_n) as f64).sqrt()
            })
            .collect();
        rbf.eval_with(x, &d)
    }
}

/// Fits the mapping `which` from the points `from` of `domain`'s skin `skin` to `to`; with a
/// warning when a surface-distance fit needed a ridge.
pub(super) fn fit_mapping(
    which: &'static str,
    options: &CloneOptions,
    domain: &Head,
    skin: usize,
    from: &[SurfacePoint],
    to: &[Vec3],
) -> Result<(Mapping, Option<String>), CloneError> {
    let from_pos: Vec<Vec3> = from.iter().map(|sp| sp.position(domain)).collect();
    let extent = extent(&from_pos);
    if options.interpolator == Interpolator::Bspline {
        return fit_ffd(domain, skin, &from_pos, to, extent)
            .map(|m| (m, None))
            .map_err(|source| CloneError::Rbf { which, source });
    }
    let kernel = kernel_for(options, extent);
    let rows = match options.distance {
        Distance::Euclidean => None,
        Distance::Surface => {
            let cutoff = match kernel {
                Kernel::Wu { support } | Kernel::Wendland { support } => support as f32,
                _ => f32::INFINITY,
            };
            Some(surface_distance_rows(domain, skin, from, cutoff))
        }
    };
    let euclidean = |i: usize, j: usize| from_pos[i].as_dvec3().distance(from_pos[j].as_dvec3());
    let dist = |i: usize, j: usize| -> f64 {
        let Some(r) = &rows else {
            return euclidean(i, j);
        };
        // Symmetrised: edge paths from i to j and j to i differ by the seeds' offsets.
        let (a, b) = (
            row_distance(r, i, domain, &from[j]),
            row_distance(r, j, domain, &from[i]),
        );
        if a < UNREACHABLE && b < UNREACHABLE {
            0.5 * (a + b)
        } else {
            // Points on different pieces: as in `Mapping::eval`.
            far_distance(kernel).unwrap_or_else(|| euclidean(i, j))
        }
    };
    // Wu and Wendland are positive definite for Euclidean distance only; with surface distance
    // the kernel matrix can be indefinite, so a small ridge is tried before giving up.
    let ridges: &[f64] = if rows.is_some() {
        &[0.0, 1e-6, 1e-3]
    } else {
        &[0.0]
    };
    let mut last = RbfError::Singular;
    for &ridge in ridges {
        match Rbf::fit(kernel, &from_pos, to, &dist, ridge) {
            Ok(rbf) => {
                let warning = (ridge > 0.0).then(|| format!("{which}: the surface-distance kernel matrix needed a ridge of {ridge} × its mean entry"));
                let mapping = Mapping {
                    fit: Fit::Rbf(rbf),
                    rows,
                    far: far_distance(kernel),
                };
                return Ok((mapping, warning));
            }
            Err(e) => last = e,
        }
    }
    Err(CloneError::Rbf {
        which,
        source: last,
    })
}

/// The B-spline free-form deformation, weighted by the domain skin's curvature near each
/// control point.
fn fit_ffd(
    domain: &Head,
    skin: usize,
    from_pos: &[Vec3],
    to: &[Vec3],
    extent: f32,
) -> Result<Mapping, RbfError> {
    let positions = domain.meshes[skin].head_positions();
    let kappa = umbrella_curvature(&positions, &domain.meshes[skin].triangles);
    let reach = 0.2 * extent as f64;
    // Mean curvature of the domain's vertices within 20 % of the extent of a point.
    let near = |c: glam::DVec3| -> f64 {
        let (mut sum, mut n) = (0.0, 0usize);
        for (p, k) in positions.iter().zip(&kappa) {
            if p.as_dvec3().distance(c) < reach {
                sum += *k as f64;
                n += 1;
            }
        }
        if n == 0 { 0.0 } else { sum / n as f64 }
    };
    let ffd = BsplineFfd::fit(from_pos, to, &positions, &near)?;
    Ok(Mapping {
        fit: Fit::Ffd(ffd),
        rows: None,
        far: None,
    })
}

#[cfg(test)]
mod tests {
    use super::super::test_face::face;
    use super::*;

    /// F from the grid face onto the same face moved by `shift`, at every feature point.
    fn worst_at_points(options: &CloneOptions, shift: Vec3) -> f32 {
        let (head, fp) = face(&[]);
        let from: Vec<SurfacePoint> = fp.points.values().copied().collect();
        let to: Vec<Vec3> = from.iter().map(|sp| sp.position(&head) + shift).collect();
        let (f, warning) = fit_mapping("F", options, &head, 0, &from, &to).unwrap();
        assert!(warning.is_none());
        from.iter()
            .zip(&to)
            .map(|(sp, t)| f.eval(&head, sp, Vec3::ZERO).distance(*t))
            .fold(0.0, f32::max)
    }

    #[test]
    fn rbf_mappings_interpolate_the_feature_points() {
        for distance in [Distance::Euclidean, Distance::Surface] {
            let options = CloneOptions {
                distance,
                ..Default::default()
            };
            let worst = worst_at_points(&options, Vec3::new(0.5, -1.0, 2.0));
            assert!(worst < 1e-3, "{distance:?}: {worst}");
        }
    }

    #[test]
    fn surface_distance_continues_off_a_nearly_flat_skin_near_the_euclidean_one() {
        // On a shallow dome the surface distance is nearly the straight one, so the
        // continuation off the surface must stay near the Euclidean mapping there.
        let (head, fp) = face(&[]);
        let from: Vec<SurfacePoint> = fp.points.values().copied().collect();
        let to: Vec<Vec3> = from
            .iter()
            .map(|sp| {
                let p = sp.position(&head);
                // Not affine, so the RBF part, not just its linear term, carries the fit.
                p * Vec3::new(1.2, 0.9, 1.0) + Vec3::new(0.0, 0.0, 0.05 * p.x * p.y)
            })
            .collect();
        let fit = |distance| {
            let options = CloneOptions {
                distance,
                ..Default::default()
            };
            fit_mapping("F", &options, &head, 0, &from, &to).unwrap().0
        };
        let (e, s) = (fit(Distance::Euclidean), fit(Distance::Surface));
        let on = from[3];
        for offset in [
            Vec3::ZERO,
            Vec3::new(0.2, 0.1, 0.0),
            Vec3::new(0.0, 0.0, 0.3),
        ] {
            let (a, b) = (e.eval(&head, &on, offset), s.eval(&head, &on, offset));
            assert!(a.distance(b) < 0.1, "offset {offset}: {a} vs {b}");
        }
    }
}
