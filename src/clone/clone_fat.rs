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

impl Default for CloneOptions {
    fn default() -> Self {
        CloneOptions {
            interpolator: Interpolator::Wu,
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

/// Distance of a surface point to pair `i` from vertex rows, by barycentric interpolation.
fn row_distance(rows: &[Vec<f32>], i: usize, head: &Head, sp: &SurfacePoint) -> f64 {
    let tri = head.meshes[sp.mesh].triangles[sp.triangle as usize];
    let mut d = 0.0f64;
    for k in 0..3 {
        let v = rows[i][tri[k] as usize];
        // Beyond the cutoff the kernel is 0 anyway; a large finite value keeps the sum finite.
        d += sp.barycentric[k] as f64 * if v.is_finite() { v as f64 } else { 1e30 };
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
}

enum Fit {
    Rbf(Rbf),
    Ffd(BsplineFfd),
}

impl Mapping {
    /// Evaluates at a point of the domain skin (`on`), optionally offset from it by `offset`:
    /// off the surface, the surface distance is taken as the distance at `on` plus |offset|
    /// (the paper leaves G at displaced points undefined; this is continuous and exact on it).
    fn eval(&self, head: &Head, on: &SurfacePoint, offset: Vec3) -> Vec3 {
        let base = on.position(head);
        let x = base + offset;
        let rbf = match &self.fit {
            Fit::Ffd(ffd) => return ffd.eval(x),
            Fit::Rbf(rbf) => rbf,
        };
        match &self.rows {
            None => rbf.eval(x),
            Some(rows) => {
                let d: Vec<f64> = (0..rows.len())
                    .map(|i| row_distance(rows, i, head, on) + offset.length() as f64)
                    .collect();
                rbf.eval_with(x, &d)
            }
        }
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
                0.5 * (row_distance(r, i, domain, &from[j]) + row_distance(r, j, domain, &from[i]))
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
                return Ok(Mapping {
                    fit: Fit::Rbf(rbf),
                    rows,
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
    let mut report = CloneReport::default();
    let mut stage = Instant::now();
    let mut lap = |name: &'static str, report: &mut CloneReport| {
        report.stages.push((name, stage.elapsed()));
        stage = Instant::now();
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
    let s_lips = LipLine::of(&source.feature_points, &source.head);
    let t_lips = LipLine::of(tfp, target);
    let sided = match (&s_lips, &t_lips) {
        (Some(sl), Some(_)) => {
            let spos = smesh_skin.head_positions();
            let side_of = |t: &[u32; 3]| {
                sl.side((spos[t[0] as usize] + spos[t[1] as usize] + spos[t[2] as usize]) / 3.0)
            };
            let keep = |not: LipSide| -> Vec<u32> {
                (0..smesh_skin.triangles.len() as u32)
                    .filter(|&t| side_of(&smesh_skin.triangles[t as usize]) != not)
                    .collect()
            };
            Some((
                ClosestPoint::over(source.skin, smesh_skin, keep(LipSide::Lower)),
                ClosestPoint::over(source.skin, smesh_skin, keep(LipSide::Upper)),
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
    let tpos = tmesh.head_positions();
    let corresponding: Vec<SurfacePoint> = (0..tmesh.positions.len() as u32)
        .map(|v| match SurfacePoint::at_vertex(target_skin, tmesh, v) {
            Some(sp) => {
                let x = f.eval(target, &sp, Vec3::ZERO);
                let side = t_lips
                    .as_ref()
                    .map_or(LipSide::Neither, |l| l.side(tpos[v as usize]));
                let by_side = match (&sided, side) {
                    (Some((Some(upper), _)), LipSide::Upper) => Some(upper),
                    (Some((_, Some(lower))), LipSide::Lower) => Some(lower),
                    _ => None,
                };
                by_side.unwrap_or(&closest).query(x).map(|(c, _)| c)
            }
            None => None,
        })
        .map(|c| {
            c.unwrap_or(SurfacePoint {
                mesh: source.skin,
                triangle: 0,
                barycentric: [1.0, 0.0, 0.0],
            })
        })
        .collect();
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
    let used: Vec<bool> = (0..tmesh.positions.len())
        .map(|v| {
            carries[component[v] as usize]
                && SurfacePoint::at_vertex(target_skin, tmesh, v as u32).is_some()
        })
        .collect();
    lap("correspondence", &mut report);

    // Steps 4-6 per source table on the skin.
    let fapu_s = source.fat.fapu;
    let target_rest = tmesh.head_positions();
    let mut g_rest: Vec<Option<Vec3>> = vec![None; tmesh.positions.len()];
    let smesh = &source.head.meshes[source.skin];
    let mut meshes = Vec::new();
    for def in source.fat.meshes.iter().filter(|d| d.mesh == source.skin) {
        let (su, tu) = (fapu_s.for_fap(def.fap), fapu_t.for_fap(def.fap));
        // Sample amplitudes at the interval borders, so a piecewise table keeps its shape.
        let n = def.interval_count();
        let spans: Vec<(f32, f32)> = (0..n)
            .map(|k| {
                let lo = if k == 0 {
                    None
                } else {
                    Some(def.interval_borders[k - 1])
                };
                let hi = if k == n - 1 {
                    None
                } else {
                    Some(def.interval_borders[k])
                };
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
        for (v, sp) in corresponding.iter().enumerate() {
            if !used[v] {
                continue;
            }
            let tri = smesh.triangles[sp.triangle as usize];
            // Source displacements at the corresponding point, per interval (model units / FAPU).
            let mut d = vec![Vec3::ZERO; n];
            let mut moves = false;
            for (c, &corner) in tri.iter().enumerate() {
                if let Ok(i) = def.vertices.binary_search(&corner) {
                    for (k, dk) in def.displacements_of(i).iter().enumerate() {
                        d[k] += sp.barycentric[c] * *dk;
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
            let rest = match options.motion {
                Motion::Difference => {
                    *g_rest[v].get_or_insert_with(|| g.eval(&source.head, sp, Vec3::ZERO))
                }
                Motion::Literal => target_rest[v],
            };
            let mut row = Vec::with_capacity(n);
            for &(a, b) in &spans {
                let pa = if a == 0.0 {
                    rest
                } else {
                    g.eval(&source.head, sp, motion_at(a))
                };
                let pb = g.eval(&source.head, sp, motion_at(b));
                row.push((pb - pa) / ((b - a) * tu));
            }
            vertices.push(v as u32);
            displacements.extend(row);
        }
        if !vertices.is_empty() {
            meshes.push(FaceDefMesh {
                fap: def.fap,
                mesh: target_skin,
                interval_borders: def.interval_borders.clone(),
                vertices,
                displacements,
            });
        }
    }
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

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum LipSide {
    Upper,
    Lower,
    Neither,
}

/// The line where the lips meet, through the inner corners 2.5 and 2.4 and the midpoint of
/// 2.2 and 2.3, in the face frame (+x the face's left, +y up).
struct LipLine {
    right: Vec3,
    middle: Vec3,
    left: Vec3,
    /// Half-height of the band around the line that counts as lips (and mouth inside).
    band: f32,
}

impl LipLine {
    fn of(points: &FeaturePoints, head: &Head) -> Option<LipLine> {
        let at = |l: &str| points.position(l, head);
        let (right, left) = (at("2.5")?, at("2.4")?);
        let middle = (at("2.2")? + at("2.3")?) * 0.5;
        // NOTE: 40 % of the mouth width reaches past the outer lip contour (8.1, 8.2) on typical
        // faces, without reaching the nose or the chin.
        let band = 0.4 * (left.x - right.x);
        (band > 0.0).then_some(LipLine {
            right,
            middle,
            left,
            band,
        })
    }

    fn side(&self, p: Vec3) -> LipSide {
        if p.x <= self.right.x || p.x >= self.left.x {
            return LipSide::Neither;
        }
        let (a, b) = if p.x < self.middle.x {
            (self.right, self.middle)
        } else {
            (self.middle, self.left)
        };
        let t = ((p.x - a.x) / (b.x - a.x).max(f32::MIN_POSITIVE)).clamp(0.0, 1.0);
        let dy = p.y - (a.y + (b.y - a.y) * t);
        if dy.abs() > self.band {
            LipSide::Neither
        } else if dy >= 0.0 {
            LipSide::Upper
        } else {
            LipSide::Lower
        }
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
