//! `faplay bench clone`: how faithfully cloning reproduces known motion (ground truth), and how
//! fast it is, per interpolator × distance.
//!
//! A case names its source (a head with FATs), its target and its truth: the displacement the
//! target should show for each FAP at a stated value (head frame, model units, #meshes × #V).
//! The cloned FAT is posed by the CPU evaluator at the same value and compared vertex by vertex.

use super::ict_identity_case::{IctIdentity, SplitMix, ict_identity, read_landmark_vertices};
use super::warp_head::{Warp, WarpKind, warp_head};
use faplay::clone::{
    CloneError, CloneOptions, Distance, Interpolator, Motion, Slit, SlitSide as Side, clone_fat,
};
use faplay::fat::{FapValues, Fat, pose_once};
use faplay::head::{FeaturePoints, Head};
use faplay::mpeg4::NUM_FAPS;
use faplay::rig::Rig;
use glam::Vec3;
use std::fmt;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The true displacement of one FAP at `value` (FAP units).
#[derive(Debug, Clone)]
pub struct Truth {
    pub fap: u8,
    pub value: f32,
    /// #meshes × #V of the target, head frame, model units.
    pub displacement: Vec<Vec<Vec3>>,
}

/// One ground-truth benchmark case.
pub struct FidelityCase {
    pub name: String,
    pub source_name: String,
    pub target_name: String,
    pub truth_name: String,
    pub source: Rig,
    pub target: Head,
    pub target_points: FeaturePoints,
    pub truths: Vec<Truth>,
    /// Linear models (Surrey, ICT): an expression adds the same displacement to every
    /// identity while cloning scales it with the target's proportions, so errors are taken
    /// after the best single scale per FAP (reported).
    pub best_scale: bool,
}

/// The source's FAPs with tables on its skin, in FAP order.
pub fn skin_faps(rig: &Rig) -> Vec<u8> {
    let mut f: Vec<u8> = rig
        .fat
        .meshes
        .iter()
        .filter(|d| d.mesh == rig.skin && d.fap > 2)
        .map(|d| d.fap)
        .collect();
    f.sort_unstable();
    f.dedup();
    f
}

/// Source displacement of every vertex for one FAP at `value` (#meshes × #V, head frame).
pub fn source_motion(rig: &Rig, fap: u8, value: f32) -> Vec<Vec<Vec3>> {
    faplay::fat::displacement(&rig.head, &rig.fat, &faplay::fat::one_fap(fap, value))
}

/// The value at which the source's most-moved vertex moves `fraction` of its head's diagonal:
/// a strong but plausible expression for every FAP alike.
pub fn value_moving(rig: &Rig, fap: u8, fraction: f32) -> f32 {
    faplay::fat::value_moving(&rig.head, &rig.fat, fap, fraction)
}

/// Case (a): the source re-triangulated and warped; truth = the warp of the displaced source,
/// interpolated at the new vertices. Every FAP the source has on its skin, at the value that
/// moves it 3 % of the head's diagonal.
pub fn warped_case(
    name: &str,
    source_name: &str,
    target_base: &str,
    source: Rig,
    kind: WarpKind,
    faps: &[u8],
    value_of: &dyn Fn(&Rig, u8) -> f32,
    best_scale: bool,
) -> FidelityCase {
    let warp = Warp::for_head(kind, &source.head);
    let warped = warp_head(&source.head, &source.feature_points, &warp);
    let rest: Vec<Vec<Vec3>> = source
        .head
        .meshes
        .iter()
        .map(|m| m.head_positions())
        .collect();
    let truths = faps
        .iter()
        .map(|&fap| {
            let value = value_of(&source, fap);
            let motion = source_motion(&source, fap, value);
            let displacement = warped
                .origins
                .iter()
                .enumerate()
                .map(|(m, origins)| {
                    origins
                        .iter()
                        .map(|o| {
                            let q = o.locate(&rest[m]);
                            warp.apply(q + o.locate(&motion[m])) - warp.apply(q)
                        })
                        .collect()
                })
                .collect();
            Truth {
                fap,
                value,
                displacement,
            }
        })
        .collect();
    FidelityCase {
        name: name.into(),
        source_name: source_name.into(),
        target_name: format!(
            "{target_base} re-triangulated (1→4, no vertex kept), {}",
            kind.name()
        ),
        truth_name: "the warp of the displaced source at the new vertices".into(),
        source,
        target: warped.head,
        target_points: warped.feature_points,
        truths,
        best_scale,
    }
}

/// The scores of one FAP.
#[derive(Debug, Clone, PartialEq)]
pub struct FapScore {
    pub fap: u8,
    /// Σ|error| / Σ|true displacement| over all target vertices.
    pub relative: f32,
    /// Mean |error| over the vertices that move (truth or clone), % of the target's diagonal.
    pub mean_pct: f32,
    /// Largest |error|, % of the target's diagonal.
    pub max_pct: f32,
    /// Error on the side of the lip line or eyelid slit that should stay still, as a share of
    /// the true motion of the side that moves; `None` when the FAP moves both sides.
    pub bleed: Option<f32>,
    /// The applied scale (cases with [`FidelityCase::best_scale`]).
    pub scale: Option<f32>,
    /// Where the largest error is: the nearest feature point and the vertex's depth from it
    /// (% of the diagonal, + in front).
    pub worst_at: String,
    /// That vertex's index in the target's skin mesh, if it is on the skin.
    pub worst_skin_vertex: Option<usize>,
}

/// One interpolator × distance on one case.
#[derive(Debug, Clone)]
pub struct ComboScore {
    pub interpolator: Interpolator,
    pub distance: Distance,
    /// The correspondence came from fitting the source face onto the target.
    pub fit_surface: bool,
    pub motion: Motion,
    pub faps: Vec<FapScore>,
    pub seconds: f64,
    /// Cloning failed: why.
    pub failed: Option<String>,
}

impl ComboScore {
    pub fn median_relative(&self) -> f32 {
        let mut r: Vec<f32> = self.faps.iter().map(|f| f.relative).collect();
        r.sort_by(f32::total_cmp);
        if r.is_empty() {
            return f32::NAN;
        }
        let n = r.len();
        if n % 2 == 1 {
            r[n / 2]
        } else {
            0.5 * (r[n / 2 - 1] + r[n / 2])
        }
    }
    pub fn mean_pct(&self) -> f32 {
        self.faps.iter().map(|f| f.mean_pct).sum::<f32>() / self.faps.len().max(1) as f32
    }
    pub fn max_pct(&self) -> f32 {
        self.faps.iter().map(|f| f.max_pct).fold(0.0, f32::max)
    }
    pub fn max_bleed(&self) -> Option<(u8, f32)> {
        self.faps
            .iter()
            .filter_map(|f| f.bleed.map(|b| (f.fap, b)))
            .max_by(|a, b| a.1.total_cmp(&b.1))
    }
    /// Meets the goal of issue 15: median relative error < 3 %, no vertex off by more than
    /// 2 % of the diagonal, bleed < 1 %.
    pub fn meets_goal(&self) -> bool {
        self.failed.is_none()
            && self.median_relative() < 0.03
            && self.max_pct() <= 2.0
            && self.max_bleed().is_none_or(|(_, b)| b < 0.01)
    }
}

/// Every combination the benchmark compares: the four RBFs with both distances, then the
/// B-spline (a lattice in space: Euclidean only), all with the paper's correspondence (F,
/// then closest point); then the correspondence from fitting the source face onto the target
/// with the Euclidean Wendland, r³ and B-spline (F then matters only off the face). All carry
/// the motion over per FAPU (the default); the Euclidean Wendland and B-spline with F also
/// through G (`Motion::Difference`, the paper's step 5), the truth of a warped head.
pub fn combinations() -> Vec<(Interpolator, Distance, bool, Motion)> {
    let mut v = Vec::new();
    let t = Motion::Transported;
    for i in [
        Interpolator::Wu,
        Interpolator::Wendland,
        Interpolator::Multiquadric,
        Interpolator::Cubic,
    ] {
        v.push((i, Distance::Euclidean, false, t));
        v.push((i, Distance::Surface, false, t));
    }
    v.push((Interpolator::Bspline, Distance::Euclidean, false, t));
    for i in [
        Interpolator::Wendland,
        Interpolator::Cubic,
        Interpolator::Bspline,
    ] {
        v.push((i, Distance::Euclidean, true, t));
    }
    for i in [Interpolator::Wendland, Interpolator::Bspline] {
        v.push((i, Distance::Euclidean, false, Motion::Difference));
    }
    v
}

/// Clones `case` with `options` and scores every FAP.
pub fn score_case(case: &FidelityCase, options: &CloneOptions) -> ComboScore {
    score_clone_with(case, &case.target_points, options)
}

/// Clones onto the case's target from `clone_points` (e.g. placed automatically), and scores
/// against the truth with the case's own target points, which say where the skin and the
/// slits are: the truth's frame, whatever points the clone was given.
pub fn score_clone_with(
    case: &FidelityCase,
    clone_points: &FeaturePoints,
    options: &CloneOptions,
) -> ComboScore {
    let start = Instant::now();
    let cloned = clone_fat(
        &case.source.clone_source(),
        &case.target,
        clone_points,
        options,
        &faplay::progress::no_progress,
    );
    let seconds = start.elapsed().as_secs_f64();
    let mut score = ComboScore {
        interpolator: options.interpolator,
        distance: options.distance,
        fit_surface: options.fit_surface,
        motion: options.motion,
        faps: Vec::new(),
        seconds,
        failed: None,
    };
    match cloned {
        Ok((fat, _)) => score.faps = score_fat(case, &fat),
        Err(e) => score.failed = Some(e.to_string()),
    }
    score
}

fn score_fat(case: &FidelityCase, fat: &Fat) -> Vec<FapScore> {
    let head = &case.target;
    let diagonal = head.diagonal().max(f32::MIN_POSITIVE);
    let rest: Vec<Vec<Vec3>> = head.meshes.iter().map(|m| m.head_positions()).collect();
    let skin = case.target_points.skin_mesh(head);
    let sides: Vec<Vec<Side>> = slits(&case.target_points, head)
        .iter()
        .map(|s| rest[skin].iter().map(|&p| front_side(s, p)).collect())
        .collect();
    case.truths
        .iter()
        .map(|truth| {
            let mut values: FapValues = [0.0; faplay::mpeg4::NUM_CHANNELS];
            values[truth.fap as usize - 1] = truth.value;
            let posed = pose_once(head, fat, &values);
            let cloned: Vec<Vec<Vec3>> = posed
                .iter()
                .zip(&rest)
                .map(|(p, r)| p.iter().zip(r).map(|(a, b)| *a - *b).collect())
                .collect();
            let pairs = || {
                cloned
                    .iter()
                    .flatten()
                    .zip(truth.displacement.iter().flatten())
            };
            let scale = case.best_scale.then(|| {
                let (ct, cc) = pairs().fold((0.0f64, 0.0f64), |(ct, cc), (c, t)| {
                    (ct + c.dot(*t) as f64, cc + c.dot(*c) as f64)
                });
                if cc > 0.0 { (ct / cc) as f32 } else { 1.0 }
            });
            let s = scale.unwrap_or(1.0);
            let moving = 1e-4 * diagonal;
            let (mut err, mut true_sum, mut moved_err, mut moved, mut max) =
                (0.0f64, 0.0f64, 0.0f64, 0usize, 0.0f32);
            let mut worst = 0;
            for (i, (c, t)) in pairs().enumerate() {
                let e = (s * *c - *t).length();
                err += e as f64;
                true_sum += t.length() as f64;
                if t.length() > moving || (s * *c).length() > moving {
                    moved_err += e as f64;
                    moved += 1;
                }
                if e > max {
                    (max, worst) = (e, i);
                }
            }
            let skin_start: usize = rest[..skin].iter().map(Vec::len).sum();
            let worst_skin_vertex = (skin_start..skin_start + rest[skin].len())
                .contains(&worst)
                .then(|| worst - skin_start);
            let worst_at = rest
                .iter()
                .flatten()
                .nth(worst)
                .map_or(String::new(), |&p| {
                    near_point(&case.target_points, head, p, diagonal)
                });
            let bleed = sides
                .iter()
                .filter_map(|side| bleed_of(side, &cloned[skin], &truth.displacement[skin], s))
                .fold(None, |a: Option<f32>, b| Some(a.map_or(b, |a| a.max(b))));
            FapScore {
                fap: truth.fap,
                relative: if true_sum > 0.0 {
                    (err / true_sum) as f32
                } else {
                    0.0
                },
                mean_pct: 100.0 * (moved_err / moved.max(1) as f64) as f32 / diagonal,
                max_pct: 100.0 * max / diagonal,
                bleed,
                scale,
                worst_at,
                worst_skin_vertex,
            }
        })
        .collect()
}

/// "2.3, 1.2 behind": the feature point nearest `p` and `p`'s depth from it, % of `diagonal`.
fn near_point(points: &FeaturePoints, head: &Head, p: Vec3, diagonal: f32) -> String {
    points
        .points
        .iter()
        .map(|(l, sp)| (l, sp.position(head)))
        .min_by(|a, b| a.1.distance(p).total_cmp(&b.1.distance(p)))
        .map_or(String::new(), |(l, q)| {
            let dz = 100.0 * (p.z - q.z) / diagonal;
            let d = 100.0 * p.distance(q) / diagonal;
            format!(
                "{l}: {d:.1} away, {:.1} {}",
                dz.abs(),
                if dz < 0.0 { "behind" } else { "in front" }
            )
        })
}

/// Error on the still side of one slit over the true motion of the moving side, for a FAP
/// whose true motion is one-sided (one side moves at least 4× the other).
fn bleed_of(side: &[Side], cloned: &[Vec3], truth: &[Vec3], scale: f32) -> Option<f32> {
    let (still, moving) = faplay::clone::still_side(side, truth)?;
    let wrong: f64 = side
        .iter()
        .zip(cloned.iter().zip(truth))
        .filter(|(s, _)| **s == still)
        .map(|(_, (c, t))| (scale * *c - *t).length() as f64)
        .sum();
    Some((wrong / moving) as f32)
}

/// The lips (corners 2.5/2.4, centre 2.2/2.3) and each eye (corners 3.11/3.7 and 3.12/3.8,
/// lids 3.1/3.3 and 3.2/3.4), those the head has points for.
fn slits(points: &FeaturePoints, head: &Head) -> Vec<Slit> {
    [
        (["2.5", "2.4"], ["2.2", "2.3"]),
        (["3.11", "3.7"], ["3.1", "3.3"]),
        (["3.12", "3.8"], ["3.2", "3.4"]),
    ]
    .into_iter()
    .filter_map(|(corners, centres)| Slit::through(points, head, corners, centres))
    .collect()
}

/// [`Slit::side`], but only in front of the slit: the back of the head lies inside the band's
/// x and y range too.
fn front_side(slit: &Slit, p: Vec3) -> Side {
    if p.z < slit.middle.z - 2.0 * slit.band {
        Side::Neither
    } else {
        slit.side(p)
    }
}

/// One case's results.
pub struct CaseReport {
    pub name: String,
    pub source_name: String,
    pub target_name: String,
    pub truth_name: String,
    pub target_vertices: usize,
    pub combos: Vec<ComboScore>,
    /// Per-FAP rows of this combination are printed.
    pub detail: (Interpolator, Distance, bool, Motion),
    /// Where that combination's correspondence lands, on a case whose source and target
    /// share a topology; the error when it could not be computed.
    pub landing: Option<Result<Landing, String>>,
}

/// How far the correspondence lands from the truth, on a source and target of one topology:
/// per target skin vertex, the distance from the source point it reads
/// ([`faplay::clone::skin_correspondence`]) to the source's vertex of the same index, % of
/// the source's diagonal. It measures F and the closest-point step alone, before any table is
/// read: what of a case's error the correspondence explains.
#[derive(Debug, Clone)]
pub struct Landing {
    /// Per target skin vertex; `None` where it reads no motion or reads another source mesh.
    pub per_vertex: Vec<Option<f32>>,
}

impl Landing {
    /// The measured distances, ascending.
    fn sorted(&self) -> Vec<f32> {
        let mut d: Vec<f32> = self.per_vertex.iter().flatten().copied().collect();
        d.sort_by(f32::total_cmp);
        d
    }

    /// The `q` quantile (0 ≤ q ≤ 1) of the distances, % of the source's diagonal.
    pub fn quantile(&self, q: f32) -> f32 {
        let d = self.sorted();
        d.get(((d.len().max(1) - 1) as f32 * q).round() as usize)
            .copied()
            .unwrap_or(0.0)
    }

    /// The share of measured vertices that land more than `pct` % of the diagonal off.
    pub fn share_beyond(&self, pct: f32) -> f32 {
        let d = self.sorted();
        d.iter().filter(|&&x| x > pct).count() as f32 / d.len().max(1) as f32
    }
}

/// [`Landing`] for `case` cloned with `options`; `None` when its source and target skins do
/// not share their triangles (no vertex-to-vertex truth).
pub fn landing(case: &FidelityCase, options: &CloneOptions) -> Option<Result<Landing, String>> {
    let source = &case.source;
    let (s_skin, t_skin) = (
        source.feature_points.skin_mesh(&source.head),
        case.target_points.skin_mesh(&case.target),
    );
    let (s_mesh, t_mesh) = (&source.head.meshes[s_skin], &case.target.meshes[t_skin]);
    if s_mesh.triangles != t_mesh.triangles || s_mesh.positions.len() != t_mesh.positions.len() {
        return None;
    }
    let points = match faplay::clone::skin_correspondence(
        &source.clone_source(),
        &case.target,
        &case.target_points,
        options,
    ) {
        Ok(p) => p,
        Err(e) => return Some(Err(e.to_string())),
    };
    let truth = s_mesh.head_positions();
    let diagonal = source.head.diagonal().max(f32::MIN_POSITIVE);
    let per_vertex = points
        .iter()
        .zip(&truth)
        .map(|(p, t)| {
            p.filter(|p| p.mesh == s_skin)
                .map(|p| 100.0 * p.position(&source.head).distance(*t) / diagonal)
        })
        .collect();
    Some(Ok(Landing { per_vertex }))
}

/// Runs every combination on a case.
pub fn run_case(case: &FidelityCase, support: f32, detail: CloneOptions) -> CaseReport {
    let combos = combinations()
        .into_iter()
        .map(|(interpolator, distance, fit_surface, motion)| {
            score_case(
                case,
                &CloneOptions {
                    interpolator,
                    distance,
                    support,
                    fit_surface,
                    motion,
                    ..detail
                },
            )
        })
        .collect();
    let landing = landing(case, &CloneOptions { support, ..detail });
    CaseReport {
        landing,
        name: case.name.clone(),
        source_name: case.source_name.clone(),
        target_name: case.target_name.clone(),
        truth_name: case.truth_name.clone(),
        target_vertices: case.target.vertex_count(),
        combos,
        detail: (
            detail.interpolator,
            detail.distance,
            detail.fit_surface,
            detail.motion,
        ),
    }
}

fn interp_name(i: Interpolator) -> &'static str {
    match i {
        Interpolator::Wu => "wu",
        Interpolator::Wendland => "wendland",
        Interpolator::Multiquadric => "multiquadric",
        Interpolator::Cubic => "cubic",
        Interpolator::Bspline => "bspline",
    }
}

fn correspondence_name(fit_surface: bool) -> &'static str {
    match fit_surface {
        true => "fit",
        false => "F",
    }
}

fn motion_name(m: Motion) -> &'static str {
    match m {
        Motion::Transported => "per FAPU",
        Motion::Difference => "through G",
        Motion::Literal => "through G, literal",
    }
}

fn distance_name(d: Distance) -> &'static str {
    match d {
        Distance::Euclidean => "euclidean",
        Distance::Surface => "surface",
    }
}

impl CaseReport {
    /// The detailed combination's name, less its motion (which the landing does not use).
    fn detail_name(&self) -> String {
        let (interpolator, distance, fit_surface, _) = self.detail;
        format!(
            "{} + {} + {}",
            interp_name(interpolator),
            distance_name(distance),
            correspondence_name(fit_surface)
        )
    }
}

impl fmt::Display for CaseReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "### {}", self.name)?;
        writeln!(f, "source: {}", self.source_name)?;
        writeln!(
            f,
            "target: {} ({} vertices)",
            self.target_name, self.target_vertices
        )?;
        writeln!(f, "truth:  {}", self.truth_name)?;
        match &self.landing {
            Some(Ok(l)) => writeln!(
                f,
                "landing (one topology: where F and the closest point put each target skin vertex on the source, from the source's own vertex, % of its diagonal; {}): median {:.2}, p90 {:.2}, p99 {:.2}, max {:.2}; {:.1} % of vertices beyond 1",
                self.detail_name(),
                l.quantile(0.5),
                l.quantile(0.9),
                l.quantile(0.99),
                l.quantile(1.0),
                100.0 * l.share_beyond(1.0)
            )?,
            Some(Err(e)) => writeln!(f, "landing: failed: {e}")?,
            None => {}
        }
        super::bench_tears::table_head(
            f,
            "| interpolator | distance | correspondence | motion | median rel. error | mean error (% diag) | max error (% diag) | worst bleed | clone time | goal |",
            "|---|---|---|---|---:|---:|---:|---:|---:|---|",
        )?;
        for c in &self.combos {
            if let Some(why) = &c.failed {
                writeln!(
                    f,
                    "| {} | {} | {} | {} | failed: {why} | | | | {:.2} s | no |",
                    interp_name(c.interpolator),
                    distance_name(c.distance),
                    correspondence_name(c.fit_surface),
                    motion_name(c.motion),
                    c.seconds
                )?;
                continue;
            }
            let bleed = c.max_bleed().map_or("—".to_string(), |(fap, b)| {
                format!("{:.2} % (FAP {fap})", 100.0 * b)
            });
            writeln!(
                f,
                "| {} | {} | {} | {} | {:.1} % | {:.3} | {:.2} | {bleed} | {:.2} s | {} |",
                interp_name(c.interpolator),
                distance_name(c.distance),
                correspondence_name(c.fit_surface),
                motion_name(c.motion),
                100.0 * c.median_relative(),
                c.mean_pct(),
                c.max_pct(),
                c.seconds,
                if c.meets_goal() { "yes" } else { "no" }
            )?;
        }
        if let Some(c) = self.combos.iter().find(|c| {
            (c.interpolator, c.distance, c.fit_surface, c.motion) == self.detail
                && c.failed.is_none()
        }) {
            writeln!(f)?;
            writeln!(
                f,
                "Per FAP, {} + {} + {}, motion {}:",
                interp_name(c.interpolator),
                distance_name(c.distance),
                correspondence_name(c.fit_surface),
                motion_name(c.motion)
            )?;
            writeln!(f)?;
            writeln!(
                f,
                "| FAP | name | rel. error | mean (% diag) | max (% diag) | worst vertex: nearest point (% diag){} | bleed | scale |",
                if matches!(self.landing, Some(Ok(_))) {
                    ", lands off"
                } else {
                    ""
                }
            )?;
            writeln!(f, "|---:|---|---:|---:|---:|---|---:|---:|")?;
            for s in &c.faps {
                let name = faplay::mpeg4::fap(s.fap).map_or("?", |i| i.name);
                let lands = match (&self.landing, s.worst_skin_vertex) {
                    (Some(Ok(l)), Some(v)) => l.per_vertex[v]
                        .map_or(", reads no source skin".into(), |d| {
                            format!(", lands {d:.2} off")
                        }),
                    _ => String::new(),
                };
                writeln!(
                    f,
                    "| {} | {name} | {:.1} % | {:.3} | {:.2} | {}{lands} | {} | {} |",
                    s.fap,
                    100.0 * s.relative,
                    s.mean_pct,
                    s.max_pct,
                    s.worst_at,
                    s.bleed
                        .map_or("—".into(), |b| format!("{:.2} %", 100.0 * b)),
                    s.scale.map_or("—".into(), |x| format!("{x:.3}"))
                )?;
            }
        }
        Ok(())
    }
}

/// Time per stage of one clone.
pub struct SpeedRow {
    pub target: String,
    pub vertices: usize,
    pub interpolator: Interpolator,
    pub distance: Distance,
    pub stages: Vec<(&'static str, Duration)>,
    pub total: Duration,
}

/// Clones every source FAT onto `target` and reports the time of each stage.
pub fn time_clone(
    source: &Rig,
    name: &str,
    target: &Head,
    points: &FeaturePoints,
    options: &CloneOptions,
) -> Result<SpeedRow, CloneError> {
    let start = Instant::now();
    let (_, report) = clone_fat(
        &source.clone_source(),
        target,
        points,
        options,
        &faplay::progress::no_progress,
    )?;
    Ok(SpeedRow {
        target: name.into(),
        vertices: target.vertex_count(),
        interpolator: options.interpolator,
        distance: options.distance,
        stages: report.stages,
        total: start.elapsed(),
    })
}

impl fmt::Display for SpeedRow {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let stages: Vec<String> = self
            .stages
            .iter()
            .map(|(s, d)| format!("{s} {:.2}", d.as_secs_f64()))
            .collect();
        write!(
            f,
            "| {} | {} | {} + {} | {} | {:.2} s |",
            self.target,
            self.vertices,
            interp_name(self.interpolator),
            distance_name(self.distance),
            stages.join(", "),
            self.total.as_secs_f64()
        )
    }
}

/// What `faplay bench clone` runs.
#[derive(Debug, Clone, PartialEq)]
pub struct CloneBenchOptions {
    /// Fewer cases and combinations, no dense heads (smoke tests).
    pub quick: bool,
    /// The dense speed case: ICT-FaceKit subdivided until it has this many vertices.
    pub dense_min_vertices: usize,
    /// Support of Wu and Wendland (fraction of the feature-point extent).
    pub support: f32,
    /// The data folder holding `ict-facekit/` (identities, shapes, `vertex_indices.json`;
    /// `faplay bench clone --data DIR`); without it, or when it lacks them, the cases that need
    /// it are left out with a note.
    pub data: Option<PathBuf>,
    /// Which parts run, by letter: `a` Song warped, `b` Surrey, `c` ICT warped, `d` ICT
    /// identities, `s` sensitivity of feature points (on the ICT identities), `t` tears,
    /// `p` speed.
    pub parts: String,
}

/// Every part of `bench clone`.
pub const ALL_PARTS: &str = "abcdstp";

impl Default for CloneBenchOptions {
    fn default() -> Self {
        CloneBenchOptions {
            quick: false,
            dense_min_vertices: 250_000,
            support: CloneOptions::default().support,
            data: None,
            parts: ALL_PARTS.into(),
        }
    }
}

/// Everything `faplay bench clone` measured; `Display` gives the tables.
pub struct CloneBenchReport {
    pub machine: String,
    pub cases: Vec<CaseReport>,
    pub sensitivity: Vec<SensitivityRow>,
    /// Parts skipped, and why.
    pub notes: Vec<String>,
    pub tears: Option<super::bench_tears::TearReport>,
    /// Song and ICT-FaceKit as sources, head by head (not with `--quick`; part `t`).
    pub sources: Option<super::bench_tears::SourceComparison>,
    pub speed: Vec<SpeedRow>,
}

impl fmt::Display for CloneBenchReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "## faplay bench clone — {}", self.machine)?;
        writeln!(f)?;
        writeln!(
            f,
            "Errors after cloning, posed by the CPU evaluator at each FAP's stated value. rel. error = Σ|error| / Σ|true displacement| over all target vertices; median over the case's FAPs. Goal (issue 15): median < 3 %, max ≤ 2 % of the diagonal, bleed < 1 %. correspondence: F = the paper's (F, then the closest source point), fit = the source face fitted onto the target by non-rigid ICP."
        )?;
        for n in &self.notes {
            writeln!(f, "\nNote: {n}")?;
        }
        for c in &self.cases {
            writeln!(f)?;
            write!(f, "{c}")?;
        }
        write_combination_summary(f, &self.cases)?;
        if !self.sensitivity.is_empty() {
            writeln!(f)?;
            write_sensitivity(f, &self.sensitivity)?;
        }
        if let Some(tears) = &self.tears {
            writeln!(f)?;
            write!(f, "{tears}")?;
        }
        if let Some(sources) = &self.sources {
            writeln!(f)?;
            write!(f, "{sources}")?;
        }
        // Without part `p` (`--parts`) there is no speed to show, not an empty table.
        if self.speed.is_empty() {
            return Ok(());
        }
        writeln!(f)?;
        writeln!(f, "### Speed (every source FAT, seconds per stage)")?;
        writeln!(f)?;
        writeln!(f, "| target | vertices | method | stages (s) | total |")?;
        writeln!(f, "|---|---:|---|---|---:|")?;
        for s in &self.speed {
            writeln!(f, "{s}")?;
        }
        Ok(())
    }
}

/// Per combination over every case: the mean of the case medians, how many cases meet the
/// goal and their median alone, and the worst vertex of any case.
fn write_combination_summary(f: &mut fmt::Formatter<'_>, cases: &[CaseReport]) -> fmt::Result {
    let Some(first) = cases.first() else {
        return Ok(());
    };
    writeln!(f)?;
    writeln!(f, "### Every combination over the {} cases", cases.len())?;
    super::bench_tears::table_head(
        f,
        "| combination | mean of case medians | cases with median < 3 % | cases meeting every goal | worst max (% diag) |",
        "|---|---:|---:|---:|---:|",
    )?;
    for (k, c) in first.combos.iter().enumerate() {
        let scores: Vec<&ComboScore> = cases
            .iter()
            .filter_map(|r| r.combos.get(k))
            .filter(|s| s.failed.is_none())
            .collect();
        let n = scores.len().max(1) as f32;
        writeln!(
            f,
            "| {} + {} + {}, {} | {:.1} % | {}/{} | {}/{} | {:.2} |",
            interp_name(c.interpolator),
            distance_name(c.distance),
            correspondence_name(c.fit_surface),
            motion_name(c.motion),
            100.0 * scores.iter().map(|s| s.median_relative()).sum::<f32>() / n,
            scores.iter().filter(|s| s.median_relative() < 0.03).count(),
            cases.len(),
            scores.iter().filter(|s| s.meets_goal()).count(),
            cases.len(),
            scores.iter().map(|s| s.max_pct()).fold(0.0, f32::max)
        )?;
    }
    Ok(())
}

/// The bundled Song with a nose bottom 9.15 (which its FDP lacks) at the skin point nearest
/// the nostrils' midpoint, so a warped copy can measure its own FAPU.
pub fn song_with_nose_bottom() -> Result<Rig, super::BenchError> {
    song_with_nose_bottom_as(Default::default())
}

/// [`song_with_nose_bottom`] with its tables made as `tables` says.
pub fn song_with_nose_bottom_as(tables: faplay::fat::FdpTables) -> Result<Rig, super::BenchError> {
    let mut rig = faplay::rig::song(tables)?;
    let fp = &rig.feature_points;
    if let (Some(a), Some(b), Some(label)) = (
        fp.position("9.1", &rig.head),
        fp.position("9.2", &rig.head),
        faplay::head::Label::parse("9.15"),
    ) {
        if let Some((sp, _)) = faplay::head::ClosestPoint::new(rig.skin, &rig.head.meshes[rig.skin])
            .and_then(|c| c.query((a + b) * 0.5))
        {
            rig.feature_points.points.entry(label).or_insert(sp);
        }
    }
    Ok(rig)
}

/// The ground-truth cases (a) Song warped, (b) Surrey identities, (c) ICT warped, as
/// `options.quick` and `options.parts` select them.
pub fn fidelity_cases(options: &CloneBenchOptions) -> Result<Vec<FidelityCase>, super::BenchError> {
    let part = |c: char| options.parts.contains(c);
    let mut cases = Vec::new();
    let song = song_with_nose_bottom()?;
    let song_faps = skin_faps(&song);
    let warps: &[WarpKind] = if options.quick {
        &[WarpKind::StretchBend]
    } else {
        &[WarpKind::StretchBend, WarpKind::Twist]
    };
    for (k, &kind) in warps.iter().enumerate().filter(|_| part('a')) {
        cases.push(warped_case(
            &format!("(a{}) Song → Song warped ({})", k + 1, kind.name()),
            "Song (bundled, Xface FDP tables)",
            "Song",
            song.clone(),
            kind,
            &song_faps,
            &|rig, fap| value_moving(rig, fap, 0.03),
            false,
        ));
    }
    for (k, coefficients) in sfm_identities(options.quick)
        .iter()
        .enumerate()
        .filter(|_| part('b'))
    {
        cases.push(sfm_case(k + 1, coefficients)?);
    }
    if part('c') {
        let ict_source = ict_with_shapes()?;
        let ict_faps = skin_faps(&ict_source);
        cases.push(warped_case(
            "(c) ICT-FaceKit → ICT-FaceKit warped (stretch + bend)",
            "ICT-FaceKit neutral with its five authored shapes as FATs (assets/ict-facekit/ict_shapes.fat.json)",
            "ICT-FaceKit neutral",
            ict_source,
            WarpKind::StretchBend,
            &ict_faps,
            &|_, fap| ict_amplitude(fap),
            true,
        ));
    }
    Ok(cases)
}

/// Runs the fidelity cases, the sensitivity of feature points, the tear cases and the speed
/// cases (those `options.parts` names).
pub fn run_clone_bench(options: &CloneBenchOptions) -> Result<CloneBenchReport, super::BenchError> {
    let detail = CloneOptions {
        support: options.support,
        ..CloneOptions::default()
    };
    let part = |c: char| options.parts.contains(c);
    let mut cases = Vec::new();
    let mut notes = Vec::new();
    let song = song_with_nose_bottom()?;
    for case in fidelity_cases(options)? {
        cases.push(run_case(&case, options.support, detail));
    }
    let ict_source = ict_with_shapes()?;
    let ict_faps = skin_faps(&ict_source);
    let mut sensitivity = Vec::new();
    if part('d') || part('s') {
        match options
            .data
            .as_deref()
            .ok_or_else(|| "no --data DIR holding ict-facekit/".to_string())
            .and_then(|data| Ok((data, read_landmark_vertices(data)?)))
        {
            Err(e) => notes.push(format!("cases (d) and the sensitivity skipped: {e}")),
            Ok((data, landmarks)) => {
                let count = if options.quick { 1 } else { 6 };
                for k in 1..=count {
                    let identity = match ict_identity(data, k, &ict_source, &landmarks) {
                        Ok(i) => i,
                        Err(e) => {
                            notes.push(format!("identity {k} skipped: {e}"));
                            continue;
                        }
                    };
                    let case = ict_identity_case(&identity, &ict_source, &ict_faps);
                    if part('d') {
                        cases.push(run_case(&case, options.support, detail));
                    }
                    if part('s') {
                        sensitivity.push(sensitivity_row(&case, &identity, &detail));
                    }
                }
            }
        }
    }
    drop(ict_source);
    let ict = ict_target()?;
    let tears = match part('t') {
        true => Some(run_tear_cases(options, &song, &ict, detail)?),
        false => None,
    };
    let sources = match part('t') && !options.quick {
        true => Some(run_source_comparison(
            &song,
            &ict,
            options.data.as_deref(),
            false,
            detail,
        )?),
        false => None,
    };
    let mut speed = Vec::new();
    for distance in [Distance::Euclidean, Distance::Surface]
        .into_iter()
        .filter(|_| part('p'))
    {
        let o = CloneOptions { distance, ..detail };
        speed.push(
            time_clone(
                &song,
                "ICT-FaceKit neutral",
                &ict.head,
                &ict.feature_points,
                &o,
            )
            .map_err(|e| super::BenchError::Options(e.to_string()))?,
        );
    }
    if !options.quick && part('p') {
        let dense = super::subdivide_rig(&ict, options.dense_min_vertices);
        for distance in [Distance::Euclidean, Distance::Surface] {
            let o = CloneOptions { distance, ..detail };
            speed.push(
                time_clone(
                    &song,
                    "ICT-FaceKit subdivided",
                    &dense.head,
                    &dense.feature_points,
                    &o,
                )
                .map_err(|e| super::BenchError::Options(e.to_string()))?,
            );
        }
    }
    Ok(CloneBenchReport {
        machine: format!("{}, {} cores", super::cpu_model(), super::core_count()),
        cases,
        sensitivity,
        notes,
        tears,
        sources,
        speed,
    })
}

/// Case (d): the ICT neutral's authored shapes → `identity`, truth `identity + (shape −
/// neutral)` at each new vertex.
/// Case (d) alone: ICT-FaceKit onto each shared identity in `data` (the first only when
/// `quick`), for sweeps that need no sensitivity rows.
pub fn ict_identity_cases(data: &Path, quick: bool) -> Result<Vec<FidelityCase>, String> {
    let source = ict_with_shapes().map_err(|e| e.to_string())?;
    let faps = skin_faps(&source);
    let landmarks = read_landmark_vertices(data)?;
    (1..=if quick { 1 } else { 6 })
        .map(|k| {
            let identity = ict_identity(data, k, &source, &landmarks)?;
            Ok(ict_identity_case(&identity, &source, &faps))
        })
        .collect()
}

fn ict_identity_case(identity: &IctIdentity, source: &Rig, faps: &[u8]) -> FidelityCase {
    let truths = faps
        .iter()
        .map(|&fap| {
            let value = ict_amplitude(fap);
            let motion = source_motion(source, fap, value);
            Truth {
                fap,
                value,
                displacement: vec![
                    identity
                        .origins
                        .iter()
                        .map(|o| o.locate(&motion[0]))
                        .collect(),
                ],
            }
        })
        .collect();
    FidelityCase {
        name: format!("(d) ICT-FaceKit neutral → ICT-FaceKit {} (shared)", identity.name),
        source_name: "ICT-FaceKit neutral with its five authored shapes as FATs".into(),
        target_name: format!(
            "{} re-triangulated (1→4, no vertex kept) and renumbered (shuffled), vertex-exact ICT points moved by index, pupils re-derived",
            identity.name
        ),
        truth_name: "the identity plus the same shape − neutral (the model is linear; best single scale per FAP)".into(),
        source: source.clone(),
        target: identity.head.clone(),
        target_points: identity.exact.clone(),
        truths,
        best_scale: true,
    }
}

/// One ICT identity cloned with the default options from its vertex-exact points, the same
/// points moved at random, and the points a landmark tool gives.
pub struct SensitivityRow {
    pub identity: String,
    /// Median relative error (after the best scale) with the vertex-exact points.
    pub exact: f32,
    /// (% of ES0, median) with every point moved that far in a random direction and snapped
    /// back onto its part.
    pub moved: Vec<(f32, f32)>,
    /// Median with the landmark-derived points, and its worst per-FAP ratio to exact.
    pub landmarks: f32,
    pub worst_fap: Option<(u8, f32)>,
    /// How far snapping moved each landmark-derived lid point, % of ES0.
    pub lid_snaps: Vec<(faplay::head::Label, f32)>,
}

/// The moves of the sensitivity, % of ES0.
pub const SENSITIVITY_MOVES: [f32; 3] = [1.0, 2.0, 5.0];

fn sensitivity_row(
    case: &FidelityCase,
    identity: &IctIdentity,
    options: &CloneOptions,
) -> SensitivityRow {
    let with = |points: &FeaturePoints| {
        let c = FidelityCase {
            name: String::new(),
            source_name: String::new(),
            target_name: String::new(),
            truth_name: String::new(),
            source: case.source.clone(),
            target: case.target.clone(),
            target_points: points.clone(),
            truths: case.truths.clone(),
            best_scale: case.best_scale,
        };
        score_case(&c, options)
    };
    let exact = with(&identity.exact);
    let head = &case.target;
    let es0 = identity
        .exact
        .position("3.5", head)
        .zip(identity.exact.position("3.6", head))
        .map_or(0.0, |(a, b)| a.distance(b));
    let moved = SENSITIVITY_MOVES
        .iter()
        .enumerate()
        .map(|(i, &pct)| {
            let mut rng = SplitMix(0x5E45_1000 + 16 * i as u64);
            let given: std::collections::BTreeMap<_, _> = identity
                .exact
                .points
                .iter()
                .map(|(l, sp)| {
                    (
                        *l,
                        sp.position(head) + rng.direction() * (pct / 100.0 * es0),
                    )
                })
                .collect();
            let mut points = identity.exact.clone();
            let closest = faplay::head::ClosestPoint::new(0, &head.meshes[0]);
            for (l, &p) in &given {
                if let Some((sp, _)) = closest.as_ref().and_then(|c| c.query(p)) {
                    points.points.insert(*l, sp);
                }
            }
            faplay::rig::snap_to_parts(head, &mut points, &given);
            (pct, with(&points).median_relative())
        })
        .collect();
    let lm = with(&identity.from_landmarks);
    let worst_fap = lm
        .faps
        .iter()
        .zip(&exact.faps)
        .map(|(l, e)| (l.fap, l.relative / e.relative.max(f32::MIN_POSITIVE)))
        .max_by(|a, b| a.1.total_cmp(&b.1));
    SensitivityRow {
        identity: identity.name.clone(),
        exact: exact.median_relative(),
        moved,
        landmarks: lm.median_relative(),
        worst_fap,
        lid_snaps: identity.lid_snaps.clone(),
    }
}

fn write_sensitivity(f: &mut fmt::Formatter<'_>, rows: &[SensitivityRow]) -> fmt::Result {
    writeln!(
        f,
        "### Sensitivity to feature points (ICT identities, default options)"
    )?;
    writeln!(f)?;
    writeln!(
        f,
        "Median relative error after the best scale. moved: every point moved that share of ES0 in a random direction (fixed seed), snapped back onto its part. landmarks: 3.1-3.4 the midpoints of their iBUG lid landmarks, given as positions and snapped by anatomy (no hand fix). Goal: landmarks within 1.2× of exact."
    )?;
    writeln!(f)?;
    let moves: Vec<String> = SENSITIVITY_MOVES
        .iter()
        .map(|m| format!("moved {m} %"))
        .collect();
    writeln!(
        f,
        "| identity | exact | {} | landmarks | ratio | worst FAP ratio | lid snaps (% ES0) | goal |",
        moves.join(" | ")
    )?;
    writeln!(
        f,
        "|---|---:|{}---:|---:|---:|---|---|",
        "---:|".repeat(moves.len())
    )?;
    for r in rows {
        let moved: Vec<String> = r
            .moved
            .iter()
            .map(|(_, m)| format!("{:.1} %", 100.0 * m))
            .collect();
        let ratio = r.landmarks / r.exact.max(f32::MIN_POSITIVE);
        let snaps: Vec<String> = r
            .lid_snaps
            .iter()
            .map(|(l, d)| format!("{l} {d:.1}"))
            .collect();
        writeln!(
            f,
            "| {} | {:.1} % | {} | {:.1} % | {ratio:.2} | {} | {} | {} |",
            r.identity,
            100.0 * r.exact,
            moved.join(" | "),
            100.0 * r.landmarks,
            r.worst_fap
                .map_or("—".into(), |(fap, x)| format!("{x:.2} (FAP {fap})")),
            snaps.join(", "),
            if ratio <= 1.2 { "yes" } else { "no" }
        )?;
    }
    Ok(())
}

/// The tear cases: Song (exact and feathered) → ICT neutral, then the default Song → the
/// shared ICT identities and the Surrey identities (`--quick`: ICT neutral only).
fn run_tear_cases(
    options: &CloneBenchOptions,
    song: &Rig,
    ict: &Rig,
    clone: CloneOptions,
) -> Result<super::bench_tears::TearReport, super::BenchError> {
    use super::bench_tears::{
        Authored, TearReport, fidelity_to, shared_ict_identities, source_tears, tear_case,
        tear_poses,
    };
    use faplay::fat::{FdpInfluence, FdpTables};
    let exact = song_with_nose_bottom_as(FdpTables {
        influence: FdpInfluence::Exact,
        ..Default::default()
    })?;
    let feathered = song_with_nose_bottom_as(FdpTables {
        influence: FdpInfluence::Feathered,
        ..Default::default()
    })?;
    let poses = tear_poses(&exact);
    let authored = Authored::bundled_ict()?;
    let mut report = TearReport {
        fidelity: vec![{
            let (median, max, at) = fidelity_to(&exact, &feathered, &poses);
            ("Song feathered against Song exact".into(), median, max, at)
        }],
        sources: vec![
            ("Song exact".into(), source_tears(&exact, &poses)),
            ("Song feathered".into(), source_tears(&feathered, &poses)),
        ],
        cases: Vec::new(),
    };
    for (smooth_jumps, unfold, steps) in [
        (false, false, "the paper's steps only"),
        (true, false, "smoothed where rougher than the source"),
        (true, true, "smoothed and unfolded (the default)"),
    ] {
        for (label, source) in [("exact", &exact), ("feathered", &feathered)] {
            report.cases.push(tear_case(
                &format!("Song ({label}) → ICT-FaceKit neutral, {steps}"),
                source,
                &ict.head,
                &ict.feature_points,
                &poses,
                Some(&authored),
                &CloneOptions {
                    smooth_jumps,
                    unfold,
                    ..clone
                },
                unfold && label == "feathered",
            ));
        }
    }
    if options.quick {
        return Ok(report);
    }
    for (name, head) in shared_ict_identities(options.data.as_deref()) {
        report.cases.push(tear_case(
            &format!("Song → ICT-FaceKit {name} (--data)"),
            song,
            &head,
            &ict.feature_points,
            &poses,
            Some(&authored),
            &clone,
            false,
        ));
    }
    let model = super::SfmModel::read(std::path::Path::new(SFM_MODEL)).map_err(sfm_error)?;
    for (k, coefficients) in sfm_identities(false).iter().enumerate() {
        let head = model
            .head(&model.identity(coefficients))
            .map_err(sfm_error)?;
        let points = super::sfm_feature_points(&head).map_err(sfm_error)?;
        report.cases.push(tear_case(
            &format!("Song → Surrey identity {}", k + 1),
            song,
            &head,
            &points,
            &poses,
            None,
            &clone,
            false,
        ));
    }
    Ok(report)
}

/// The shipped ICT-FaceKit neutral head with its feature points, as a rig without FATs.
fn ict_target() -> Result<Rig, super::BenchError> {
    let request = faplay::rig::RigRequest {
        head: Some(ICT_HEAD.into()),
        ..Default::default()
    };
    Ok(faplay::rig::load_rig(
        &request,
        &faplay::progress::no_progress,
    )?)
}

/// Bench data is read from the checkout faplay was built in.
const ICT_HEAD: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/assets/ict-facekit/generic_neutral_mesh.obj"
);

const ICT_SHAPES: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/assets/ict-facekit/ict_shapes.fat.json"
);

/// The ICT neutral with its authored shapes as FATs.
fn ict_with_shapes() -> Result<Rig, super::BenchError> {
    let request = faplay::rig::RigRequest {
        head: Some(ICT_HEAD.into()),
        fat: Some(ICT_SHAPES.into()),
        ..Default::default()
    };
    Ok(faplay::rig::load_rig(
        &request,
        &faplay::progress::no_progress,
    )?)
}

/// The FAP value at which each ICT table reproduces its authored shape
/// (assets/ict-facekit/README.md).
fn ict_amplitude(fap: u8) -> f32 {
    match fap {
        3 => 1360.0,
        12 => 474.0,
        16 => 320.0,
        31 => 99.0,
        _ => 1024.0,
    }
}

/// The FAP each Surrey expression blendshape stands for. The blendshapes are whole-face
/// expressions, not single FAPs; each is carried by the FAP nearest its dominant motion, in
/// that FAP's FAPU.
pub const SFM_EXPRESSION_FAPS: [(&str, &str); 6] = [
    ("anger", "squeeze_l_eyebrow"),
    ("disgust", "raise_nose"),
    ("fear", "raise_l_m_eyebrow"),
    ("happiness", "raise_l_cornerlip"),
    ("sadness", "raise_l_i_eyebrow"),
    ("surprise", "open_jaw"),
];

const SFM_MODEL: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/assets/eos-sfm/sfm_shape_3448.bin"
);
const SFM_BLENDSHAPES: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/assets/eos-sfm/expression_blendshapes_3448.bin"
);

/// How many Surrey identities the full run draws.
pub const SFM_IDENTITIES: usize = 10;

/// Identities drawn from the SFM's PCA modes: every mode ~ N(0, 1) standard deviations, from a
/// fixed seed per identity (reproducible).
fn sfm_identities(quick: bool) -> Vec<Vec<f32>> {
    // NOTE: ten identities, so the Surrey medians are not three samples; each clone of the
    // 3,448-vertex model is fast.
    let n = if quick { 1 } else { SFM_IDENTITIES };
    (0..n)
        .map(|k| {
            let mut state =
                0x9E37_79B9_7F4A_7C15u64 ^ (k as u64 + 1).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            let mut uniform = move || {
                // SplitMix64.
                state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
                let mut z = state;
                z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
                z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
                ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
            };
            (0..63)
                .map(|_| {
                    // Box-Muller.
                    let (u, v) = (uniform().max(1e-12), uniform());
                    ((-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()) as f32
                })
                .collect()
        })
        .collect()
}

fn sfm_error(e: impl std::fmt::Display) -> super::BenchError {
    super::BenchError::Options(format!("Surrey Face Model: {e}"))
}

/// Case (b): source = the SFM mean with its expression blendshapes as FATs; target = an
/// identity drawn from the PCA modes; truth = the same blendshape (the model is linear).
fn sfm_case(k: usize, coefficients: &[f32]) -> Result<FidelityCase, super::BenchError> {
    let model = super::SfmModel::read(std::path::Path::new(SFM_MODEL)).map_err(sfm_error)?;
    let shapes =
        super::read_sfm_blendshapes(std::path::Path::new(SFM_BLENDSHAPES)).map_err(sfm_error)?;
    let head = model.head(&model.mean).map_err(sfm_error)?;
    let points = super::sfm_feature_points(&head).map_err(sfm_error)?;
    let fapu = points.fapu(&head).map_err(sfm_error)?;
    let morphs: Vec<faplay::head::Morph> = shapes
        .iter()
        .filter_map(|(name, d)| {
            let fap = SFM_EXPRESSION_FAPS.iter().find(|(n, _)| n == name)?.1;
            Some(faplay::head::Morph {
                mesh: 0,
                name: fap.into(),
                amplitude: 1024.0,
                displacements: d.clone(),
            })
        })
        .collect();
    let (fat, _) = faplay::fat::fat_from_morphs(&head, &morphs, fapu);
    let source = Rig {
        skin: points.skin_mesh(&head),
        head,
        feature_points: points,
        fat,
        fat_origin: faplay::rig::FatOrigin::Morphs("expression_blendshapes_3448.bin".into()),
        parts: None,
        warnings: Vec::new(),
        hidden_backs: None,
        unseen: None,
    };
    let target = model
        .head(&model.identity(coefficients))
        .map_err(sfm_error)?;
    let target_points = super::sfm_feature_points(&target).map_err(sfm_error)?;
    let truths = morphs
        .iter()
        .filter_map(|m| {
            Some(Truth {
                fap: faplay::mpeg4::fap_by_name(&m.name)?.number,
                value: 1024.0,
                displacement: vec![m.displacements.clone()],
            })
        })
        .collect();
    Ok(FidelityCase {
        name: format!("(b{k}) Surrey mean → Surrey identity {k}"),
        source_name: "Surrey Face Model mean, its 6 expression blendshapes as FATs (anger → 37, disgust → 63, fear → 33, happiness → 12, sadness → 31, surprise → 3)".into(),
        target_name: format!("identity {k}: all 63 PCA modes drawn ~ N(0, 1) s.d., fixed seed"),
        truth_name: "the identity plus the same blendshape (best single scale per FAP)".into(),
        source,
        target,
        target_points,
        truths,
        best_scale: true,
    })
}

/// Song and ICT-FaceKit compared as sources (issue 16): tears on ICT neutral, the shared ICT
/// identities and the Surrey identities (`quick`: ICT neutral and one Surrey identity), and
/// fidelity on the ground truth neither source made (Surrey expressions), plus each on the
/// other's warped head.
pub fn run_source_comparison(
    song: &Rig,
    ict: &Rig,
    data: Option<&std::path::Path>,
    quick: bool,
    clone: CloneOptions,
) -> Result<super::bench_tears::SourceComparison, super::BenchError> {
    let mut heads = vec![(
        "ICT-FaceKit neutral".to_string(),
        ict.head.clone(),
        ict.feature_points.clone(),
    )];
    if !quick {
        for (name, head) in super::bench_tears::shared_ict_identities(data) {
            heads.push((
                format!("ICT-FaceKit {name}"),
                head,
                ict.feature_points.clone(),
            ));
        }
    }
    let model = super::SfmModel::read(std::path::Path::new(SFM_MODEL)).map_err(sfm_error)?;
    let mut truths = Vec::new();
    for (k, coefficients) in sfm_identities(quick).iter().enumerate() {
        let head = model
            .head(&model.identity(coefficients))
            .map_err(sfm_error)?;
        let points = super::sfm_feature_points(&head).map_err(sfm_error)?;
        heads.push((format!("Surrey identity {}", k + 1), head, points));
        truths.push(sfm_case(k + 1, coefficients)?);
    }
    super::bench_tears::compare_sources(song, &heads, truths, &clone)
}
