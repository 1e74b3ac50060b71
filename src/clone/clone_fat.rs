//! Cloning a source head's FATs onto a target head: Vila Mani & Ostermann, "Cloning of MPEG-4
//! Face Models", the steps one function each.
//!
//! (1) fit F: target → source with F(T_i) = S_i and G: source → target with G(S_i) = T_i over
//! the feature points both heads have; (2) map each target skin vertex into source space with
//! F; (3) take the closest point on the source skin (barycentric, through parry3d's BVH);
//! (4) displace it by the source FATs for a FAP amplitude; (5) map back with G; (6) the
//! target's entry is that motion per FAP unit, in the target's own FAPU. The paper takes
//! G(displaced) − target vertex literally; since G(F(T)) ≠ T once the point was projected onto
//! the source surface, that carries a bias that swamps small motions, so the default is
//! G(displaced) − G(undisplaced) ([`Motion::Difference`]); both are available.

use super::bspline::BsplineFfd;
use super::fast_marching::FastMarching;
use super::rbf::{Kernel, Rbf, RbfError};
use super::slit_side::{Slit, SlitSide};
use crate::fat::{self, FaceDefMesh, Fat, interval_weight};
use crate::head::{ClosestPoint, FeaturePoints, Head, Label, SurfacePoint};
use crate::mpeg4::{Fapu, FapuError};
use crate::rig::Rig;
use glam::Vec3;
use std::time::{Duration, Instant};

/// How distances between points are measured for the RBFs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Distance {
    Euclidean,
    /// Along the skin (edge-path Dijkstra from each feature point), so upper and lower lip,
    /// upper and lower eyelid do not mix.
    Surface,
}

/// Which radial function.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolator {
    Wu,
    Wendland,
    Multiquadric,
    Cubic,
    /// Weighted cubic B-spline free-form deformation (see `bspline.rs`); always Euclidean.
    Bspline,
}

/// How the target's motion is read off G.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Motion {
    /// G(displaced) − G(undisplaced): unbiased.
    Difference,
    /// G(displaced) − target vertex: the paper's literal formula.
    Literal,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CloneOptions {
    pub interpolator: Interpolator,
    pub distance: Distance,
    /// Support radius of Wu and Wendland as a fraction of each head's feature-point extent
    /// (the diagonal of their bounding box); also the cutoff of surface distances.
    pub support: f32,
    pub motion: Motion,
}

/// The defaults are what `faplay bench clone` measured best: Wendland + Euclidean with support
/// 1.0 has the lowest mean of the six cases' median errors (7.5 %; Wu 7.9 %, r³ 8.0 %,
/// multiquadric 9.2 %, B-spline 17 %, every RBF worse with surface distance) with bleed under
/// 1 % on Song and ICT; supports 0.5 and 2.0 differ by < 0.2 points (README, Cloning).
impl Default for CloneOptions {
    fn default() -> Self {
        CloneOptions {
            interpolator: Interpolator::Wendland,
            distance: Distance::Euclidean,
            support: 1.0,
            motion: Motion::Difference,
        }
    }
}

/// What cloning did, stage by stage.
#[derive(Debug, Clone, Default)]
pub struct CloneReport {
    /// Feature points used as correspondences.
    pub pairs: Vec<Label>,
    /// Labels dropped, with the reason.
    pub dropped: Vec<String>,
    pub warnings: Vec<String>,
    /// (stage, time).
    pub stages: Vec<(&'static str, Duration)>,
}

#[derive(Debug, thiserror::Error)]
pub enum CloneError {
    #[error("the target head needs feature points {} to clone FATs (they define its FAPU); give them in its .fp.json", .0.join(", "))]
    MissingPoints(Vec<String>),
    #[error(
        "only {found} feature points are shared by source and target; cloning needs at least {needed} spread over the face (the RBFs need 4 not coplanar, the face's regions each need their own)"
    )]
    TooFewPairs { found: usize, needed: usize },
    #[error("feature point {label} looks misplaced on the target: {why}")]
    Misplaced { label: String, why: String },
    #[error("target FAPU: {0}")]
    Fapu(#[from] FapuError),
    #[error("fitting the {which} interpolant: {source}")]
    Rbf {
        which: &'static str,
        source: RbfError,
    },
    #[error("the {which} head's skin has no triangles")]
    NoSkin { which: &'static str },
}

/// Fewest shared feature points worth cloning from.
pub const MIN_PAIRS: usize = 12;

/// Points whose FAPU distances the target needs unless it declares its FAPU.
const FAPU_POINTS: [&str; 8] = ["3.1", "3.3", "3.5", "3.6", "9.15", "2.2", "8.3", "8.4"];

/// Left/right twins whose x order (face's left is +x) must hold on the target.
const MIRROR_PAIRS: [(&str, &str); 8] = [
    ("2.4", "2.5"),
    ("3.5", "3.6"),
    ("8.3", "8.4"),
    ("4.1", "4.2"),
    ("4.5", "4.6"),
    ("3.7", "3.12"),
    ("5.1", "5.2"),
    ("10.1", "10.2"),
];

/// One correspondence.
#[derive(Debug, Clone, Copy)]
struct Pair {
    label: Label,
    source: SurfacePoint,
    target: SurfacePoint,
    s: Vec3,
    t: Vec3,
}

/// Step 0: the feature points both heads have; coincident ones merged, ones coincident on one
/// head only dropped (reported), misplaced ones an error.
fn feature_pairs(
    source: &Rig,
    target: &Head,
    tfp: &FeaturePoints,
    report: &mut CloneReport,
) -> Result<Vec<Pair>, CloneError> {
    let sfp = &source.feature_points;
    let mut pairs: Vec<Pair> = Vec::new();
    for (label, &ssp) in &sfp.points {
        if ssp.mesh != source.skin {
            continue;
        }
        let Some(&tsp) = tfp.points.get(label) else {
            continue;
        };
        pairs.push(Pair {
            label: *label,
            source: ssp,
            target: tsp,
            s: ssp.position(&source.head),
            t: tsp.position(target),
        });
    }
    let extent = |pts: &mut dyn Iterator<Item = Vec3>| {
        let v: Vec<Vec3> = pts.collect();
        let lo = v.iter().fold(Vec3::splat(f32::MAX), |a, b| a.min(*b));
        let hi = v.iter().fold(Vec3::splat(f32::MIN), |a, b| a.max(*b));
        (hi - lo).length().max(f32::MIN_POSITIVE)
    };
    let (se, te) = (
        extent(&mut pairs.iter().map(|p| p.s)),
        extent(&mut pairs.iter().map(|p| p.t)),
    );
    // NOTE: 0.1 % of the feature-point extent: closer than any two distinct MPEG-4 points.
    let (s_eps, t_eps) = (1e-3 * se, 1e-3 * te);
    let mut kept: Vec<Pair> = Vec::new();
    for p in pairs {
        match kept
            .iter()
            .position(|q| q.s.distance(p.s) < s_eps || q.t.distance(p.t) < t_eps)
        {
            None => kept.push(p),
            Some(i) => {
                let q = kept[i];
                let (s_same, t_same) = (q.s.distance(p.s) < s_eps, q.t.distance(p.t) < t_eps);
                if !(s_same && t_same) {
                    let on = if s_same { "source" } else { "target" };
                    report.dropped.push(format!(
                        "{} coincides with {} on the {on} head only; {} dropped",
                        p.label, q.label, p.label
                    ));
                }
                // Coincident on both: the same correspondence twice, merged.
            }
        }
    }
    let at = |l: &str| kept.iter().find(|p| p.label.to_string() == l).map(|p| p.t);
    for (left, right) in MIRROR_PAIRS {
        if let (Some(l), Some(r)) = (at(left), at(right)) {
            if l.x <= r.x {
                return Err(CloneError::Misplaced {
                    label: format!("{left}/{right}"),
                    why: format!(
                        "the face's left point {left} (x = {:.3}) is not left (+x) of {right} (x = {:.3})",
                        l.x, r.x
                    ),
                });
            }
        }
    }
    Ok(kept)
}

/// Distances from each pair's point to every vertex of a skin (Surface), or `None` (Euclidean).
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

/// An interpolant plus the metric it was fitted with.
struct Mapping {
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
    fn eval(&self, head: &Head, on: &SurfacePoint, offset: Vec3) -> Vec3 {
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

fn fit_mapping(
    which: &'static str,
    options: &CloneOptions,
    domain: &Head,
    skin: usize,
    from: &[SurfacePoint],
    from_pos: &[Vec3],
    to_pos: &[Vec3],
    extent: f32,
    report: &mut CloneReport,
) -> Result<Mapping, CloneError> {
    let kernel = kernel_for(options, extent);
    if options.interpolator == Interpolator::Bspline {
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
        let ffd = BsplineFfd::fit(from_pos, to_pos, &positions, &near)
            .map_err(|source| CloneError::Rbf { which, source })?;
        return Ok(Mapping {
            fit: Fit::Ffd(ffd),
            rows: None,
            far: None,
        });
    }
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
    let dist = |i: usize, j: usize| -> f64 {
        match &rows {
            None => from_pos[i].as_dvec3().distance(from_pos[j].as_dvec3()),
            // Symmetrised: edge paths from i to j and j to i differ by the seeds' offsets.
            Some(r) => {
                let (a, b) = (
                    row_distance(r, i, domain, &from[j]),
                    row_distance(r, j, domain, &from[i]),
                );
                if a < UNREACHABLE && b < UNREACHABLE {
                    0.5 * (a + b)
                } else {
                    // Points on different pieces: as in `Mapping::eval`.
                    match kernel {
                        Kernel::Wu { support } | Kernel::Wendland { support } => 2.0 * support,
                        _ => from_pos[i].as_dvec3().distance(from_pos[j].as_dvec3()),
                    }
                }
            }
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
        match Rbf::fit(kernel, from_pos, to_pos, &dist, ridge) {
            Ok(rbf) => {
                if ridge > 0.0 {
                    report.warnings.push(format!("{which}: the surface-distance kernel matrix needed a ridge of {ridge} × its mean entry"));
                }
                let far = match kernel {
                    Kernel::Wu { support } | Kernel::Wendland { support } => Some(2.0 * support),
                    _ => None,
                };
                return Ok(Mapping {
                    fit: Fit::Rbf(rbf),
                    rows,
                    far,
                });
            }
            Err(e) => last = e,
        }
    }
    Err(CloneError::Rbf {
        which,
        source: last,
    })
}

/// Clones every source-skin FAT onto the target's skin, then adds the target's rigid parts
/// (eyeballs about their own centres, lower teeth with the chin, head rotation).
pub fn clone_fat(
    source: &Rig,
    target: &Head,
    tfp: &FeaturePoints,
    options: &CloneOptions,
) -> Result<(Fat, CloneReport), CloneError> {
    clone_fat_with_progress(source, target, tfp, options, &|_, _| {})
}

/// The stages [`clone_fat_with_progress`] reports, in order.
pub const CLONE_STAGES: [&str; 5] = [
    "feature points",
    "fit F and G",
    "correspondence",
    "displacements",
    "rigid parts",
];

/// [`clone_fat`], calling `progress(stage, done)` as each of [`CLONE_STAGES`] ends (for a
/// progress bar: correspondence dominates on dense heads).
pub fn clone_fat_with_progress(
    source: &Rig,
    target: &Head,
    tfp: &FeaturePoints,
    options: &CloneOptions,
    progress: &dyn Fn(&'static str, usize),
) -> Result<(Fat, CloneReport), CloneError> {
    let mut report = CloneReport::default();
    let mut stage = Instant::now();
    let mut lap = |name: &'static str, report: &mut CloneReport| {
        report.stages.push((name, stage.elapsed()));
        stage = Instant::now();
        progress(name, report.stages.len());
    };
    let target_skin = crate::rig::skin_mesh(tfp, target);
    if target.meshes[target_skin].triangles.is_empty() {
        return Err(CloneError::NoSkin { which: "target" });
    }
    if tfp.declared_fapu.is_none() {
        let missing = tfp.missing(&FAPU_POINTS);
        if !missing.is_empty() {
            return Err(CloneError::MissingPoints(
                missing.iter().map(|s| s.to_string()).collect(),
            ));
        }
    }
    let fapu_t: Fapu = tfp.fapu(target)?;
    let pairs = feature_pairs(source, target, tfp, &mut report)?;
    if pairs.len() < MIN_PAIRS {
        return Err(CloneError::TooFewPairs {
            found: pairs.len(),
            needed: MIN_PAIRS,
        });
    }
    let absent: Vec<String> = source
        .feature_points
        .points
        .keys()
        .filter(|l| !tfp.points.contains_key(l))
        .map(|l| l.to_string())
        .collect();
    if !absent.is_empty() {
        report.warnings.push(format!(
            "the target lacks feature points {} that the source has; their regions follow the nearest others",
            absent.join(" ")
        ));
    }
    report.pairs = pairs.iter().map(|p| p.label).collect();
    let (s_pts, t_pts): (Vec<Vec3>, Vec<Vec3>) = pairs.iter().map(|p| (p.s, p.t)).unzip();
    let extent = |v: &[Vec3]| {
        let lo = v.iter().fold(Vec3::splat(f32::MAX), |a, b| a.min(*b));
        let hi = v.iter().fold(Vec3::splat(f32::MIN), |a, b| a.max(*b));
        (hi - lo).length()
    };
    let (s_sp, t_sp): (Vec<SurfacePoint>, Vec<SurfacePoint>) =
        pairs.iter().map(|p| (p.source, p.target)).unzip();
    lap("feature points", &mut report);
    let f = fit_mapping(
        "F (target → source)",
        options,
        target,
        target_skin,
        &t_sp,
        &t_pts,
        &s_pts,
        extent(&t_pts),
        &mut report,
    )?;
    let g = fit_mapping(
        "G (source → target)",
        options,
        &source.head,
        source.skin,
        &s_sp,
        &s_pts,
        &t_pts,
        extent(&s_pts),
        &mut report,
    )?;
    lap("fit F and G", &mut report);

    // Steps 2-3: every target skin vertex → F → closest point on the source skin. Around the
    // mouth a vertex only looks on its own side of the lip line on the source (upper-lip
    // vertices on the upper lip): neither Euclidean nor surface distance keeps a closed mouth's
    // lips apart on its own (ICT's mouth socket joins their inner sides).
    let smesh_skin = &source.head.meshes[source.skin];
    let closest =
        ClosestPoint::new(source.skin, smesh_skin).ok_or(CloneError::NoSkin { which: "source" })?;
    // The face's own pieces of the source skin: a one-mesh source (ICT-FaceKit) also holds
    // eyeballs and teeth there, and upper-lid vertices must not project onto the eyeball.
    let s_component = connected_components(smesh_skin.positions.len(), &smesh_skin.triangles);
    let mut s_carries = vec![false; smesh_skin.positions.len()];
    for p in &pairs {
        if !["3.5", "3.6"].contains(&p.label.as_str()) {
            let v = smesh_skin.triangles[p.source.triangle as usize][0] as usize;
            s_carries[s_component[v] as usize] = true;
        }
    }
    let s_face: Vec<u32> = (0..smesh_skin.triangles.len() as u32)
        .filter(|&t| s_carries[s_component[smesh_skin.triangles[t as usize][0] as usize] as usize])
        .collect();
    let face_closest = ClosestPoint::over(source.skin, smesh_skin, s_face.clone())
        .ok_or(CloneError::NoSkin { which: "source" })?;
    let s_lips = Slit::lips(&source.feature_points, &source.head);
    let t_lips = Slit::lips(tfp, target);
    let t_sides = t_lips
        .as_ref()
        .map(|l| l.vertex_sides(tfp, target, target_skin));
    let sided = match (&s_lips, &t_lips) {
        (Some(sl), Some(_)) => {
            let s_sides = sl.vertex_sides(&source.feature_points, &source.head, source.skin);
            // A triangle belongs to a lip when a corner does and no corner is on the other:
            // triangles across the line serve both, so every vertex keeps its own triangles.
            let keep = |not: SlitSide| -> Vec<u32> {
                s_face
                    .iter()
                    .copied()
                    .filter(|&t| {
                        let s = smesh_skin.triangles[t as usize].map(|v| s_sides[v as usize]);
                        let own = if not == SlitSide::Lower {
                            SlitSide::Upper
                        } else {
                            SlitSide::Lower
                        };
                        !(s.contains(&not) && !s.contains(&own))
                    })
                    .collect()
            };
            Some((
                ClosestPoint::over(source.skin, smesh_skin, keep(SlitSide::Lower)),
                ClosestPoint::over(source.skin, smesh_skin, keep(SlitSide::Upper)),
            ))
        }
        _ => {
            report.warnings.push(
                "feature points 2.2-2.5 missing on one head: the lips are not kept apart".into(),
            );
            None
        }
    };
    let tmesh = &target.meshes[target_skin];

    // Only the connected pieces of the target skin that carry feature points take the face's
    // motion: in a one-mesh head (ICT-FaceKit) the eyeballs, teeth and gums are separate pieces
    // and must not take eyelid or lip motion. The pupils 3.5/3.6 do not count: eyeballs are
    // rigid parts.
    let component = connected_components(tmesh.positions.len(), &tmesh.triangles);
    let mut carries = vec![false; tmesh.positions.len()];
    for p in &pairs {
        if !["3.5", "3.6"].contains(&p.label.to_string().as_str()) {
            carries[component[tmesh.triangles[p.target.triangle as usize][0] as usize] as usize] =
                true;
        }
    }
    let at_vertex = SurfacePoint::at_vertices(target_skin, tmesh);
    let skin_points: Vec<Option<SurfacePoint>> = par_map(tmesh.positions.len(), |v| {
        let v = v as u32;
        {
            let sp = at_vertex[v as usize]?;
            if !carries[component[v as usize] as usize] {
                return None;
            }
            let x = f.eval(target, &sp, Vec3::ZERO);
            let side = t_sides
                .as_ref()
                .map_or(SlitSide::Neither, |s| s[v as usize]);
            let by_side = match (&sided, side) {
                (Some((Some(upper), _)), SlitSide::Upper) => Some(upper),
                (Some((_, Some(lower))), SlitSide::Lower) => Some(lower),
                _ => None,
            };
            by_side.unwrap_or(&face_closest).query(x).map(|(c, _)| c)
        }
    });
    let mut parts = vec![Correspondence {
        target_mesh: target_skin,
        anchors: skin_points
            .iter()
            .map(|c| {
                c.map(|c| Anchor {
                    point: c,
                    on_skin: c,
                    offset: Vec3::ZERO,
                })
            })
            .collect(),
    }];
    // Other meshes (eyelids, lashes, tongue, teeth) take the tables of the source mesh of the
    // same role: the same name, else the one F maps them onto.
    let t_closest =
        ClosestPoint::new(target_skin, tmesh).ok_or(CloneError::NoSkin { which: "target" })?;
    let f_of = |m: usize, v: usize| -> Option<Vec3> {
        let mesh = &target.meshes[m];
        let p = mesh.head_from_mesh.transform_point3(mesh.positions[v]);
        let (on, _) = t_closest.query(p)?;
        Some(f.eval(target, &on, p - on.position(target)))
    };
    let free: Vec<u32> = (0..tmesh.positions.len() as u32)
        .filter(|&v| !carries[component[v as usize] as usize])
        .collect();
    for piece in match_pieces(
        source,
        target,
        target_skin,
        &component,
        &free,
        &f_of,
        &mut report,
    ) {
        let smesh = &source.head.meshes[piece.source_mesh];
        let finder = match piece.source_triangles {
            Some(t) => ClosestPoint::over(piece.source_mesh, smesh, t),
            None => ClosestPoint::new(piece.source_mesh, smesh),
        };
        let Some(finder) = finder else {
            continue;
        };
        let part = match parts
            .iter()
            .position(|p| p.target_mesh == piece.target_mesh)
        {
            Some(i) => &mut parts[i],
            None => {
                parts.push(Correspondence {
                    target_mesh: piece.target_mesh,
                    anchors: vec![None; target.meshes[piece.target_mesh].positions.len()],
                });
                parts.last_mut().expect("just pushed")
            }
        };
        let found = par_map(piece.vertices.len(), |i| {
            f_of(piece.target_mesh, piece.vertices[i] as usize)
                .and_then(|x| finder.query(x))
                .and_then(|(point, _)| {
                    let p = point.position(&source.head);
                    // G's surface distances live on the skin; off it they grow by the offset
                    // from the nearest skin point (see `Mapping::eval`).
                    let (on_skin, _) = closest.query(p)?;
                    Some(Anchor {
                        point,
                        on_skin,
                        offset: p - on_skin.position(&source.head),
                    })
                })
        });
        for (&v, a) in piece.vertices.iter().zip(found) {
            part.anchors[v as usize] = a;
        }
    }
    lap("correspondence", &mut report);

    // Steps 4-6 per source table of each matched mesh.
    let mut meshes = Vec::new();
    for part in &parts {
        meshes.extend(clone_tables(part, source, target, &g, fapu_t, options));
    }
    let meshes = merge_tables(meshes);
    lap("displacements", &mut report);
    let mut out = Fat {
        fapu: fapu_t,
        meshes,
        transforms: Vec::new(),
    };
    let (_, w) = fat::add_rigid_parts(&mut out, target, tfp, target_skin);
    report.warnings.extend(w);
    lap("rigid parts", &mut report);
    Ok((out, report))
}

/// Where a target mesh's vertices read the source's motion.
struct Correspondence {
    target_mesh: usize,
    /// Per target vertex; `None` for vertices that take no motion. Anchors of one target mesh
    /// may lie on several source meshes (ICT's one mesh holds face, teeth and gums).
    anchors: Vec<Option<Anchor>>,
}

#[derive(Debug, Clone, Copy)]
struct Anchor {
    /// The corresponding point on the source mesh, whose tables it reads.
    point: SurfacePoint,
    /// The source skin point G's distances are measured from, and `point`'s offset from it
    /// (zero on the skin).
    on_skin: SurfacePoint,
    offset: Vec3,
}

/// A target piece and the source piece it takes its tables from.
struct PieceMatch {
    target_mesh: usize,
    /// Target vertices of the piece.
    vertices: Vec<u32>,
    source_mesh: usize,
    /// Triangles of the source piece; `None` for the whole mesh.
    source_triangles: Option<Vec<u32>>,
}

/// Pairs the target's other parts with the source parts whose tables they take, by role:
/// every target mesh other than the skin, and every connected piece of the skin without
/// feature points (`free`: eyeballs, teeth, gums, tongue in a one-mesh head such as
/// ICT-FaceKit; they match pieces of the source's skin mesh only). A mesh of the same name (any case) matches first; else the source piece
/// nearest to where F maps the target piece (mean distance of a sample of its vertices under
/// 2 % of the source's diagonal), unless that is the face itself. A match without tables, or
/// none, takes no table motion (rigid parts may still move it).
fn match_pieces(
    source: &Rig,
    target: &Head,
    target_skin: usize,
    skin_component: &[u32],
    free: &[u32],
    f_of: &dyn Fn(usize, usize) -> Option<Vec3>,
    report: &mut CloneReport,
) -> Vec<PieceMatch> {
    let has_tables = |m: usize, verts: Option<&[bool]>| {
        source.fat.meshes.iter().any(|d| {
            d.mesh == m
                && verts.is_none_or(|in_piece| d.vertices.iter().any(|&v| in_piece[v as usize]))
        })
    };
    if !(0..source.head.meshes.len()).any(|m| m != source.skin && has_tables(m, None))
        && free.is_empty()
    {
        return Vec::new();
    }
    // The source's pieces: every connected piece of every mesh.
    struct SourcePiece {
        mesh: usize,
        triangles: Vec<u32>,
        finder: ClosestPoint,
        tables: bool,
        face: bool,
    }
    let face_labels: Vec<SurfacePoint> = source
        .feature_points
        .points
        .iter()
        .filter(|(l, sp)| sp.mesh == source.skin && !["3.5", "3.6"].contains(&l.as_str()))
        .map(|(_, sp)| *sp)
        .collect();
    let mut pieces = Vec::new();
    for (m, mesh) in source.head.meshes.iter().enumerate() {
        let component = connected_components(mesh.positions.len(), &mesh.triangles);
        let mut by: std::collections::BTreeMap<u32, Vec<u32>> = Default::default();
        for (t, tri) in mesh.triangles.iter().enumerate() {
            by.entry(component[tri[0] as usize])
                .or_default()
                .push(t as u32);
        }
        for (c, triangles) in by {
            let in_piece: Vec<bool> = component.iter().map(|&x| x == c).collect();
            let face = m == source.skin
                && face_labels
                    .iter()
                    .any(|sp| component[mesh.triangles[sp.triangle as usize][0] as usize] == c);
            let tables = has_tables(m, Some(&in_piece));
            if let Some(finder) = ClosestPoint::over(m, mesh, triangles.clone()) {
                pieces.push(SourcePiece {
                    mesh: m,
                    triangles,
                    finder,
                    tables,
                    face,
                });
            }
        }
    }
    let limit = 0.02 * source.head.diagonal();
    let nearest =
        |tm: usize, vertices: &[u32], within: Option<usize>| -> Option<(&SourcePiece, f32)> {
            // NOTE: 64 vertices spread over the piece tell its place well enough and keep
            // matching cheap for dense meshes.
            let step = (vertices.len() / 64).max(1);
            let sample: Vec<Vec3> = vertices
                .iter()
                .step_by(step)
                .filter_map(|&v| f_of(tm, v as usize))
                .collect();
            if sample.is_empty() {
                return None;
            }
            pieces
                .iter()
                .filter(|p| within.is_none_or(|m| p.mesh == m))
                .map(|p| {
                    let d = sample
                        .iter()
                        .map(|&x| p.finder.query(x).map_or(f32::INFINITY, |(_, d)| d))
                        .sum::<f32>()
                        / sample.len() as f32;
                    (p, d)
                })
                .min_by(|a, b| a.1.total_cmp(&b.1))
        };
    let mut out = Vec::new();
    let mut take = |tm: usize,
                    vertices: Vec<u32>,
                    within: Option<usize>,
                    what: String,
                    out: &mut Vec<PieceMatch>| {
        if let Some((p, d)) = nearest(tm, &vertices, within) {
            if d < limit && !p.face && p.tables {
                report.warnings.push(format!(
                    "{what} takes the tables of a piece of source mesh {:?} (mean distance {d:.3} under F)",
                    source.head.meshes[p.mesh].name
                ));
                out.push(PieceMatch {
                    target_mesh: tm,
                    vertices,
                    source_mesh: p.mesh,
                    source_triangles: Some(p.triangles.clone()),
                });
            }
        }
    };
    for (tm, mesh) in target.meshes.iter().enumerate() {
        if tm == target_skin || mesh.triangles.is_empty() {
            continue;
        }
        let all: Vec<u32> = (0..mesh.positions.len() as u32).collect();
        // A source mesh without tables (upper teeth) matches too: it keeps its target still.
        let by_name = (0..source.head.meshes.len()).find(|&sm| {
            sm != source.skin && source.head.meshes[sm].name.eq_ignore_ascii_case(&mesh.name)
        });
        match by_name {
            Some(sm) if has_tables(sm, None) => out.push(PieceMatch {
                target_mesh: tm,
                vertices: all,
                source_mesh: sm,
                source_triangles: None,
            }),
            Some(_) => {}
            None => take(
                tm,
                all,
                None,
                format!("target mesh {:?}", mesh.name),
                &mut out,
            ),
        }
    }
    let mut by: std::collections::BTreeMap<u32, Vec<u32>> = Default::default();
    for &v in free {
        by.entry(skin_component[v as usize]).or_default().push(v);
    }
    for (_, vertices) in by {
        let n = vertices.len();
        // Pieces of the skin mesh match pieces of the source's skin mesh only: a head built
        // like the target (ICT onto ICT). Song's mouth interior lies nearer to ICT's teeth
        // than Song's teeth do and moves with the upper lip; it must not move them.
        take(
            target_skin,
            vertices,
            Some(source.skin),
            format!("a {n}-vertex piece of the target skin without feature points"),
            &mut out,
        );
    }
    out
}

/// One table per (FAP, mesh, interval borders): the parts of a target mesh cloned from
/// several source meshes are joined, vertices in increasing order (as lookups expect).
fn merge_tables(tables: Vec<FaceDefMesh>) -> Vec<FaceDefMesh> {
    let mut out: Vec<FaceDefMesh> = Vec::new();
    for t in tables {
        match out.iter_mut().find(|o| {
            o.fap == t.fap && o.mesh == t.mesh && o.interval_borders == t.interval_borders
        }) {
            None => out.push(t),
            Some(o) => {
                let n = o.interval_count();
                let mut rows: Vec<(u32, Vec<Vec3>)> = o
                    .vertices
                    .iter()
                    .enumerate()
                    .map(|(i, &v)| (v, o.displacements_of(i).to_vec()))
                    .chain(
                        t.vertices
                            .iter()
                            .enumerate()
                            .map(|(i, &v)| (v, t.displacements_of(i).to_vec())),
                    )
                    .collect();
                rows.sort_by_key(|r| r.0);
                rows.dedup_by_key(|r| r.0);
                o.vertices = rows.iter().map(|r| r.0).collect();
                o.displacements = rows.into_iter().flat_map(|r| r.1).collect();
                debug_assert_eq!(o.displacements.len(), o.vertices.len() * n);
            }
        }
    }
    out.sort_by_key(|t| (t.fap, t.mesh));
    out
}

/// Steps 4-6 for every source table its anchors lie on: displace each anchor's point by the
/// table at the interval borders, map back with G, and express the motion per target FAPU.
fn clone_tables(
    part: &Correspondence,
    source: &Rig,
    target: &Head,
    g: &Mapping,
    fapu_t: Fapu,
    options: &CloneOptions,
) -> Vec<FaceDefMesh> {
    let fapu_s = source.fat.fapu;
    let tmesh = &target.meshes[part.target_mesh];
    let target_rest = tmesh.head_positions();
    let mut g_rest: Vec<Option<Vec3>> = vec![None; tmesh.positions.len()];
    let mut meshes = Vec::new();
    // Which source meshes the anchors lie on, found once rather than per table.
    let mut anchored = vec![false; source.head.meshes.len()];
    for a in part.anchors.iter().flatten() {
        anchored[a.point.mesh] = true;
    }
    for def in &source.fat.meshes {
        if !anchored[def.mesh] {
            continue;
        }
        let smesh = &source.head.meshes[def.mesh];
        let (su, tu) = (fapu_s.for_fap(def.fap), fapu_t.for_fap(def.fap));
        // Sample amplitudes at the interval borders, so a piecewise table keeps its shape.
        let n = def.interval_count();
        let spans: Vec<(f32, f32)> = (0..n)
            .map(|k| {
                let lo = (k > 0).then(|| def.interval_borders[k - 1]);
                let hi = (k < n - 1).then(|| def.interval_borders[k]);
                match (lo, hi) {
                    (Some(a), Some(b)) => (a, b),
                    (None, Some(b)) => (b - 1024.0, b),
                    (Some(a), None) => (a, a + 1024.0),
                    (None, None) => (0.0, 1024.0),
                }
            })
            .collect();
        let mut vertices = Vec::new();
        let mut displacements = Vec::new();
        for (v, anchor) in part.anchors.iter().enumerate() {
            let Some(a) = anchor.filter(|a| a.point.mesh == def.mesh) else {
                continue;
            };
            let tri = smesh.triangles[a.point.triangle as usize];
            // Source displacements at the corresponding point, per interval (model units / FAPU).
            let mut d = vec![Vec3::ZERO; n];
            let mut moves = false;
            for (c, &corner) in tri.iter().enumerate() {
                if let Ok(i) = def.vertices.binary_search(&corner) {
                    for (k, dk) in def.displacements_of(i).iter().enumerate() {
                        d[k] += a.point.barycentric[c] * *dk;
                    }
                    moves = true;
                }
            }
            if !moves || d.iter().all(|x| *x == Vec3::ZERO) {
                continue;
            }
            let motion_at = |value: f32| -> Vec3 {
                d.iter()
                    .enumerate()
                    .map(|(k, dk)| interval_weight(&def.interval_borders, k, value) * su * *dk)
                    .sum()
            };
            let g_at = |motion: Vec3| g.eval(&source.head, &a.on_skin, a.offset + motion);
            let rest = match options.motion {
                Motion::Difference => *g_rest[v].get_or_insert_with(|| g_at(Vec3::ZERO)),
                Motion::Literal => target_rest[v],
            };
            let mut row = Vec::with_capacity(n);
            for &(lo, hi) in &spans {
                let pa = if lo == 0.0 { rest } else { g_at(motion_at(lo)) };
                let pb = g_at(motion_at(hi));
                row.push((pb - pa) / ((hi - lo) * tu));
            }
            // A non-finite row (a degenerate fit far from every feature point) is no motion.
            if row.iter().all(|r| r.is_finite()) {
                vertices.push(v as u32);
                displacements.extend(row);
            }
        }
        if !vertices.is_empty() {
            meshes.push(FaceDefMesh {
                fap: def.fap,
                mesh: part.target_mesh,
                interval_borders: def.interval_borders.clone(),
                vertices,
                displacements,
            });
        }
    }
    meshes
}

/// `(0..n).map(f).collect()` over the machine's cores: correspondence is one independent
/// BVH query and interpolant evaluation per vertex, the dominant cost on dense heads.
fn par_map<T: Send>(n: usize, f: impl Fn(usize) -> T + Sync) -> Vec<T> {
    let threads = std::thread::available_parallelism()
        .map_or(1, |t| t.get())
        .min(16);
    // NOTE: below a few thousand items threads cost more than they save.
    if threads < 2 || n < 4096 {
        return (0..n).map(f).collect();
    }
    let chunk = n.div_ceil(threads);
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let f = &f;
                scope.spawn(move || {
                    (t * chunk..((t + 1) * chunk).min(n))
                        .map(f)
                        .collect::<Vec<T>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().expect("a correspondence worker panicked"))
            .collect()
    })
}

/// Connected piece of each vertex (#V labels in 0..#V), joined through triangles.
fn connected_components(vertices: usize, triangles: &[[u32; 3]]) -> Vec<u32> {
    fn find(parent: &mut [u32], mut v: u32) -> u32 {
        while parent[v as usize] != v {
            parent[v as usize] = parent[parent[v as usize] as usize];
            v = parent[v as usize];
        }
        v
    }
    let mut parent: Vec<u32> = (0..vertices as u32).collect();
    for t in triangles {
        for k in 1..3 {
            let (a, b) = (find(&mut parent, t[0]), find(&mut parent, t[k]));
            if a != b {
                parent[a.max(b) as usize] = a.min(b);
            }
        }
    }
    (0..vertices as u32).map(|v| find(&mut parent, v)).collect()
}

impl Slit {
    /// The side of every vertex of mesh `m` (#V). Inside the band, the lip whose inner
    /// midpoint (2.2 upper, 2.3 lower) is clearly nearer along the surface: Vila Mani & Ostermann's
    /// reason for surface distance — paths do not cross the mouth's slit, while a straight
    /// line through the lips misjudges vertices at the contact. Where neither point is
    /// reachable (a closed mesh piece without them), the side of the line.
    fn vertex_sides(&self, points: &FeaturePoints, head: &Head, m: usize) -> Vec<SlitSide> {
        let mesh = &head.meshes[m];
        let positions = mesh.head_positions();
        let geometric: Vec<SlitSide> = positions.iter().map(|&p| self.side(p)).collect();
        let at = |l: &str| {
            Label::parse(l)
                .and_then(|l| points.points.get(&l))
                .filter(|sp| sp.mesh == m)
        };
        let (Some(upper), Some(lower)) = (at("2.2"), at("2.3")) else {
            return geometric;
        };
        let graph = FastMarching::new(&positions, &mesh.triangles);
        // NOTE: 4 bands reach every vertex of the band from the lips' midpoints on any
        // plausible mouth, while keeping the searches local.
        let cutoff = 4.0 * self.band;
        let du = graph.distances_from(mesh, &positions, upper, cutoff);
        let dl = graph.distances_from(mesh, &positions, lower, cutoff);
        geometric
            .iter()
            .enumerate()
            .map(|(v, &g)| match g {
                SlitSide::Neither => SlitSide::Neither,
                // NOTE: only a 2:1 decision counts. Where a mouth socket joins the lips'
                // inner sides (ICT-FaceKit) paths from 2.2 reach the lower lip nearly as fast
                // as from 2.3.
                _ if du[v] * 2.0 < dl[v] => SlitSide::Upper,
                _ if dl[v] * 2.0 < du[v] => SlitSide::Lower,
                _ => g,
            })
            .collect()
    }
}

/// Umbrella-operator curvature per vertex: |v − mean of its neighbours| / mean edge², a
/// discrete mean-curvature magnitude (Desbrun et al. 1999, uniform weights).
fn umbrella_curvature(positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec<f32> {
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
