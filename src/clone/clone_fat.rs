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
use super::feature_pairs::{FeaturePairs, Pair, feature_pairs, target_fapu};
use super::fit_head_frames::fit_head_frames;
use super::fit_mapping::{Mapping, fit_mapping};
use super::options::{CloneOptions, Motion};
use super::smooth_jumps::smooth_jumps;
use crate::fat::{self, Fat};
use crate::head::{FeaturePoints, Head, Label, SurfacePoint};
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

/// Where each target skin vertex reads the source's motion: steps (1)–(3) of [`clone_fat`]
/// with the same `options` (F, its smoothing, the lip sides, the surface fit), stopping before
/// any table is read. One entry per vertex of the target's skin mesh
/// (`target_points.skin_mesh(target)`); `None` for a vertex that takes no motion. The points
/// may lie on other source meshes than its skin (ICT's one mesh holds face, teeth and gums).
/// With a source and target of one topology, each point against the source's own vertex of
/// the same index is how far the correspondence lands from the truth (`faplay bench clone`).
pub fn skin_correspondence(
    source: &CloneSource<'_>,
    target: &Head,
    target_points: &FeaturePoints,
    options: &CloneOptions,
) -> Result<Vec<Option<SurfacePoint>>, CloneError> {
    let (source_skin, target_skin, found) = skins_and_pairs(source, target, target_points)?;
    let (f, _) = fit_f(options, target, target_skin, &found.pairs)?;
    let (parts, _) = correspond(
        source,
        source_skin,
        target,
        &found.target_points,
        target_skin,
        &found.pairs,
        &f,
        options.fit_surface,
        &CloneMemo::default(),
    )?;
    let vertices = target.meshes[target_skin].positions.len();
    Ok(parts
        .into_iter()
        .find(|p| p.target_mesh == target_skin)
        .map_or(vec![None; vertices], |part| {
            part.anchors.iter().map(|a| a.map(|a| a.point)).collect()
        }))
}

/// The source's and the target's skin meshes, and the feature points both heads have.
fn skins_and_pairs(
    source: &CloneSource<'_>,
    target: &Head,
    target_points: &FeaturePoints,
) -> Result<(usize, usize, FeaturePairs), CloneError> {
    let target_skin = target_points.skin_mesh(target);
    if target.meshes[target_skin].triangles.is_empty() {
        return Err(CloneError::NoSkin { which: "target" });
    }
    let source_skin = source.feature_points.skin_mesh(source.head);
    let found = feature_pairs(source, source_skin, target, target_points)?;
    Ok((source_skin, target_skin, found))
}

/// Step (1)'s F: target → source, through the pairs' points.
fn fit_f(
    options: &CloneOptions,
    target: &Head,
    target_skin: usize,
    pairs: &[Pair],
) -> Result<(Mapping, Option<String>), CloneError> {
    let (t_sp, s_pts): (Vec<_>, Vec<_>) = pairs.iter().map(|p| (p.target, p.s)).unzip();
    fit_mapping(
        "F (target → source)",
        options,
        target,
        target_skin,
        &t_sp,
        &s_pts,
    )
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
    let (source_skin, target_skin, found) = skins_and_pairs(source, target, target_points)?;
    let (fapu_t, note) = target_fapu(target, &found)?;
    // The target's points less the implausible ones, from here on.
    let tfp = &found.target_points;
    let pairs = found.pairs.clone();
    (report.dropped, report.warnings) = (found.dropped.clone(), found.warnings.clone());
    report.warnings.extend(note);
    report.pairs = pairs.iter().map(|p| p.label).collect();
    lap(&mut report);
    let (s_sp, t_pts): (Vec<_>, Vec<_>) = pairs.iter().map(|p| (p.source, p.t)).unzip();
    let s_pts: Vec<_> = pairs.iter().map(|p| p.s).collect();
    let (f, w_f) = fit_f(options, target, target_skin, &pairs)?;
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

#[cfg(test)]
mod tests {
    use super::super::test_face::{face, unit_fat};
    use super::*;
    use glam::{Quat, Vec3};

    #[test]
    fn a_turned_scaled_and_moved_copy_reads_each_vertex_at_its_own_place() {
        let (head, fp) = face(&[]);
        let fat = unit_fat(Vec::new());
        // F's affine part reproduces a similarity exactly, so every vertex of the copy lands on
        // its own vertex; a bent F or a wrong closest point would move it.
        let target_from_source =
            |p: Vec3| Quat::from_rotation_y(0.3) * (1.7 * p) + Vec3::new(3.0, -2.0, 0.5);
        let mut target = head.clone();
        for p in &mut target.meshes[0].positions {
            *p = target_from_source(*p);
        }
        let source = CloneSource {
            head: &head,
            fat: &fat,
            feature_points: &fp,
        };
        let points = skin_correspondence(&source, &target, &fp, &CloneOptions::default()).unwrap();
        let positions = head.meshes[0].head_positions();
        assert_eq!(points.len(), positions.len());
        let tolerance = 1e-4 * head.diagonal();
        for (v, p) in points.iter().enumerate() {
            let p = p.unwrap_or_else(|| panic!("vertex {v} takes no motion"));
            let off = p.position(&head).distance(positions[v]);
            assert!(off < tolerance, "vertex {v} lands {off} off");
        }
    }
}
