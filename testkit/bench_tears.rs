//! `faplay bench clone`'s tear cases: heads with no ground truth, judged by how torn the cloned
//! motion leaves them (flipped triangles, edge strain; `faplay::geometry::tear_metrics`)
//! against the source's own field for the same pose and, on ICT-FaceKit, against its authored
//! shapes scaled to the same largest displacement.

use faplay::clone::{CloneOptions, SlitSides, clone_fat};
use faplay::fat::{FapValues, Fat, displacement, one_fap, value_moving};
use faplay::geometry::{TearMetrics, tear_metrics_except};
use faplay::head::{FeaturePoints, Head};
use faplay::mpeg4::NUM_FAPS;
use faplay::rig::Rig;
use glam::Vec3;
use std::fmt;
use std::path::Path;

/// One pose every tear case is measured at.
#[derive(Debug, Clone)]
pub struct TearPose {
    pub name: String,
    /// In the source's and the target's FAPU alike.
    pub values: FapValues,
}

/// The poses: every FAP the source has on its skin at the bench's amplitude (3 % of the
/// source's diagonal), then the smile (12 + 13 = 300) and joy.fap frame 35.
pub fn tear_poses(source: &Rig) -> Vec<TearPose> {
    let mut poses: Vec<TearPose> = super::skin_faps(source)
        .into_iter()
        .map(|fap| {
            let value = value_moving(&source.head, &source.fat, fap, faplay::fat::TEAR_FRACTION);
            TearPose {
                name: format!(
                    "{fap} {} = {value:.0}",
                    faplay::mpeg4::fap(fap).map_or("?", |i| i.name)
                ),
                values: one_fap(fap, value),
            }
        })
        .collect();
    let mut smile = [0.0; faplay::mpeg4::NUM_CHANNELS];
    smile[11] = 300.0;
    smile[12] = 300.0;
    poses.push(TearPose {
        name: "smile (12 + 13 = 300)".into(),
        values: smile,
    });
    if let Some(values) = joy_frame(35) {
        poses.push(TearPose {
            name: "joy.fap frame 35".into(),
            values,
        });
    }
    poses
}

const JOY: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/fap_streams/xface/joy.fap");

fn joy_frame(k: usize) -> Option<FapValues> {
    let stream = faplay::fap::read_fap_file(Path::new(JOY)).ok()?;
    faplay::fap::resolve(&stream.frames, faplay::fap::MaskedPolicy::Hold, false)
        .get(k)
        .copied()
}

/// The skin displacement of `values` (head frame).
fn skin_field(head: &Head, fat: &Fat, skin: usize, values: &FapValues) -> Vec<Vec3> {
    displacement(head, fat, values).swap_remove(skin)
}

/// Tear metrics of `field` on `head`'s mesh `skin`, the edges across its slits (`slits`, the
/// lid and lip lines of that mesh) left out of the strain: their two sides move apart by design
/// (issue 16, item 3), and a mesh closed over its eyes and mouth (Surrey) has edges there
/// where Song's and ICT's, open, have none.
fn metrics_of(head: &Head, skin: usize, slits: &SlitSides, field: &[Vec3]) -> TearMetrics {
    let mesh = &head.meshes[skin];
    tear_metrics_except(&mesh.head_positions(), &mesh.triangles, field, &|a, b| {
        slits.apart(a, b)
    })
}

/// One pose on one target.
#[derive(Debug, Clone)]
pub struct TearRow {
    pub pose: String,
    pub target: TearMetrics,
    /// The source's own field, same pose, on the source's skin.
    pub source: TearMetrics,
    /// ICT's authored shapes for the pose's FAPs, scaled to the cloned field's largest
    /// displacement (targets of ICT's topology, poses it has shapes for).
    pub authored: Option<TearMetrics>,
}

impl TearRow {
    /// Strain p99.9 over the reference's, against the nearer of the two references (as the
    /// goal takes either).
    pub fn p999_ratio(&self) -> f32 {
        let over = |r: &TearMetrics| self.target.strain_p999 / r.strain_p999.max(1e-6);
        let source = over(&self.source);
        self.authored
            .as_ref()
            .map_or(source, |a| source.min(over(a)))
    }
    /// Flips ≤ `r`'s and strain p99.9 ≤ 1.5× `r`'s.
    fn within(&self, r: &TearMetrics) -> bool {
        self.target.flipped <= r.flipped && self.target.strain_p999 <= 1.5 * r.strain_p999
    }
    /// Within the source's own field at the same pose.
    pub fn meets_source(&self) -> bool {
        self.within(&self.source)
    }
    /// The issue's goal, as it words it: within the source's field "(or ≤ ICT's authored
    /// shape's)", i.e. within either reference where ICT's shapes play the pose.
    pub fn meets_goal(&self) -> bool {
        self.meets_source() || self.authored.as_ref().is_some_and(|a| self.within(a))
    }
}

/// One target's rows.
pub struct TearCase {
    pub name: String,
    pub vertices: usize,
    pub rows: Vec<TearRow>,
    /// Cloning failed: why.
    pub failed: Option<String>,
    /// Poses meeting the goal with the edges across the slits counted in the strain.
    pub met_every_edge: usize,
    /// Print every row (else the summary and the two poses).
    pub detail: bool,
}

/// ICT-FaceKit's authored shapes as the bundled ICT source plays them (`faplay::rig::ict`: 30
/// FAPs from 37 ARKit shapes, assets/ict-facekit/README.md), and the value at which each FAP
/// plays its shapes in full, per side.
pub struct Authored {
    pub rig: Rig,
    pub amplitudes: Vec<faplay::fat::ShapeAmplitude>,
}

impl Authored {
    /// The bundled ICT source.
    pub fn bundled_ict() -> Result<Authored, super::BenchError> {
        let (rig, amplitudes) = faplay::rig::ict()?;
        Ok(Authored { rig, amplitudes })
    }

    /// The value playing `fap`'s shapes in full on the side of `value`'s sign.
    fn amplitude(&self, fap: u8, value: f32) -> Option<f32> {
        self.amplitudes
            .iter()
            .find(|a| a.fap == fap && a.amplitude.signum() == value.signum())
            .map(|a| a.amplitude)
    }

    /// Whether `head`'s mesh `skin` has the authored skin's topology, so that the authored
    /// field applies to it vertex by vertex (the ICT neutral and the shared ICT identities).
    fn fits(&self, head: &Head, skin: usize) -> bool {
        let (a, b) = (&self.rig.head.meshes[self.rig.skin], head.meshes.get(skin));
        b.is_some_and(|b| a.positions.len() == b.positions.len() && a.triangles == b.triangles)
    }

    /// The authored field for the FAPs `values` sets, each at its amplitude on its side, when
    /// the shapes play every one of them that way; `None` otherwise.
    fn field(&self, values: &FapValues) -> Option<Vec<Vec3>> {
        let mut authored = [0.0; faplay::mpeg4::NUM_CHANNELS];
        for (k, &v) in values.iter().enumerate() {
            if v != 0.0 {
                authored[k] = self.amplitude(k as u8 + 1, v)?;
            }
        }
        Some(skin_field(
            &self.rig.head,
            &self.rig.fat,
            self.rig.skin,
            &authored,
        ))
    }
}

/// Target FAPU over source FAPU for the first FAP `values` sets (1 for an angle or weight).
fn fapu_ratio(target: &Fat, source: &Fat, values: &FapValues) -> f32 {
    values
        .iter()
        .position(|&v| v != 0.0)
        .map(|k| {
            let fap = k as u8 + 1;
            let (t, s) = (target.fapu.for_fap(fap), source.fapu.for_fap(fap));
            if s > 0.0 { t / s } else { 1.0 }
        })
        .unwrap_or(1.0)
}

/// The largest displacement of a field.
fn largest(field: &[Vec3]) -> f32 {
    field.iter().map(|d| d.length()).fold(0.0, f32::max)
}

/// Clones `source` onto `target` with `options` and measures every pose.
pub fn tear_case(
    name: &str,
    source: &Rig,
    target: &Head,
    points: &FeaturePoints,
    poses: &[TearPose],
    authored: Option<&Authored>,
    options: &CloneOptions,
    detail: bool,
) -> TearCase {
    let mut case = TearCase {
        name: name.into(),
        vertices: target.vertex_count(),
        rows: Vec::new(),
        failed: None,
        met_every_edge: 0,
        detail,
    };
    let fat = match clone_fat(
        &source.clone_source(),
        target,
        points,
        options,
        &faplay::progress::no_progress,
    ) {
        Ok((fat, _)) => fat,
        Err(e) => {
            case.failed = Some(e.to_string());
            return case;
        }
    };
    let skin = points.skin_mesh(target);
    let authored = authored.filter(|a| a.fits(target, skin));
    let t_slits = SlitSides::of(points, target, skin);
    let s_slits = SlitSides::of(&source.feature_points, &source.head, source.skin);
    let every_edge = SlitSides::default();
    let rows: Vec<(TearRow, TearRow)> = poses
        .iter()
        .map(|pose| {
            let field = skin_field(target, &fat, skin, &pose.values);
            let source_field = skin_field(&source.head, &source.fat, source.skin, &pose.values);
            let authored = authored.and_then(|a| {
                let mut f = a.field(&pose.values)?;
                // Scaled to the source's largest motion in the target's FAPU, not to the
                // clone's: a clone that moves too far must not widen its own reference.
                let want = largest(&source_field) * fapu_ratio(&fat, &source.fat, &pose.values);
                let have = largest(&f);
                if have > 0.0 {
                    f.iter_mut().for_each(|d| *d *= want / have);
                }
                Some(f)
            });
            let row = |t: &SlitSides, s: &SlitSides| TearRow {
                pose: pose.name.clone(),
                target: metrics_of(target, skin, t, &field),
                source: metrics_of(&source.head, source.skin, s, &source_field),
                authored: authored.as_ref().map(|f| metrics_of(target, skin, t, f)),
            };
            (row(&t_slits, &s_slits), row(&every_edge, &every_edge))
        })
        .collect();
    case.met_every_edge = rows.iter().filter(|(_, r)| r.meets_goal()).count();
    case.rows = rows.into_iter().map(|(r, _)| r).collect();
    case
}

/// How far `changed`'s tables stray from `exact`'s on the skin: Σ|d_changed − d_exact| /
/// Σ|d_exact| per pose, as (median, max, pose of the max).
pub fn fidelity_to(exact: &Rig, changed: &Rig, poses: &[TearPose]) -> (f32, f32, String) {
    let mut r: Vec<(f32, &str)> = poses
        .iter()
        .map(|p| {
            let a = skin_field(&exact.head, &exact.fat, exact.skin, &p.values);
            let b = skin_field(&changed.head, &changed.fat, changed.skin, &p.values);
            let (mut err, mut sum) = (0.0f64, 0.0f64);
            for (x, y) in a.iter().zip(&b) {
                err += (*x - *y).length() as f64;
                sum += x.length() as f64;
            }
            ((err / sum.max(f64::MIN_POSITIVE)) as f32, p.name.as_str())
        })
        .collect();
    r.sort_by(|a, b| a.0.total_cmp(&b.0));
    let median = r.get(r.len() / 2).map_or(0.0, |x| x.0);
    let (max, at) = r.last().map_or((0.0, ""), |x| (x.0, x.1));
    (median, max, at.to_string())
}

/// A blank line, then a markdown table's header and alignment rows.
pub fn table_head(f: &mut fmt::Formatter<'_>, header: &str, align: &str) -> fmt::Result {
    writeln!(f)?;
    writeln!(f, "{header}")?;
    writeln!(f, "{align}")
}

fn cell(t: &TearMetrics) -> (String, String, String) {
    (
        t.flipped.to_string(),
        format!("{:.2}", t.strain_p999),
        format!("{:.2}", t.strain_max),
    )
}

impl fmt::Display for TearCase {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "#### {} ({} vertices)", self.name, self.vertices)?;
        writeln!(f)?;
        if let Some(why) = &self.failed {
            return writeln!(f, "cloning failed: {why}");
        }
        let met = self.rows.iter().filter(|r| r.meets_goal()).count();
        let met_source = self.rows.iter().filter(|r| r.meets_source()).count();
        let authored = self.rows.iter().filter(|r| r.authored.is_some()).count();
        let worst = self
            .rows
            .iter()
            .map(|r| (r.p999_ratio(), r.pose.as_str()))
            .max_by(|a, b| a.0.total_cmp(&b.0));
        let flips: usize = self.rows.iter().map(|r| r.target.flipped).sum();
        let source_flips: usize = self.rows.iter().map(|r| r.source.flipped).sum();
        writeln!(
            f,
            "goal (flips ≤ reference, p99.9 ≤ 1.5× reference; the reference the source's field or, on {authored} poses ICT's shapes play, its authored shapes) met on {met} of {} poses ({met_source} against the source alone; {} with the {} edges across lid and lip lines, the source's {}, counted in the strain); worst p99.9 ratio {:.2} ({}); flipped triangles over all poses {flips} (source {source_flips})",
            self.rows.len(),
            self.met_every_edge,
            self.rows.first().map_or(0, |r| r.target.left_out),
            self.rows.first().map_or(0, |r| r.source.left_out),
            worst.map_or(0.0, |w| w.0),
            worst.map_or("", |w| w.1)
        )?;
        table_head(
            f,
            "| pose | flipped: target / source / authored | strain p99: target / source | p99.9: target / source / authored | max: target / source / authored | goal |",
            "|---|---:|---:|---:|---:|---|",
        )?;
        for r in &self.rows {
            if !self.detail && !r.pose.starts_with("smile") && !r.pose.starts_with("joy") {
                continue;
            }
            let (tf, tp, tm) = cell(&r.target);
            let (sf, sp, sm) = cell(&r.source);
            let (af, ap, am) = r
                .authored
                .as_ref()
                .map_or(("—".into(), "—".into(), "—".into()), cell);
            writeln!(
                f,
                "| {} | {tf} / {sf} / {af} | {:.2} / {:.2} | {tp} / {sp} / {ap} | {tm} / {sm} / {am} | {} |",
                r.pose,
                r.target.strain_p99,
                r.source.strain_p99,
                if r.meets_goal() { "yes" } else { "no" }
            )?;
        }
        Ok(())
    }
}

/// Everything the tear section measured.
pub struct TearReport {
    /// (label, median, max, pose of max): how far each smoothed source strays from its exact
    /// tables.
    pub fidelity: Vec<(String, f32, f32, String)>,
    /// (source label, its own figures over the poses).
    pub sources: Vec<(String, Vec<(String, TearMetrics)>)>,
    pub cases: Vec<TearCase>,
}

impl fmt::Display for TearReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "### Tears (no ground truth: flipped triangles and edge strain)"
        )?;
        writeln!(f)?;
        writeln!(
            f,
            "Edge strain = |d_i − d_j| / |x_i − x_j| over every skin edge but those across a lid or lip line at the face's surface (`clone::SlitSides::of`: their sides move apart by design; a mesh closed over its eyes and mouth, as Surrey's, has them where Song's and ICT's, open, have few), d the displacement; a triangle is flipped when its normal turns by more than 90°. Each pose on the target, on the source's own skin (same FAP values), and on ICT's authored shapes scaled to the same largest displacement. Wendland + Euclidean (the defaults)."
        )?;
        writeln!(f)?;
        for (label, median, max, at) in &self.fidelity {
            writeln!(
                f,
                "{label}: Σ|d − d_exact| / Σ|d_exact| over Song's skin, median {:.1} % over the poses, max {:.1} % ({at})",
                100.0 * median,
                100.0 * max
            )?;
        }
        writeln!(f)?;
        writeln!(
            f,
            "| source | poses | flipped (sum) | p99.9 median | p99.9 max | strain max |"
        )?;
        writeln!(f, "|---|---:|---:|---:|---:|---:|")?;
        for (label, rows) in &self.sources {
            let mut p: Vec<f32> = rows.iter().map(|r| r.1.strain_p999).collect();
            p.sort_by(f32::total_cmp);
            writeln!(
                f,
                "| {label} | {} | {} | {:.2} | {:.2} | {:.2} |",
                rows.len(),
                rows.iter().map(|r| r.1.flipped).sum::<usize>(),
                p.get(p.len() / 2).copied().unwrap_or(0.0),
                p.last().copied().unwrap_or(0.0),
                rows.iter().map(|r| r.1.strain_max).fold(0.0, f32::max)
            )?;
        }
        for c in &self.cases {
            writeln!(f)?;
            write!(f, "{c}")?;
        }
        Ok(())
    }
}

/// A source's own figures over the poses.
pub fn source_tears(source: &Rig, poses: &[TearPose]) -> Vec<(String, TearMetrics)> {
    let slits = SlitSides::of(&source.feature_points, &source.head, source.skin);
    poses
        .iter()
        .map(|p| {
            let field = skin_field(&source.head, &source.fat, source.skin, &p.values);
            (
                p.name.clone(),
                metrics_of(&source.head, source.skin, &slits, &field),
            )
        })
        .collect()
}

/// The ICT identities in the bench's data folder (tests never read it):
/// `DATA/ict-facekit/identities/identity00{1..6}.obj`, those present; none without a folder.
pub fn shared_ict_identities(data: Option<&Path>) -> Vec<(String, Head)> {
    let Some(data) = data else {
        return Vec::new();
    };
    let dir = data.join("ict-facekit/identities");
    (1..=6)
        .filter_map(|k| {
            let path = dir.join(format!("identity{k:03}.obj"));
            let loaded = faplay::head::load_head(&path).ok()?;
            Some((format!("identity{k:03}"), loaded.head))
        })
        .collect()
}

/// One source against the others on one head: the tear case and, where there is ground truth
/// not made by that source, the fidelity (median Σ|error| / Σ|truth| over the FAPs it has).
pub struct SourceRow {
    pub source: String,
    pub case: TearCase,
}

/// The bundled sources compared head by head (issue 16: the default source chosen from the
/// numbers): tears on every tear head, fidelity on ground truth neither made.
pub struct SourceComparison {
    pub rows: Vec<SourceRow>,
    /// (case, source, FAPs scored, median rel. error, max rel. error).
    pub fidelity: Vec<(String, String, Vec<u8>, f32, f32)>,
    /// The ICT source's amplitudes (FAP, signed value playing its shapes in full).
    pub amplitudes: Vec<faplay::fat::ShapeAmplitude>,
}

/// Song (the default tables and cloning) and ICT-FaceKit's shapes, each cloned onto `heads`
/// with `clone` and measured at its own poses ([`tear_poses`]: its FAPs at the bench's
/// amplitude, the smile, joy frame 35); fidelity on `truths`.
pub fn compare_sources(
    song: &Rig,
    heads: &[(String, Head, FeaturePoints)],
    truths: Vec<super::FidelityCase>,
    clone: &CloneOptions,
) -> Result<SourceComparison, super::BenchError> {
    // The ICT source is the authored reference too.
    let authored = Authored::bundled_ict()?;
    let ict = &authored.rig;
    let sources = [("Song", song), ("ICT", ict)];
    let mut rows = Vec::new();
    for (name, head, points) in heads {
        for (label, source) in sources {
            let poses = tear_poses(source);
            rows.push(SourceRow {
                source: label.into(),
                case: tear_case(
                    &format!("{label} → {name}"),
                    source,
                    head,
                    points,
                    &poses,
                    Some(&authored),
                    clone,
                    false,
                ),
            });
        }
    }
    let mut fidelity = Vec::new();
    // Both are scored on the FAPs both have, so the medians compare.
    let (song_faps, ict_faps) = (super::skin_faps(song), super::skin_faps(ict));
    let has: Vec<u8> = song_faps
        .into_iter()
        .filter(|f| ict_faps.contains(f))
        .collect();
    for mut case in truths {
        for (label, source) in sources {
            let mut c = super::FidelityCase {
                name: case.name.clone(),
                source_name: label.into(),
                target_name: case.target_name.clone(),
                truth_name: case.truth_name.clone(),
                source: source.clone(),
                target: case.target.clone(),
                target_points: case.target_points.clone(),
                truths: std::mem::take(&mut case.truths),
                best_scale: true,
            };
            let kept: Vec<_> = c
                .truths
                .iter()
                .filter(|t| has.contains(&t.fap))
                .cloned()
                .collect();
            let all = std::mem::replace(&mut c.truths, kept);
            let score = super::score_case(&c, clone);
            let mut r: Vec<f32> = score.faps.iter().map(|f| f.relative).collect();
            r.sort_by(f32::total_cmp);
            fidelity.push((
                case.name.clone(),
                label.to_string(),
                score.faps.iter().map(|f| f.fap).collect(),
                score.median_relative(),
                r.last().copied().unwrap_or(f32::NAN),
            ));
            case.truths = all;
        }
    }
    Ok(SourceComparison {
        rows,
        fidelity,
        amplitudes: authored.amplitudes.clone(),
    })
}

impl fmt::Display for SourceComparison {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "### Sources compared: Song and ICT-FaceKit")?;
        table_head(
            f,
            "| target | source | poses | goal met (against the source alone; every edge) | flipped: target / source (sum) | worst p99.9 ratio (to the nearer reference) | smile: flips, p99.9 | joy 35: flips, p99.9 |",
            "|---|---|---:|---:|---:|---:|---:|---:|",
        )?;
        for r in &self.rows {
            let c = &r.case;
            if let Some(why) = &c.failed {
                writeln!(
                    f,
                    "| {} | {} | cloning failed: {why} | | | | | |",
                    c.name, r.source
                )?;
                continue;
            }
            let met = c.rows.iter().filter(|r| r.meets_goal()).count();
            let met_source = c.rows.iter().filter(|r| r.meets_source()).count();
            let flips: usize = c.rows.iter().map(|r| r.target.flipped).sum();
            let source_flips: usize = c.rows.iter().map(|r| r.source.flipped).sum();
            let worst = c
                .rows
                .iter()
                .map(|r| (r.p999_ratio(), &r.pose))
                .max_by(|a, b| a.0.total_cmp(&b.0));
            let pose = |p: &str| {
                c.rows
                    .iter()
                    .find(|r| r.pose.starts_with(p))
                    .map_or("—".into(), |r| {
                        format!("{}, {:.2}", r.target.flipped, r.target.strain_p999)
                    })
            };
            writeln!(
                f,
                "| {} | {} | {} | {met} ({met_source}; {}) | {flips} / {source_flips} | {:.2} ({}) | {} | {} |",
                c.name,
                r.source,
                c.rows.len(),
                c.met_every_edge,
                worst.map_or(0.0, |w| w.0),
                worst.map_or("", |w| w.1.as_str()),
                pose("smile"),
                pose("joy")
            )?;
        }
        table_head(
            f,
            "| ground truth | source | FAPs scored | median rel. error | max rel. error |",
            "|---|---|---|---:|---:|",
        )?;
        for (case, source, faps, median, max) in &self.fidelity {
            writeln!(
                f,
                "| {case} | {source} | {faps:?} | {:.1} % | {:.1} % |",
                100.0 * median,
                100.0 * max
            )?;
        }
        writeln!(f)?;
        write!(f, "ICT amplitudes (FAP: value playing its shapes in full):")?;
        for a in &self.amplitudes {
            write!(f, " {}: {}", a.fap, a.amplitude)?;
        }
        writeln!(f)?;
        for r in &self.rows {
            if r.case.name.ends_with("ICT-FaceKit neutral") {
                writeln!(f)?;
                write!(
                    f,
                    "{}",
                    TearCase {
                        detail: true,
                        ..clone_case(&r.case)
                    }
                )?;
            }
        }
        Ok(())
    }
}

fn clone_case(c: &TearCase) -> TearCase {
    TearCase {
        name: c.name.clone(),
        vertices: c.vertices,
        rows: c.rows.clone(),
        failed: c.failed.clone(),
        met_every_edge: c.met_every_edge,
        detail: c.detail,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn metrics(flipped: usize, strain_p999: f32) -> TearMetrics {
        TearMetrics {
            flipped,
            strain_p999,
            ..Default::default()
        }
    }

    #[test]
    fn a_pose_meets_the_goal_within_either_reference_and_fails_beyond_both() {
        let row = |target, source, authored| TearRow {
            pose: "p".into(),
            target,
            source,
            authored,
        };
        // Within the source's field alone.
        assert!(row(metrics(2, 1.4), metrics(2, 1.0), Some(metrics(0, 0.1))).meets_goal());
        // Within the authored shape alone: more flips than the coarse source, fewer than ICT's.
        let r = row(metrics(20, 1.0), metrics(3, 1.0), Some(metrics(30, 0.9)));
        assert!(r.meets_goal() && !r.meets_source());
        // Too rough for both: flips past one, strain past the other.
        assert!(!row(metrics(20, 1.0), metrics(3, 1.0), Some(metrics(30, 0.6))).meets_goal());
        // No authored shape: the source decides.
        assert!(!row(metrics(4, 1.0), metrics(3, 1.0), None).meets_goal());
        assert!(row(metrics(3, 1.5), metrics(3, 1.0), None).meets_goal());
    }
}
