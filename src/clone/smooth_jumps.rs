//! Step 7: cloning adds no jump. Where neighbouring target vertices read source points far
//! apart (a target region that F squeezes into a small part of the source, a mouth socket whose
//! midline projects onto either cheek's inside), the cloned field is rougher than the source's
//! at the corresponding places. Such vertices — edge strain (`geometry::tear_metrics`) more than
//! [`ROUGHER`] × the source's at their corresponding point, both at the same FAP value — take
//! the mean of their neighbours for a few rounds, never across a slit (lips, eyelids: their two
//! sides move apart by design) — with `CloneOptions::smooth_jumps`. Then, with
//! `CloneOptions::unfold`, the folds: at the bench's amplitude (positive values), triangles
//! the clone turns over where the source does not fold are smoothed out
//! (`geometry::unfold_displacement`); where a source's own fold lands on more target triangles
//! than it flips on the source, those too. Song → ICT-FaceKit went from 908 flipped triangles
//! over the 52 tear poses to 26 (source: 142), Song → Surrey from 196–320 to 10–51
//! (docs/cloning.md, "Folds taken out").

use super::clone_memo::CloneMemo;
use super::correspond::Anchor;
use super::slit_side::{SlitSides, still_side};
use super::{CloneOptions, CloneSource};
use crate::fat::FaceDefMesh;
use crate::geometry::{
    edge_strains, flipped_triangles, mesh_edges, par_map_tasks, turns_over, unfold_displacement,
    vertex_strain,
};
use crate::head::{FeaturePoints, Head};
use crate::mpeg4::Fapu;
use glam::Vec3;

/// How much rougher than the source a cloned vertex may be before it is smoothed.
pub const ROUGHER: f32 = 1.5;
/// Rounds of neighbour means.
const ROUNDS: usize = 12;

/// The slits of mesh `mesh` of `head` ([`SlitSides::for_cloning`]), its lips' sides as
/// correspondence decided them (kept in `memo`, for the target or the source as `of_target`
/// says): by surface distance near their contact (a closed mouth's contact vertices lie on the
/// line itself).
fn slit_sides(
    of_target: bool,
    points: &FeaturePoints,
    head: &Head,
    mesh: usize,
    memo: &CloneMemo,
) -> SlitSides {
    let lips = memo.lip_sides(of_target, points, head, mesh);
    SlitSides::for_cloning(points, head, mesh, lips)
}

/// Dense per-vertex displacements of interval `k` of `def`, times `unit`.
fn dense(def: &FaceDefMesh, n: usize, k: usize, unit: f32) -> Vec<Vec3> {
    let mut d = vec![Vec3::ZERO; n];
    for (j, &v) in def.vertices.iter().enumerate() {
        d[v as usize] = def.displacements_of(j)[k] * unit;
    }
    d
}

/// What step 7's unfolding reads of the two skins.
struct Unfolding<'a> {
    t_rest: &'a [Vec3],
    t_triangles: &'a [[u32; 3]],
    /// Target neighbours, never across a slit.
    neighbours: &'a [Vec<u32>],
    /// The lip a FAP holds still: it takes motion from itself alone.
    held: &'a [bool],
    anchors: &'a [Option<Anchor>],
    source_skin: usize,
    s_rest: &'a [Vec3],
    s_triangles: &'a [[u32; 3]],
    s_edges: &'a [(u32, u32)],
}

impl Unfolding<'_> {
    /// Takes out of the target's `field` (#V, per unit of `t_scale`) the triangles it folds
    /// at `t_scale` that the source's `s_field` (per unit of `s_scale`, the same FAP value)
    /// does not fold at their corresponding places: cloning adds no fold. Where the source's
    /// own folds land on more target triangles than the source flips (a denser target),
    /// those are taken out too, so the clone has no more flipped triangles than its source.
    fn unfold(&self, field: &mut [Vec3], s_field: &[Vec3], s_scale: f32, t_scale: f32) {
        let scaled = |f: &[Vec3], s: f32| f.iter().map(|d| s * *d).collect::<Vec<Vec3>>();
        if flipped_triangles(self.t_rest, self.t_triangles, &scaled(field, t_scale)) == 0 {
            return;
        }
        let (s_flipped, s_folding) = folding_vertices(
            self.s_rest,
            self.s_triangles,
            self.s_edges,
            &scaled(s_field, s_scale),
        );
        // A target triangle whose corners all read source triangles at a fold: the source's
        // crease (an artist's, or the extrapolation of one), kept where it can be.
        let kept: Vec<bool> = self
            .t_triangles
            .iter()
            .map(|t| {
                t.iter().all(|&v| {
                    self.anchors
                        .get(v as usize)
                        .copied()
                        .flatten()
                        .is_some_and(|a| {
                            a.point.mesh == self.source_skin
                                && self.s_triangles[a.point.triangle as usize]
                                    .iter()
                                    .any(|&c| s_folding[c as usize])
                        })
                })
            })
            .collect();
        let unfold = |field: &mut [Vec3], kept: &[bool]| {
            unfold_displacement(
                self.t_rest,
                self.t_triangles,
                self.neighbours,
                self.held,
                kept,
                t_scale,
                field,
            )
        };
        unfold(field, &kept);
        if flipped_triangles(self.t_rest, self.t_triangles, &scaled(field, t_scale)) > s_flipped {
            unfold(field, &vec![false; kept.len()]);
        }
    }
}

/// How many triangles `scaled` (#V, displacements) flips on `rest`, and per vertex whether it
/// is a corner of one or a neighbour of such a corner.
fn folding_vertices(
    rest: &[Vec3],
    triangles: &[[u32; 3]],
    edges: &[(u32, u32)],
    scaled: &[Vec3],
) -> (usize, Vec<bool>) {
    let mut on = vec![false; rest.len()];
    let mut flipped = 0;
    for t in triangles.iter().filter(|t| {
        turns_over(
            t.map(|i| rest[i as usize]),
            t.map(|i| rest[i as usize] + scaled[i as usize]),
        )
    }) {
        flipped += 1;
        for &v in t {
            on[v as usize] = true;
        }
    }
    let mut out = on.clone();
    for &(a, b) in edges {
        out[a as usize] |= on[b as usize];
        out[b as usize] |= on[a as usize];
    }
    (flipped, out)
}

/// The FAP value at which a clone's folds are taken out: where the source's most-moved vertex
/// moves [`crate::fat::TEAR_FRACTION`] of its head's diagonal (`fat::value_moving`, the tear
/// bench's amplitude: a strong but plausible expression), in FAPU and so the same value on the
/// target.
fn unfold_value(source: &CloneSource<'_>, fap: u8) -> f32 {
    crate::fat::value_moving(source.head, source.fat, fap, crate::fat::TEAR_FRACTION)
}

/// Smooths the target-skin tables of `tables` where they are rougher than the source's and
/// unfolds them, as `options` ask (module docs); `anchors` are the target skin's
/// correspondences. Returns how many (vertex, FAP) entries changed.
pub(super) fn smooth_jumps(
    tables: &mut [FaceDefMesh],
    options: &CloneOptions,
    source: &CloneSource<'_>,
    source_skin: usize,
    target: &Head,
    target_points: &FeaturePoints,
    target_skin: usize,
    anchors: &[Option<Anchor>],
    fapu_t: Fapu,
    memo: &CloneMemo,
) -> usize {
    let smesh = &source.head.meshes[source_skin];
    let s_rest = smesh.head_positions();
    let s_edges = memo
        .edges
        .get((false, source_skin), || mesh_edges(&smesh.triangles));
    // The source's roughness over the same kind of edges as the target's: none across a slit.
    let s_joined = memo.source_joined.get(source_skin, || {
        let slits = slit_sides(false, source.feature_points, source.head, source_skin, memo);
        s_edges
            .iter()
            .copied()
            .filter(|&(a, b)| !slits.apart(a, b))
            .collect()
    });
    let tmesh = &target.meshes[target_skin];
    let t_rest = tmesh.head_positions();
    let t_edges = memo
        .edges
        .get((true, target_skin), || mesh_edges(&tmesh.triangles));
    let n = t_rest.len();
    let mut neighbours: Vec<Vec<u32>> = vec![Vec::new(); n];
    let slits = slit_sides(true, target_points, target, target_skin, memo);
    let lips = slits.lips.as_ref();
    // Edges from lip to lip or lid to lid are cut: neither neighbours nor a measure of
    // roughness, as a jump across a slit is by design. Around the corners a lip still reaches
    // the other through vertices off the lips, so a FAP that moves one lip (4:1, as the
    // bench's bleed) holds the other still: that moved a closed Surrey lower lip by 3 % of
    // FAP 9.
    let t_joined: Vec<(u32, u32)> = t_edges
        .iter()
        .copied()
        .filter(|&(a, b)| !slits.apart(a, b))
        .collect();
    for &(a, b) in &t_joined {
        neighbours[a as usize].push(b);
        neighbours[b as usize].push(a);
    }
    // One table: its new (vertices, displacements) and how many vertices changed, `None` when
    // none did. Tables are independent, so they spread over the cores (`par_map_tasks`).
    let smooth_one = |def: &FaceDefMesh| -> Option<(usize, Vec<u32>, Vec<Vec3>)> {
        let (s_index, sdef) = source
            .fat
            .meshes
            .iter()
            .enumerate()
            .find(|(_, s)| s.mesh == source_skin && s.fap == def.fap)?;
        let (su, tu) = (source.fat.fapu.for_fap(def.fap), fapu_t.for_fap(def.fap));
        // Interval by interval: cloning keeps the source's borders, and a two-sided table (the
        // ICT source's smile and frown) may be smooth on one side and rough on the other.
        let mut rough = vec![false; n];
        // Roughness only matters to the smoothing it selects for.
        let rough_intervals = if options.smooth_jumps {
            def.interval_count().min(sdef.interval_count())
        } else {
            0
        };
        for k in 0..rough_intervals {
            // The source's side depends on the source alone: the same for every clone.
            let source_strain = memo.source_strain.get((s_index, k), || {
                let sd = dense(sdef, s_rest.len(), k, su);
                let s_strain = vertex_strain(
                    s_rest.len(),
                    &s_joined,
                    &edge_strains(&s_rest, &s_joined, &sd),
                );
                let floor = 0.01 * s_strain.iter().fold(0.0f32, |a, &b| a.max(b));
                (s_strain, floor)
            });
            let (s_strain, floor) = (&source_strain.0, source_strain.1);
            let td = dense(def, n, k, tu);
            let t_strain = vertex_strain(n, &t_joined, &edge_strains(&t_rest, &t_joined, &td));
            for (v, r) in rough.iter_mut().enumerate() {
                let Some(a) = anchors.get(v).copied().flatten() else {
                    continue;
                };
                if a.point.mesh != source_skin {
                    continue;
                }
                let here = smesh.triangles[a.point.triangle as usize]
                    .iter()
                    .map(|&c| s_strain[c as usize])
                    .fold(0.0f32, f32::max);
                *r |= t_strain[v] > ROUGHER * here + floor;
            }
        }
        // Which lip a FAP holds still is read off its last (positive) interval.
        let td = dense(def, n, def.interval_count() - 1, tu);
        // The rough vertices and their neighbours move; the rest, and a still lip, hold.
        let still = lips.and_then(|s| still_side(s, &td)).map(|(side, _)| side);
        let mut moving: Vec<usize> = Vec::new();
        let held: Vec<bool> = (0..n)
            .map(|v| still.is_some_and(|side| lips.as_ref().is_some_and(|s| s[v] == side)))
            .collect();
        let mut mark = held.clone();
        for v in (0..n).filter(|&v| rough[v]) {
            for w in std::iter::once(v as u32).chain(neighbours[v].iter().copied()) {
                if !mark[w as usize] {
                    mark[w as usize] = true;
                    moving.push(w as usize);
                }
            }
        }
        let unfold_at = options.unfold.then(|| unfold_value(source, def.fap));
        if moving.is_empty() && unfold_at.is_none() {
            return None;
        }
        let k_count = def.interval_count();
        let mut fields: Vec<Vec<Vec3>> = (0..k_count).map(|k| dense(def, n, k, 1.0)).collect();
        let before = fields.clone();
        for field in fields.iter_mut().filter(|_| !moving.is_empty()) {
            for _ in 0..ROUNDS {
                let next: Vec<Vec3> = moving
                    .iter()
                    .map(|&v| {
                        let nb = &neighbours[v];
                        if nb.is_empty() {
                            return field[v];
                        }
                        let mean =
                            nb.iter().map(|&w| field[w as usize]).sum::<Vec3>() / nb.len() as f32;
                        0.5 * (field[v] + mean)
                    })
                    .collect();
                for (&v, d) in moving.iter().zip(next) {
                    field[v] = d;
                }
            }
        }
        if let Some(value) = unfold_at {
            let unfolding = Unfolding {
                t_rest: &t_rest,
                t_triangles: &tmesh.triangles,
                neighbours: &neighbours,
                held: &held,
                anchors,
                source_skin,
                s_rest: &s_rest,
                s_triangles: &smesh.triangles,
                s_edges: &s_edges,
            };
            for (k, field) in fields.iter_mut().enumerate() {
                // Positive values only, each interval at the share of the value it plays
                // (`fat::interval_weight`). Unfolding the negative side too (bidirectional
                // FAPs, ISO/IEC 14496-2 Annex C) cost more than it took out where a truth
                // measures it (measured before the still lip was held): Song's warped heads'
                // median 17.9/17.3 % → 24.9/18.0 % and lip bleed 2.9 → 5.5 %; taking out the
                // source's own folds there as well (a brow lowered into the eye) moved ICT's
                // identities' FAP 31 from 1.1 % to 5.8 %.
                let share = crate::fat::interval_weight(&def.interval_borders, k, value);
                if share > 0.0 {
                    let sk = k.min(sdef.interval_count() - 1);
                    let s_share = crate::fat::interval_weight(&sdef.interval_borders, sk, value);
                    let s_field = dense(sdef, s_rest.len(), sk, 1.0);
                    unfolding.unfold(field, &s_field, s_share * su, share * tu);
                }
            }
        }
        let changed = (0..n)
            .filter(|&v| fields.iter().zip(&before).any(|(f, b)| f[v] != b[v]))
            .count();
        if changed == 0 {
            return None;
        }
        let (mut vertices, mut displacements) = (Vec::new(), Vec::new());
        for v in 0..n {
            if fields.iter().any(|f| f[v] != Vec3::ZERO) {
                vertices.push(v as u32);
                displacements.extend(fields.iter().map(|f| f[v]));
            }
        }
        Some((changed, vertices, displacements))
    };
    let on_skin: Vec<usize> = (0..tables.len())
        .filter(|&i| tables[i].mesh == target_skin)
        .collect();
    let smoothed = par_map_tasks(on_skin.len(), |k| smooth_one(&tables[on_skin[k]]));
    let mut changed = 0;
    for (&i, result) in on_skin.iter().zip(smoothed) {
        if let Some((count, vertices, displacements)) = result {
            changed += count;
            tables[i].vertices = vertices;
            tables[i].displacements = displacements;
        }
    }
    changed
}
