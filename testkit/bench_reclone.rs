//! `faplay bench reclone`: how fast the feature-point editor re-clones a head after an edit
//! (`faplay::clone::Recloner`), against a full `clone_fat` of the same points, and that its
//! tables are the full clone's.

use super::BenchError;
use faplay::clone::{CloneOptions, Recloner, clone_fat};
use faplay::fat::Fat;
use faplay::head::{ClosestPoint, FeaturePoints, Label};
use faplay::rig::{self, Rig, RigRequest};
use std::fmt;
use std::path::Path;
use std::time::{Duration, Instant};

/// The points moved, one edit each, in turn: chin, a lip corner, an upper lid, a brow, the
/// nose tip.
const MOVED: [&str; 5] = ["2.1", "8.3", "3.1", "4.1", "9.3"];
/// NOTE: 1 % of ES0 per edit: a drag between two frames of the editor.
const STEP_ES0: f32 = 0.01;

#[derive(Debug, Clone)]
pub struct RecloneEdit {
    pub label: String,
    pub time: Duration,
    /// Per clone stage.
    pub stages: Vec<(&'static str, Duration)>,
}

#[derive(Debug, Clone)]
pub struct RecloneBench {
    pub head: String,
    pub vertices: usize,
    /// The Recloner's first clone (everything built).
    pub first: Duration,
    /// `clone_fat` of the last edit's points, for comparison.
    pub full: Duration,
    pub edits: Vec<RecloneEdit>,
    /// After the last edit: largest difference of any table entry from the full clone's, as
    /// a fraction of the largest entry.
    pub deviation: f32,
}

impl fmt::Display for RecloneBench {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "re-clone after an edit ({}, {} vertices; source: the bundled Song; each edit moves one point {} % of ES0):",
            self.head,
            self.vertices,
            STEP_ES0 * 100.0
        )?;
        writeln!(f, "  first clone (all built)   {:>8.1} ms", ms(self.first))?;
        for e in &self.edits {
            let stages: Vec<String> = e
                .stages
                .iter()
                .map(|(name, t)| format!("{name} {:.1}", ms(*t)))
                .collect();
            writeln!(
                f,
                "  move {:<5}               {:>8.1} ms  ({})",
                e.label,
                ms(e.time),
                stages.join(", ")
            )?;
        }
        let mut t: Vec<f64> = self.edits.iter().map(|e| ms(e.time)).collect();
        t.sort_by(f64::total_cmp);
        let median = t.get(t.len() / 2).copied().unwrap_or(f64::NAN);
        writeln!(
            f,
            "  median edit {median:.1} ms (goal < 100 ms); full clone_fat of the same points {:.1} ms ({:.2}× the edit's time); tables within {:.2e} of the full clone's",
            ms(self.full),
            ms(self.full) / median,
            self.deviation
        )
    }
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

/// Largest entry difference between two clones of one head, as a fraction of the largest
/// entry (tables matched by FAP, mesh and borders; a vertex in one only counts as a difference).
fn deviation(a: &Fat, b: &Fat) -> f32 {
    let mut worst = 0.0f32;
    let mut largest = 0.0f32;
    for t in &a.meshes {
        let other = b.meshes.iter().find(|o| {
            o.fap == t.fap && o.mesh == t.mesh && o.interval_borders == t.interval_borders
        });
        for (i, &v) in t.vertices.iter().enumerate() {
            for (k, d) in t.displacements_of(i).iter().enumerate() {
                largest = largest.max(d.length());
                let e = other
                    .and_then(|o| {
                        o.vertices
                            .binary_search(&v)
                            .ok()
                            .map(|j| o.displacements_of(j)[k])
                    })
                    .unwrap_or_default();
                worst = worst.max(d.distance(e));
            }
        }
    }
    worst / largest.max(f32::MIN_POSITIVE)
}

/// Moves `label` by `step` (model units) along +x then snaps it back onto the surface it was on.
fn moved(rig: &Rig, points: &FeaturePoints, label: &str, step: f32) -> Option<FeaturePoints> {
    let l = Label::parse(label)?;
    let sp = *points.points.get(&l)?;
    let finder = ClosestPoint::new(sp.mesh, &rig.head.meshes[sp.mesh])?;
    let p = sp.position(&rig.head) + glam::Vec3::new(step, 0.5 * step, 0.0);
    let (to, _) = finder.query(p)?;
    let mut out = points.clone();
    out.points.insert(l, to);
    Some(out)
}

const ICT_HEAD: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/assets/ict-facekit/generic_neutral_mesh.obj"
);

/// Runs the edits on `head` (default: the shipped ICT-FaceKit head).
pub fn bench_reclone(head: Option<&Path>) -> Result<RecloneBench, BenchError> {
    let head = head.map_or_else(|| Path::new(ICT_HEAD).to_path_buf(), Path::to_path_buf);
    let request = RigRequest {
        head: Some(head.clone()),
        ..Default::default()
    };
    let target = rig::load_rig(&request, &faplay::progress::no_progress)?;
    let source = rig::load_source(&request, &faplay::progress::no_progress)?;
    let options = CloneOptions::default();
    let mut recloner = Recloner::new(source.clone_source(), &target.head, options);
    let clone_err = |e| BenchError::Options(format!("cloning {}: {e}", head.display()));
    let start = Instant::now();
    recloner
        .reclone(&target.feature_points)
        .map_err(clone_err)?;
    let first = start.elapsed();
    let es0 = target
        .feature_points
        .fapu(&target.head)
        .map_err(|e| BenchError::Options(format!("{}: {e}", head.display())))?
        .es
        * 1024.0;
    let mut points = target.feature_points.clone();
    let mut edits = Vec::new();
    let mut last = None;
    for label in MOVED {
        let Some(next) = moved(&target, &points, label, STEP_ES0 * es0) else {
            continue;
        };
        points = next;
        let start = Instant::now();
        let (fat, report) = recloner.reclone(&points).map_err(clone_err)?;
        edits.push(RecloneEdit {
            label: label.to_string(),
            time: start.elapsed(),
            stages: report.clone.stages.clone(),
        });
        last = Some(fat);
    }
    let start = Instant::now();
    let (full, _) = clone_fat(
        &source.clone_source(),
        &target.head,
        &points,
        &options,
        &|_| {},
    )
    .map_err(clone_err)?;
    let full_time = start.elapsed();
    Ok(RecloneBench {
        head: head.display().to_string(),
        vertices: target.head.vertex_count(),
        first,
        full: full_time,
        deviation: last
            .as_ref()
            .map_or(f32::NAN, |l| deviation(&full, l).max(deviation(l, &full))),
        edits,
    })
}
