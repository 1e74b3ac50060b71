//! Cloning a source head's FATs onto a target head: Vila Mani & Ostermann, "Cloning of MPEG-4
//! Face Models", the steps one function each.
//!
//! (1) fit F: target → source with F(T_i) = S_i and G: source → target with G(S_i) = T_i over
//! the feature points both heads have; (2) map each target skin vertex into source space with
//! F; (3) take the closest point on the source skin (barycentric, through parry3d's BVH);
//! (4) displace it by the source FATs for a FAP amplitude; (5) map back with G; (6) the
//! target's entry is that motion per FAP unit, in the target's own FAPU. The paper takes
//! G(displaced) − target vertex literally; since G(F(T)) ≠ T once the point was projected onto
//! the source surface, that carries a bias that swamps small motions, so faplay offers
//! G(displaced) − G(undisplaced) ([`Motion::Difference`]) too. The default skips (5): the
//! source's motion per source FAPU becomes the target's per target FAPU
//! ([`Motion::Transported`]), since G's Jacobian between the feature points of two different
//! people carried each FAP's motion askew (issue 15).
//!
//! [`Motion::Difference`]: super::Motion::Difference
//! [`Motion::Transported`]: super::Motion::Transported

use super::clone_error::CloneError;
use super::clone_memo::CloneMemo;
use super::clone_tables::{Carry, clone_tables, merge_tables, rows_of_vertices};
use super::correspond::correspond;
use super::feature_pairs::{feature_pairs, target_fapu};
use super::fit_head_frames::fit_head_frames;
use super::fit_mapping::fit_mapping;
use super::options::{CloneOptions, Motion};
use super::smooth_jumps::smooth_jumps;
use crate::fat::{self, Fat};
use crate::head::{FeaturePoints, Head, Label};
use crate::progress::Progress;
use std::time::{Duration, Instant};

/// What FATs are cloned from: a head, its tables and its feature points.
#[derive(Debug, Clone, Copy)]
pub struct CloneSource<'a> {
    pub head: &'a Head,
    pub fat: &'a Fat,
    pub feature_points: &'a FeaturePoints,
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

/// The stages [`clone_fat`] reports, in order.
pub const CLONE_STAGES: [&str; 5] = [
    "feature points",
    "fit F and G",
    "correspondence",
    "displacements",
    "rigid parts",
];

/// Clones every source-skin FAT onto the target's skin, then adds the target's rigid parts
/// (eyeballs about their own centres, lower teeth with the chin, head rotation). Reports
/// `progress` before the first of [`CLONE_STAGES`] and as each ends (correspondence dominates
/// on dense heads).
pub fn clone_fat(
    source: &CloneSource<'_>,
    target: &Head,
    target_points: &FeaturePoints,
    options: &CloneOptions,
    progress: &dyn Fn(Progress),
) -> Result<(Fat, CloneReport), CloneError> {
    let memo = CloneMemo::default();
    clone_fat_with(source, target, target_points, options, progress, &memo)
}

/// [`clone_fat`] with what earlier clones of the same source onto the same target left in
/// `memo` (the result is the same; see `clone_memo.rs`).
pub(super) fn clone_fat_with(
    source: &CloneSource<'_>,
    target: &Head,
    target_points: &FeaturePoints,
    options: &CloneOptions,
    progress: &dyn Fn(Progress),
    memo: &CloneMemo,
) -> Result<(Fat, CloneReport), CloneError> {
    let report_progress = |done: usize| {
        progress(Progress {
            task: "cloning FATs",
            // The stage that runs next; the last one once all are done.
            stage: CLONE_STAGES[done.min(CLONE_STAGES.len() - 1)],
            done: done as u64,
            total: CLONE_STAGES.len() as u64,
        })
    };
    report_progress(0);
    let mut report = CloneReport::default();
    let mut stage = Instant::now();
    let mut lap = |report: &mut CloneReport| {
        report
            .stages
            .push((CLONE_STAGES[report.stages.len()], stage.elapsed()));
        stage = Instant::now();
        report_progress(report.stages.len());
    };
    let target_skin = target_points.skin_mesh(target);
    if target.meshes[target_skin].triangles.is_empty() {
        return Err(CloneError::NoSkin { which: "target" });
    }
    let source_skin = source.feature_points.skin_mesh(source.head);
    let found = feature_pairs(source, source_skin, target, target_points)?;
    let (fapu_t, note) = target_fapu(target, &found)?;
    // The target's points less the implausible ones, from here on.
    let tfp = &found.target_points;
    let pairs = found.pairs.clone();
    (report.dropped, report.warnings) = (found.dropped.clone(), found.warnings.clone());
    report.warnings.extend(note);
    report.pairs = pairs.iter().map(|p| p.label).collect();
    lap(&mut report);
    let (s_sp, t_sp): (Vec<_>, Vec<_>) = pairs.iter().map(|p| (p.source, p.target)).unzip();
    let (s_pts, t_pts): (Vec<_>, Vec<_>) = pairs.iter().map(|p| (p.s, p.t)).unzip();
    let (f, w_f) = fit_mapping(
        "F (target → source)",
        options,
        target,
        target_skin,
        &t_sp,
        &s_pts,
    )?;
    // G carries the motion only through it (`Motion::Difference`, `Motion::Literal`).
    let (g, w_g) = match options.motion {
        Motion::Transported => (None, None),
        Motion::Difference | Motion::Literal => {
            let (g, w) = fit_mapping(
                "G (source → target)",
                options,
                source.head,
                source_skin,
                &s_sp,
                &t_pts,
            )?;
            (Some(g), w)
        }
    };
    report.warnings.extend(w_f.into_iter().chain(w_g));
    lap(&mut report);
    let (parts, w) = correspond(
        source,
        source_skin,
        target,
        tfp,
        target_skin,
        &pairs,
        &f,
        options.fit_surface,
        memo,
    )?;
    report.warnings.extend(w);
    lap(&mut report);
    let rows_of = memo
        .source_rows
        .get((), || rows_of_vertices(source.head, source.fat));
    let carry = match (&g, options.motion) {
        (Some(g), Motion::Literal) => Carry::ThroughG { g, literal: true },
        (Some(g), _) => Carry::ThroughG { g, literal: false },
        (None, _) => Carry::PerFapu(fit_head_frames(&s_pts, &t_pts)),
    };
    let meshes = parts
        .iter()
        .flat_map(|part| clone_tables(part, source, target, &carry, fapu_t, &rows_of))
        .collect();
    let mut out = Fat {
        fapu: fapu_t,
        meshes: merge_tables(meshes),
        transforms: Vec::new(),
    };
    if options.smooth_jumps || options.unfold {
        if let Some(part) = parts.iter().find(|p| p.target_mesh == target_skin) {
            smooth_jumps(
                &mut out.meshes,
                options,
                source,
                source_skin,
                target,
                tfp,
                target_skin,
                &part.anchors,
                fapu_t,
                memo,
            );
        }
    }
    lap(&mut report);
    let (_, w) = fat::add_rigid_parts(&mut out, target, tfp, target_skin);
    report.warnings.extend(w);
    lap(&mut report);
    Ok((out, report))
}
