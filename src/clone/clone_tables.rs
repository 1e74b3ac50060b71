//! Steps 4-6: displace each corresponding source point by the source's table, map it back
//! with G, and read the target's motion per target FAPU; then join the tables per mesh.

use super::CloneSource;
use super::correspond::{Anchor, Correspondence};
use super::fit_head_frames::HeadFrames;
use super::fit_mapping::Mapping;
use crate::fat::{FaceDefMesh, Fat, interval_weight};
use crate::geometry::par_map;
use crate::head::Head;
use crate::mpeg4::Fapu;
use glam::Vec3;
use std::collections::BTreeMap;

/// The FAP-value spans a table's intervals are sampled over: its borders, the outer intervals
/// 1024 FAP units long, so a piecewise table keeps its shape.
fn interval_spans(def: &FaceDefMesh) -> Vec<(f32, f32)> {
    let n = def.interval_count();
    (0..n)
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
        .collect()
}

/// How the source's motion at a corresponding point becomes the target's (`Motion`).
pub(super) enum Carry<'a> {
    /// Per FAPU, turned from the source's head frame to the target's
    /// ([`Motion::Transported`](super::Motion::Transported)).
    PerFapu(HeadFrames),
    /// Through G: G(displaced) − G(undisplaced), or with `literal` G(displaced) − the target
    /// vertex ([`Motion::Difference`](super::Motion::Difference),
    /// [`Motion::Literal`](super::Motion::Literal)).
    ThroughG { g: &'a Mapping, literal: bool },
}

/// What the source tables are cloned with.
struct TableInputs<'a> {
    source: &'a CloneSource<'a>,
    carry: &'a Carry<'a>,
    fapu_t: Fapu,
    /// The target mesh's rest positions (head frame), for a literal [`Carry::ThroughG`].
    target_rest: &'a [Vec3],
    /// Per source mesh, per vertex: the (table, row) pairs that move it.
    rows_of: &'a [Vec<Vec<(u32, u32)>>],
    /// Per source table, [`interval_spans`].
    spans: Vec<Vec<(f32, f32)>>,
}

/// Per source mesh, per vertex, the (table of `fat`, row) pairs that move it: each anchor finds
/// the tables of its triangle's corners without searching every table.
pub(super) fn rows_of_vertices(head: &Head, fat: &Fat) -> Vec<Vec<Vec<(u32, u32)>>> {
    let mut rows: Vec<Vec<Vec<(u32, u32)>>> = head
        .meshes
        .iter()
        .map(|m| vec![Vec::new(); m.positions.len()])
        .collect();
    for (t, def) in fat.meshes.iter().enumerate() {
        for (i, &v) in def.vertices.iter().enumerate() {
            if let Some(slot) = rows.get_mut(def.mesh).and_then(|m| m.get_mut(v as usize)) {
                slot.push((t as u32, i as u32));
            }
        }
    }
    rows
}

/// Whether FAP `fap`'s unit is a length of the face (ES, ENS, MNS, MW, IRISD), not an angle
/// (AU) nor a head's own weight channel.
fn is_length(fap: u8) -> bool {
    // A length unit is the distance between two feature points; AU and weights have none.
    crate::mpeg4::Channel::of(fap).is_none_or(|c| !c.is_weight())
        && crate::mpeg4::fap(fap)
            .and_then(|f| f.fapu)
            .is_some_and(|k| k.defining_points().is_some())
}

/// Steps 4-6 for one target vertex `v` and its anchor `a`: for every source table moving a
/// corner of the anchor's triangle (in table order), the motion per target FAPU on each
/// interval; tables that leave the anchor still, or give a non-finite row, give none.
fn vertex_rows(v: usize, a: &Anchor, inputs: &TableInputs<'_>) -> Vec<(u32, Vec<Vec3>)> {
    let source = inputs.source;
    let tri = source.head.meshes[a.point.mesh].triangles[a.point.triangle as usize];
    // Source displacements at the corresponding point, per table and interval (model units /
    // FAPU), summed over the corners in order.
    let mut d: BTreeMap<u32, Vec<Vec3>> = BTreeMap::new();
    for (c, &corner) in tri.iter().enumerate() {
        for &(t, i) in &inputs.rows_of[a.point.mesh][corner as usize] {
            let def = &source.fat.meshes[t as usize];
            let rows = def.displacements_of(i as usize);
            let acc = d.entry(t).or_insert_with(|| vec![Vec3::ZERO; rows.len()]);
            for (k, dk) in rows.iter().enumerate() {
                acc[k] += a.point.barycentric[c] * *dk;
            }
        }
    }
    let g_at = |g: &Mapping, motion: Vec3| g.eval(source.head, &a.on_skin, a.offset + motion);
    // G(undisplaced), once per vertex across its tables.
    let mut g_rest: Option<Vec3> = None;
    let mut out = Vec::new();
    for (t, d) in d {
        if d.iter().all(|x| *x == Vec3::ZERO) {
            continue;
        }
        let def = &source.fat.meshes[t as usize];
        let (su, tu) = (
            source.fat.fapu.for_fap(def.fap),
            inputs.fapu_t.for_fap(def.fap),
        );
        let motion_at = |value: f32| -> Vec3 {
            d.iter()
                .enumerate()
                .map(|(k, dk)| interval_weight(&def.interval_borders, k, value) * su * *dk)
                .sum()
        };
        let mut row = Vec::with_capacity(d.len());
        let (g, literal) = match *inputs.carry {
            // The source's motion per its own FAPU, turned into the target's frame, is the
            // target's per its FAPU: no G.
            Carry::PerFapu(frames) => {
                // A channel whose unit is no length (an angle in AU, a viseme's weight) has the
                // same unit on both heads, so its motion scales with the heads' sizes.
                let k = if is_length(def.fap) {
                    1.0
                } else {
                    frames.scale
                };
                row.extend(d.iter().map(|dk| k * (frames.target_from_source * *dk)));
                if row.iter().all(|r| r.is_finite()) {
                    out.push((t, row));
                }
                continue;
            }
            Carry::ThroughG { g, literal } => (g, literal),
        };
        let rest = if literal {
            inputs.target_rest[v]
        } else {
            *g_rest.get_or_insert_with(|| g_at(g, Vec3::ZERO))
        };
        for &(lo, hi) in &inputs.spans[t as usize] {
            let pa = if lo == 0.0 {
                rest
            } else {
                g_at(g, motion_at(lo))
            };
            let pb = g_at(g, motion_at(hi));
            row.push((pb - pa) / ((hi - lo) * tu));
        }
        // A non-finite row (a degenerate fit far from every feature point) is no motion.
        if row.iter().all(|r| r.is_finite()) {
            out.push((t, row));
        }
    }
    out
}

/// Steps 4-6 for every source table its anchors lie on: displace each anchor's point by the
/// table at the interval borders, map back with G, and express the motion per target FAPU.
/// Tables in source-table order, vertices in increasing order; `rows_of` from
/// [`rows_of_vertices`] of the source.
pub(super) fn clone_tables(
    part: &Correspondence,
    source: &CloneSource<'_>,
    target: &Head,
    carry: &Carry<'_>,
    fapu_t: Fapu,
    rows_of: &[Vec<Vec<(u32, u32)>>],
) -> Vec<FaceDefMesh> {
    let tmesh = &target.meshes[part.target_mesh];
    let target_rest = tmesh.head_positions();
    let inputs = TableInputs {
        source,
        carry,
        fapu_t,
        target_rest: &target_rest,
        rows_of,
        spans: source.fat.meshes.iter().map(interval_spans).collect(),
    };
    // Vertices are independent: one G evaluation per interval end each, the dominant cost.
    let per_vertex = par_map(part.anchors.len(), |v| match &part.anchors[v] {
        Some(a) => vertex_rows(v, a, &inputs),
        None => Vec::new(),
    });
    let defs = &source.fat.meshes;
    let mut tables: Vec<(Vec<u32>, Vec<Vec3>)> = vec![(Vec::new(), Vec::new()); defs.len()];
    for (v, rows) in per_vertex.into_iter().enumerate() {
        for (t, row) in rows {
            let (vertices, displacements) = &mut tables[t as usize];
            vertices.push(v as u32);
            displacements.extend(row);
        }
    }
    defs.iter()
        .zip(tables)
        .filter(|(_, (vertices, _))| !vertices.is_empty())
        .map(|(def, (vertices, displacements))| FaceDefMesh {
            fap: def.fap,
            mesh: part.target_mesh,
            interval_borders: def.interval_borders.clone(),
            vertices,
            displacements,
        })
        .collect()
}

/// One table per (FAP, mesh, interval borders): the parts of a target mesh cloned from
/// several source meshes are joined, vertices in increasing order (as lookups expect).
pub(super) fn merge_tables(tables: Vec<FaceDefMesh>) -> Vec<FaceDefMesh> {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lengths_are_told_from_angles_and_weights() {
        // MPEG-4 table: open_jaw in MNS, raise_l_cornerlip in MNS, eyeball yaw and head pitch in AU.
        assert!(is_length(3) && is_length(12) && is_length(31));
        assert!(!is_length(23) && !is_length(48));
        // Visemes and expressions (FAPs 1 and 2) are no lengths either.
        assert!(!is_length(1) && !is_length(2));
    }

    fn table(fap: u8, mesh: usize, borders: &[f32], rows: &[(u32, f32)]) -> FaceDefMesh {
        let n = borders.len() + 1;
        FaceDefMesh {
            fap,
            mesh,
            interval_borders: borders.to_vec(),
            vertices: rows.iter().map(|r| r.0).collect(),
            displacements: rows
                .iter()
                .flat_map(|r| std::iter::repeat_n(Vec3::splat(r.1), n))
                .collect(),
        }
    }

    #[test]
    fn tables_of_one_fap_and_mesh_join_in_vertex_order_the_first_winning() {
        let merged = merge_tables(vec![
            table(5, 0, &[], &[(4, 1.0), (9, 1.0)]),
            table(3, 0, &[], &[(1, 0.5)]),
            table(5, 0, &[], &[(2, 2.0), (4, 3.0)]),
            table(5, 0, &[100.0], &[(7, 1.0)]),
        ]);
        assert_eq!(merged.len(), 3);
        assert_eq!(merged[0].fap, 3);
        let joined = merged
            .iter()
            .find(|t| t.fap == 5 && t.interval_borders.is_empty());
        let joined = joined.unwrap();
        assert_eq!(joined.vertices, [2, 4, 9]);
        assert_eq!(joined.displacements_of(1), [Vec3::ONE]);
    }

    #[test]
    fn spans_follow_the_borders_and_reach_1024_units_past_the_outer_ones() {
        assert_eq!(interval_spans(&table(3, 0, &[], &[])), [(0.0, 1024.0)]);
        assert_eq!(
            interval_spans(&table(3, 0, &[-10.0, 20.0], &[])),
            [(-1034.0, -10.0), (-10.0, 20.0), (20.0, 1044.0)]
        );
    }
}
