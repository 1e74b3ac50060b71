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
use super::clone_tables::{clone_tables, merge_tables, rows_of_vertices};
use super::correspond::correspond;
use super::feature_pairs::{feature_pairs, target_fapu};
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
    let frames = frames_between(&s_pts, &t_pts);
    let meshes = parts
        .iter()
        .flat_map(|part| {
            clone_tables(
                part,
                source,
                target,
                g.as_ref(),
                frames,
                fapu_t,
                options,
                &rows_of,
            )
        })
        .collect();
    let mut out = Fat {
        fapu: fapu_t,
        meshes: merge_tables(meshes),
        transforms: Vec::new(),
    };
    if options.smooth_jumps {
        if let Some(part) = parts.iter().find(|p| p.target_mesh == target_skin) {
            smooth_jumps(
                &mut out.meshes,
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

/// How the source's head frame sits in the target's, for [`Motion::Transported`]: the turn,
/// and the scale of lengths (target over source).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Frames {
    pub target_from_source: glam::Mat3,
    pub scale: f32,
}

/// The similarity that best maps the source's feature points `s` onto the target's `t`
/// (Umeyama 1991; `geometry::fit_similarity`): its scale, and its rotation taken to the
/// nearest of the 24 turns that map axes onto axes when within [`SNAP_FROM`] of it, kept as
/// fitted from [`SNAP_UNTIL`] on, and turned smoothly between the two in between (so moving a
/// point never makes the tables jump). The identity at scale 1 when no similarity fits.
pub(super) fn frames_between(s: &[glam::Vec3], t: &[glam::Vec3]) -> Frames {
    let none = Frames {
        target_from_source: glam::Mat3::IDENTITY,
        scale: 1.0,
    };
    let Some(m) = crate::geometry::fit_similarity(s, t) else {
        return none;
    };
    let m = glam::Mat3::from_mat4(m);
    let scale = m.x_axis.length();
    let fitted = m * (1.0 / scale.max(f32::MIN_POSITIVE));
    if !fitted.is_finite() || !scale.is_finite() || scale <= 0.0 {
        return none;
    }
    let axes = [glam::Vec3::X, glam::Vec3::Y, glam::Vec3::Z];
    let mut best = (f32::MIN, glam::Mat3::IDENTITY);
    // Columns: each source axis onto a signed target axis, all three different, no mirror.
    for (i, j, k) in [
        (0, 1, 2),
        (0, 2, 1),
        (1, 0, 2),
        (1, 2, 0),
        (2, 0, 1),
        (2, 1, 0),
    ] {
        for signs in 0..8 {
            let sign = |b: usize| if signs & (1 << b) == 0 { 1.0 } else { -1.0 };
            let r = glam::Mat3::from_cols(sign(0) * axes[i], sign(1) * axes[j], sign(2) * axes[k]);
            // tr(rᵀ R) = 1 + 2 cos θ, θ the angle between the two turns.
            let score = r.x_axis.dot(fitted.x_axis)
                + r.y_axis.dot(fitted.y_axis)
                + r.z_axis.dot(fitted.z_axis);
            if r.determinant() > 0.0 && score > best.0 {
                best = (score, r);
            }
        }
    }
    let angle = ((best.0 - 1.0) / 2.0).clamp(-1.0, 1.0).acos().to_degrees();
    let w = ((angle - SNAP_FROM) / (SNAP_UNTIL - SNAP_FROM)).clamp(0.0, 1.0);
    let w = w * w * (3.0 - 2.0 * w);
    let (a, b) = (
        glam::Quat::from_mat3(&best.1),
        glam::Quat::from_mat3(&fitted),
    );
    Frames {
        target_from_source: glam::Mat3::from_quat(a.slerp(b, w).normalize()),
        scale,
    }
}

/// Fitted turns within this many degrees of an axis-to-axis turn are taken to be it.
// NOTE: between two people in one head frame the fit itself turns by 2–3° (the ICT
// identities), which turned their cloned motion by as much and doubled its error (1.2–2.7 %
// against 0.8–1.9 % snapped); a head modelled tilted, or in another axis convention (z up,
// facing −y), is turned by more.
const SNAP_FROM: f32 = 10.0;
/// From this many degrees on the fitted turn is kept as it is.
const SNAP_UNTIL: f32 = 20.0;

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{Mat3, Vec3};

    fn points() -> Vec<Vec3> {
        (0..12)
            .map(|i| {
                let t = i as f32;
                Vec3::new((1.3 * t).sin(), (0.7 * t).cos() * 1.5, 0.2 * t - 1.0)
            })
            .collect()
    }

    fn turned(r: Mat3, scale: f32) -> Vec<Vec3> {
        points()
            .iter()
            .map(|&p| scale * (r * p) + Vec3::new(3.0, -1.0, 0.5))
            .collect()
    }

    fn close(a: Mat3, b: Mat3) -> bool {
        (a - b).to_cols_array().iter().all(|x| x.abs() < 1e-4)
    }

    #[test]
    fn the_turn_between_two_heads_snaps_to_axis_conventions_and_keeps_a_real_tilt() {
        let s = points();
        let turn = |r: Mat3, scale: f32| frames_between(&s, &turned(r, scale));
        // Same frame, another scale: no turn, and the scale.
        let same = turn(Mat3::IDENTITY, 2.0);
        assert!(close(same.target_from_source, Mat3::IDENTITY));
        assert!((same.scale - 2.0).abs() < 1e-4);
        // A few degrees, as between two people: taken as no turn.
        let few = Mat3::from_rotation_x(4f32.to_radians());
        assert!(close(turn(few, 1.0).target_from_source, Mat3::IDENTITY));
        // Z up against y up: exactly the quarter turn, however the points scatter about it.
        let z_up = Mat3::from_rotation_x(90f32.to_radians());
        let near_z_up = z_up * Mat3::from_rotation_y(3f32.to_radians());
        assert!(close(turn(near_z_up, 0.5).target_from_source, z_up));
        // A head modelled tilted by 25°: its tilt.
        let tilt = Mat3::from_rotation_y(25f32.to_radians());
        assert!(close(turn(tilt, 1.0).target_from_source, tilt));
        // Between the two, the turn grows with the tilt without a jump.
        let angle_of = |deg: f32| {
            let r = turn(Mat3::from_rotation_y(deg.to_radians()), 1.0).target_from_source;
            glam::Quat::from_mat3(&r)
                .angle_between(glam::Quat::IDENTITY)
                .to_degrees()
        };
        let mut last = 0.0;
        for tenth in 40..=250 {
            let a = angle_of(tenth as f32 / 10.0);
            assert!(
                a >= last - 1e-3 && a - last < 0.6,
                "{} degrees: {a} after {last}",
                tenth as f32 / 10.0
            );
            last = a;
        }
        // No fit (too few points): no turn, scale 1.
        let none = frames_between(&s[..2], &s[..2]);
        assert_eq!((none.target_from_source, none.scale), (Mat3::IDENTITY, 1.0));
    }
}
