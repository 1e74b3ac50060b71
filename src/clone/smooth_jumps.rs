//! Step 7: cloning adds no jump. Where neighbouring target vertices read source points far
//! apart (a target region that F squeezes into a small part of the source, a mouth socket whose
//! midline projects onto either cheek's inside), the cloned field is rougher than the source's
//! at the corresponding places. Such vertices — edge strain (`geometry::tear_metrics`) more than
//! [`ROUGHER`] × the source's at their corresponding point, both at the same FAP value — take
//! the mean of their neighbours for a few rounds, never across a slit (lips, eyelids: their two
//! sides move apart by design).

use super::CloneSource;
use super::clone_memo::CloneMemo;
use super::correspond::Anchor;
use super::slit_side::{Slit, SlitSide, still_side};
use crate::fat::FaceDefMesh;
use crate::geometry::{edge_strains, mesh_edges, vertex_strain};
use crate::head::{FeaturePoints, Head, Label};
use crate::mpeg4::Fapu;
use glam::Vec3;
use std::sync::Arc;

/// How much rougher than the source a cloned vertex may be before it is smoothed.
pub const ROUGHER: f32 = 1.5;
/// Rounds of neighbour means.
const ROUNDS: usize = 12;

/// Per vertex, its side of the lips (by surface distance near their contact, as
/// correspondence decides them: a closed mouth's contact vertices lie on the line itself) and
/// of each eye's line, those the target has.
fn slit_sides(
    points: &FeaturePoints,
    head: &Head,
    mesh: usize,
    memo: &CloneMemo,
) -> (Option<Arc<Vec<SlitSide>>>, Vec<Vec<SlitSide>>) {
    let rest = head.meshes[mesh].head_positions();
    let at = |l: &str| Label::parse(l).and_then(|l| points.points.get(&l).copied());
    let lips = Slit::lips(points, head).map(|lips| {
        memo.target_lip_sides
            .get((lips, mesh, at("2.2"), at("2.3")), || {
                lips.vertex_sides(points, head, mesh)
            })
    });
    let eyes = [
        (["3.11", "3.7"], ["3.1", "3.3"]),
        (["3.12", "3.8"], ["3.2", "3.4"]),
    ]
    .into_iter()
    .filter_map(|(corners, centres)| Slit::through(points, head, corners, centres))
    .map(|s| rest.iter().map(|&p| s.side(p)).collect())
    .collect();
    (lips, eyes)
}

/// Dense per-vertex displacements of interval `k` of `def`, times `unit`.
fn dense(def: &FaceDefMesh, n: usize, k: usize, unit: f32) -> Vec<Vec3> {
    let mut d = vec![Vec3::ZERO; n];
    for (j, &v) in def.vertices.iter().enumerate() {
        d[v as usize] = def.displacements_of(j)[k] * unit;
    }
    d
}

/// Smooths the target-skin tables of `tables` where they are rougher than the source's
/// (module docs); `anchors` are the target skin's correspondences. Returns how many
/// (vertex, FAP) entries were smoothed.
pub(super) fn smooth_jumps(
    tables: &mut [FaceDefMesh],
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
    let tmesh = &target.meshes[target_skin];
    let t_rest = tmesh.head_positions();
    let t_edges = memo
        .edges
        .get((true, target_skin), || mesh_edges(&tmesh.triangles));
    let n = t_rest.len();
    let mut neighbours: Vec<Vec<u32>> = vec![Vec::new(); n];
    let (lips, eyes) = slit_sides(target_points, target, target_skin, memo);
    // Edges from lip to lip or lid to lid are cut. Around the corners a lip still reaches the
    // other through vertices off the lips, so a FAP that moves one lip (4:1, as the bench's
    // bleed) holds the other still: that moved a closed Surrey lower lip by 3 % of FAP 9.
    let cut = |s: &[SlitSide], a: usize, b: usize| {
        matches!(
            (s[a], s[b]),
            (SlitSide::Upper, SlitSide::Lower) | (SlitSide::Lower, SlitSide::Upper)
        )
    };
    let across = |a: usize, b: usize| {
        lips.as_ref().is_some_and(|s| cut(s, a, b)) || eyes.iter().any(|s| cut(s, a, b))
    };
    for &(a, b) in t_edges.iter() {
        if !across(a as usize, b as usize) {
            neighbours[a as usize].push(b);
            neighbours[b as usize].push(a);
        }
    }
    let mut smoothed = 0;
    for def in tables.iter_mut().filter(|d| d.mesh == target_skin) {
        let Some((s_index, sdef)) = source
            .fat
            .meshes
            .iter()
            .enumerate()
            .find(|(_, s)| s.mesh == source_skin && s.fap == def.fap)
        else {
            continue;
        };
        let (su, tu) = (source.fat.fapu.for_fap(def.fap), fapu_t.for_fap(def.fap));
        // Interval by interval: cloning keeps the source's borders, and a two-sided table (the
        // ICT source's smile and frown) may be smooth on one side and rough on the other.
        let mut rough = vec![false; n];
        for k in 0..def.interval_count().min(sdef.interval_count()) {
            // The source's side depends on the source alone: the same for every clone.
            let source_strain = memo.source_strain.get((s_index, k), || {
                let sd = dense(sdef, s_rest.len(), k, su);
                let s_strain = vertex_strain(
                    s_rest.len(),
                    &s_edges,
                    &edge_strains(&s_rest, &s_edges, &sd),
                );
                let floor = 0.01 * s_strain.iter().fold(0.0f32, |a, &b| a.max(b));
                (s_strain, floor)
            });
            let (s_strain, floor) = (&source_strain.0, source_strain.1);
            let td = dense(def, n, k, tu);
            let t_strain = vertex_strain(n, &t_edges, &edge_strains(&t_rest, &t_edges, &td));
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
        let still = lips
            .as_ref()
            .and_then(|s| still_side(s, &td))
            .map(|(side, _)| side);
        let mut moving: Vec<usize> = Vec::new();
        let mut mark: Vec<bool> = (0..n)
            .map(|v| still.is_some_and(|side| lips.as_ref().is_some_and(|s| s[v] == side)))
            .collect();
        for v in (0..n).filter(|&v| rough[v]) {
            for w in std::iter::once(v as u32).chain(neighbours[v].iter().copied()) {
                if !mark[w as usize] {
                    mark[w as usize] = true;
                    moving.push(w as usize);
                }
            }
        }
        if moving.is_empty() {
            continue;
        }
        smoothed += moving.len();
        let k_count = def.interval_count();
        let mut fields: Vec<Vec<Vec3>> = (0..k_count).map(|k| dense(def, n, k, 1.0)).collect();
        for field in &mut fields {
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
        let (mut vertices, mut displacements) = (Vec::new(), Vec::new());
        for v in 0..n {
            if fields.iter().any(|f| f[v] != Vec3::ZERO) {
                vertices.push(v as u32);
                displacements.extend(fields.iter().map(|f| f[v]));
            }
        }
        def.vertices = vertices;
        def.displacements = displacements;
    }
    smoothed
}
