//! Re-cloning after an edit of the target's feature points (the feature-point editor), fast
//! enough to follow a drag: the same steps as [`clone_fat`], with what an edit leaves alone
//! kept from the last clone.
//!
//! - **F and G are refitted** every time (a dense 40-point solve each).
//! - **Correspondence is redone only where it changed**: each target vertex remembers where F
//!   sent it and which source finder (face, either lip, a matched piece) it was projected onto;
//!   only vertices that F now sends more than [`REQUERY`] × the source's diagonal away, or that
//!   changed finder (a lip point moved), are projected again. The target's closest points for
//!   vertices off the face, the lips' sides (until a lip point moves) and which source piece
//!   each piece off the face takes its tables from are kept.
//! - **Displacements**: with Euclidean RBFs, G(x) = Wᵀ b(x) with b(x) = [φ(|x − S_i|)…, 1, x,
//!   y, z]: its centres are the *source's* points, which an edit of the target does not move,
//!   so each table entry's basis difference b(p_hi) − b(p_lo) is kept and only the new weights
//!   W are applied. Entries are recomputed for re-projected vertices only.
//!
//! A change of which points pair up (a point added, removed, dropped as implausible, or
//! merged as coincident) changes G's centres: then everything is rebuilt, as it is for surface
//! distances and the B-spline (whose mappings are not linear in fixed bases).
//!
//! [`clone_fat`]: super::clone_fat

use super::CloneSource;
use super::clone_error::CloneError;
use super::clone_fat::{CloneReport, clone_fat};
use super::clone_tables::{interval_spans, merge_tables};
use super::correspond::{Anchor, SourceFinders, carrying_pieces, source_finders};
use super::feature_pairs::{Pair, feature_pairs, target_fapu};
use super::fit_mapping::{Mapping, fit_mapping};
use super::match_pieces::match_pieces;
use super::options::{CloneOptions, Distance, Interpolator, Motion};
use super::rbf::Rbf;
use super::slit_side::{Slit, SlitSide};
use super::smooth_jumps::smooth_jumps;
use crate::fat::{self, FaceDefMesh, Fat, interval_weight};
use crate::geometry::par_map;
use crate::head::{ClosestPoint, FeaturePoints, Head, Label, SurfacePoint};
use crate::mpeg4::Fapu;
use glam::{DVec3, Vec3};
use std::collections::BTreeMap;
use std::time::{Duration, Instant};

/// NOTE: a vertex is projected onto the source again once F moves it by more than this
/// fraction of the source head's diagonal (1e-4: a hundredth of a percent, far below a
/// triangle of any head faplay ships, so the kept projection is off by no more than that).
pub const REQUERY: f32 = 1e-4;

/// What one [`Recloner::reclone`] did.
#[derive(Debug, Clone, Default)]
pub struct RecloneReport {
    /// What cloning reports (pairs, dropped points, warnings, stage times).
    pub clone: CloneReport,
    /// Everything was rebuilt (first clone, another set of pairs, or mappings that are not
    /// Euclidean RBFs).
    pub rebuilt: bool,
    /// Target vertices whose correspondence changed: projected onto the source again (F moved
    /// them past [`REQUERY`], or their lip side changed) and landing elsewhere.
    pub requeried: usize,
    /// Target vertices that take motion from the source.
    pub anchored: usize,
    pub total: Duration,
}

/// One target vertex's projection: where F sent it, onto which finder, and what it found.
#[derive(Debug, Clone, Copy)]
struct Projection {
    x: Vec3,
    finder: Finder,
    anchor: Option<Anchor>,
}

/// Which source finder a vertex is projected onto.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Finder {
    Face,
    Upper,
    Lower,
    /// A matched source piece, by index into `Cache::pieces`.
    Piece(usize),
}

/// A target piece off the face and the source piece it takes its tables from.
struct PieceCache {
    target_mesh: usize,
    vertices: Vec<u32>,
    finder: ClosestPoint,
    /// Per vertex of the piece: its closest point on the target skin and its offset from it
    /// (F is evaluated there, as `correspond` does).
    on_target: Vec<Option<(SurfacePoint, Vec3)>>,
}

/// One vertex's entry of one source table: per interval, the basis difference
/// (b(p_hi) − b(p_lo)) / (hi − lo); G's weights turn it into motion per source-FAP unit.
struct Entry {
    /// Index into the source FAT's tables.
    def: u32,
    /// intervals × (#centres + 4).
    basis: Vec<f64>,
}

/// What the last clone leaves for the next.
struct Cache {
    /// The pairs' labels and source points: G's centres. Another set rebuilds everything.
    key: Vec<(Label, SurfacePoint)>,
    target_skin: usize,
    finders: SourceFinders,
    lips: Option<Slit>,
    /// The target's lip points (2.5, 2.4, 2.2, 2.3) the sides were found with, and the sides.
    lip_key: Option<[Vec3; 4]>,
    sides: Option<Vec<SlitSide>>,
    /// Per target mesh, per vertex.
    projections: Vec<Vec<Option<Projection>>>,
    pieces: Vec<PieceCache>,
    /// Per target mesh, per vertex: its entries, in source-table order.
    entries: Vec<Vec<Vec<Entry>>>,
}

/// Clones FATs onto one target again and again as its feature points change.
pub struct Recloner<'a> {
    source: CloneSource<'a>,
    target: &'a Head,
    options: CloneOptions,
    /// Per source mesh, per vertex: the (table, row) pairs that move it.
    rows_of: Vec<Vec<Vec<(u32, u32)>>>,
    cache: Option<Cache>,
}

impl<'a> Recloner<'a> {
    pub fn new(source: CloneSource<'a>, target: &'a Head, options: CloneOptions) -> Self {
        let mut rows_of: Vec<Vec<Vec<(u32, u32)>>> = source
            .head
            .meshes
            .iter()
            .map(|m| vec![Vec::new(); m.positions.len()])
            .collect();
        for (d, def) in source.fat.meshes.iter().enumerate() {
            for (i, &v) in def.vertices.iter().enumerate() {
                if let Some(slot) = rows_of
                    .get_mut(def.mesh)
                    .and_then(|m| m.get_mut(v as usize))
                {
                    slot.push((d as u32, i as u32));
                }
            }
        }
        Recloner {
            source,
            target,
            options,
            rows_of,
            cache: None,
        }
    }

    /// Clones for `points`, reusing what the last call found where the points left it valid.
    /// The first call, and any call after the set of pairs changed, equals [`clone_fat`] (to
    /// rounding); later calls differ from it only where a kept projection is within
    /// [`REQUERY`] of the new one.
    pub fn reclone(&mut self, points: &FeaturePoints) -> Result<(Fat, RecloneReport), CloneError> {
        let start = Instant::now();
        let linear = self.options.interpolator != Interpolator::Bspline
            && self.options.distance == Distance::Euclidean
            && self.options.motion == Motion::Difference;
        if !linear {
            self.cache = None;
            let (fat, clone) =
                clone_fat(&self.source, self.target, points, &self.options, &|_| {})?;
            let report = RecloneReport {
                clone,
                rebuilt: true,
                requeried: self.target.meshes.iter().map(|m| m.positions.len()).sum(),
                anchored: 0,
                total: start.elapsed(),
            };
            return Ok((fat, report));
        }
        let mut out = self.reclone_linear(points);
        if out.is_err() {
            self.cache = None;
        }
        if let Ok((_, r)) = &mut out {
            r.total = start.elapsed();
        }
        out
    }

    fn reclone_linear(
        &mut self,
        target_points: &FeaturePoints,
    ) -> Result<(Fat, RecloneReport), CloneError> {
        let (source, target, options) = (self.source, self.target, self.options);
        let mut report = RecloneReport::default();
        let mut stage = Instant::now();
        let mut lap = |report: &mut RecloneReport, name: &'static str| {
            report.clone.stages.push((name, stage.elapsed()));
            stage = Instant::now();
        };
        let target_skin = target_points.skin_mesh(target);
        if target.meshes[target_skin].triangles.is_empty() {
            return Err(CloneError::NoSkin { which: "target" });
        }
        let source_skin = source.feature_points.skin_mesh(source.head);
        let found = feature_pairs(&source, source_skin, target, target_points)?;
        let (fapu_t, note) = target_fapu(target, &found)?;
        let tfp = &found.target_points;
        let pairs = &found.pairs;
        report.clone.dropped = found.dropped.clone();
        report.clone.warnings = found.warnings.clone();
        report.clone.warnings.extend(note);
        report.clone.pairs = pairs.iter().map(|p| p.label).collect();
        lap(&mut report, "feature points");
        let (s_sp, t_sp): (Vec<_>, Vec<_>) = pairs.iter().map(|p| (p.source, p.target)).unzip();
        let (s_pts, t_pts): (Vec<_>, Vec<_>) = pairs.iter().map(|p| (p.s, p.t)).unzip();
        let (f, w_f) = fit_mapping(
            "F (target → source)",
            &options,
            target,
            target_skin,
            &t_sp,
            &s_pts,
        )?;
        let (g, w_g) = fit_mapping(
            "G (source → target)",
            &options,
            source.head,
            source_skin,
            &s_sp,
            &t_pts,
        )?;
        report.clone.warnings.extend(w_f.into_iter().chain(w_g));
        let rbf = g
            .euclidean_rbf()
            .expect("Euclidean RBF options give a Euclidean RBF");
        lap(&mut report, "fit F and G");
        let key: Vec<(Label, SurfacePoint)> = pairs.iter().map(|p| (p.label, p.source)).collect();
        let reuse = self
            .cache
            .as_ref()
            .is_some_and(|c| c.key == key && c.target_skin == target_skin);
        if !reuse {
            self.cache = Some(self.build(source_skin, target_skin, tfp, pairs, &f, key)?);
            report.rebuilt = true;
        }
        let cache = self.cache.as_mut().expect("built above");
        let (changed, warnings) = cache.project(&source, target, tfp, target_skin, pairs, &f);
        report.requeried = changed.iter().map(|c| c.len()).sum();
        report.clone.warnings.extend(warnings);
        lap(&mut report, "correspondence");
        cache.update_entries(&source, &self.rows_of, rbf, &changed);
        report.anchored = cache.anchored();
        let meshes = cache.tables(&source, target_skin, &weight_rows(rbf), fapu_t);
        let mut out = Fat {
            fapu: fapu_t,
            meshes: merge_tables(meshes),
            transforms: Vec::new(),
        };
        if options.smooth_jumps {
            let anchors: Vec<Option<Anchor>> = cache.projections[target_skin]
                .iter()
                .map(|p| p.and_then(|p| p.anchor))
                .collect();
            smooth_jumps(
                &mut out.meshes,
                &source,
                source_skin,
                target,
                tfp,
                target_skin,
                &anchors,
                fapu_t,
            );
        }
        lap(&mut report, "displacements");
        let (_, w) = fat::add_rigid_parts(&mut out, target, tfp, target_skin);
        report.clone.warnings.extend(w);
        lap(&mut report, "rigid parts");
        Ok((out, report))
    }

    /// Everything that depends on the pairs' source side: the source finders, the pieces off
    /// the target's face and the source pieces they take tables from.
    fn build(
        &self,
        source_skin: usize,
        target_skin: usize,
        tfp: &FeaturePoints,
        pairs: &[Pair],
        f: &Mapping,
        key: Vec<(Label, SurfacePoint)>,
    ) -> Result<Cache, CloneError> {
        let (source, target) = (&self.source, self.target);
        let s_lips = Slit::lips(source.feature_points, source.head);
        let lips = s_lips.filter(|_| Slit::lips(tfp, target).is_some());
        let finders = source_finders(source, source_skin, pairs, lips)?;
        let tmesh = &target.meshes[target_skin];
        let (component, carries) = carrying_pieces(tmesh, pairs, |p| p.target);
        let t_closest =
            ClosestPoint::new(target_skin, tmesh).ok_or(CloneError::NoSkin { which: "target" })?;
        let on_target = |m: usize, v: usize| -> Option<(SurfacePoint, Vec3)> {
            let mesh = &target.meshes[m];
            let p = mesh.head_from_mesh.transform_point3(mesh.positions[v]);
            let (on, _) = t_closest.query(p)?;
            Some((on, p - on.position(target)))
        };
        let f_of = |m: usize, v: usize| -> Option<Vec3> {
            let (on, offset) = on_target(m, v)?;
            Some(f.eval(target, &on, offset))
        };
        let free: Vec<u32> = (0..tmesh.positions.len() as u32)
            .filter(|&v| !carries[component[v as usize] as usize])
            .collect();
        // NOTE: which source piece a piece off the face matches is decided here, once per set
        // of pairs: an edit moves F by a fraction of a piece's distance to its neighbours.
        let (matched, _) = match_pieces(
            source,
            source_skin,
            target,
            target_skin,
            &component,
            &free,
            &f_of,
        );
        let pieces = matched
            .into_iter()
            .filter_map(|piece| {
                let smesh = &source.head.meshes[piece.source_mesh];
                let finder = match &piece.source_triangles {
                    Some(t) => ClosestPoint::over(piece.source_mesh, smesh, t.clone()),
                    None => ClosestPoint::new(piece.source_mesh, smesh),
                }?;
                let on_target = par_map(piece.vertices.len(), |i| {
                    on_target(piece.target_mesh, piece.vertices[i] as usize)
                });
                Some(PieceCache {
                    target_mesh: piece.target_mesh,
                    vertices: piece.vertices,
                    finder,
                    on_target,
                })
            })
            .collect();
        Ok(Cache {
            key,
            target_skin,
            finders,
            lips,
            lip_key: None,
            sides: None,
            projections: target
                .meshes
                .iter()
                .map(|m| vec![None; m.positions.len()])
                .collect(),
            pieces,
            entries: target
                .meshes
                .iter()
                .map(|m| (0..m.positions.len()).map(|_| Vec::new()).collect())
                .collect(),
        })
    }
}

impl Cache {
    /// Steps 2-3 where they changed: every vertex that takes motion through F, projected again
    /// where F moved it past [`REQUERY`] or its finder changed (a lip point moved). Returns the
    /// vertices whose anchor changed, per target mesh, and the warnings.
    fn project(
        &mut self,
        source: &CloneSource<'_>,
        target: &Head,
        tfp: &FeaturePoints,
        target_skin: usize,
        pairs: &[Pair],
        f: &Mapping,
    ) -> (Vec<Vec<u32>>, Vec<String>) {
        let mut warnings = Vec::new();
        let tol = REQUERY * source.head.diagonal();
        let t_lips = Slit::lips(tfp, target);
        let lip_key = ["2.5", "2.4", "2.2", "2.3"].map(|l| tfp.position(l, target));
        let lip_key = lip_key
            .iter()
            .all(|p| p.is_some())
            .then(|| lip_key.map(|p| p.unwrap_or_default()));
        match (self.lips, t_lips) {
            (Some(_), Some(t)) => {
                if lip_key != self.lip_key || self.sides.is_none() {
                    self.sides = Some(t.vertex_sides(tfp, target, target_skin));
                }
            }
            _ => {
                warnings.push(
                    "feature points 2.2-2.5 missing on one head: the lips are not kept apart"
                        .into(),
                );
                self.sides = None;
            }
        }
        self.lip_key = lip_key;
        let tmesh = &target.meshes[target_skin];
        let (component, carries) = carrying_pieces(tmesh, pairs, |p| p.target);
        let at_vertex = SurfacePoint::at_vertices(target_skin, tmesh);
        let finders = &self.finders;
        let sides = self.sides.as_deref();
        let old = &self.projections[target_skin];
        // The same steps as `correspond`'s for the face's pieces, each vertex kept or found again.
        let skin: Vec<Option<Projection>> = par_map(tmesh.positions.len(), |v| {
            let sp = at_vertex[v].filter(|_| carries[component[v] as usize])?;
            let x = f.eval(target, &sp, Vec3::ZERO);
            let finder = match sides.map_or(SlitSide::Neither, |s| s[v]) {
                SlitSide::Upper if finders.upper.is_some() => Finder::Upper,
                SlitSide::Lower if finders.lower.is_some() => Finder::Lower,
                _ => Finder::Face,
            };
            let kept = old[v].filter(|p| p.finder == finder && p.x.distance(x) <= tol);
            kept.or_else(|| {
                let by = match finder {
                    Finder::Upper => finders.upper.as_ref(),
                    Finder::Lower => finders.lower.as_ref(),
                    _ => None,
                };
                let anchor = by.unwrap_or(&finders.face).query(x).map(|(c, _)| Anchor {
                    point: c,
                    on_skin: c,
                    offset: Vec3::ZERO,
                });
                Some(Projection { x, finder, anchor })
            })
        });
        let mut next: Vec<Vec<Option<Projection>>> = target
            .meshes
            .iter()
            .map(|m| vec![None; m.positions.len()])
            .collect();
        next[target_skin] = skin;
        // The pieces off the face: through F from their closest target-skin point, onto the
        // source piece they were matched with (`correspond_piece`'s steps).
        for (k, piece) in self.pieces.iter().enumerate() {
            let old = &self.projections[piece.target_mesh];
            let found: Vec<Option<Projection>> = par_map(piece.vertices.len(), |i| {
                let v = piece.vertices[i] as usize;
                let (on, offset) = piece.on_target[i]?;
                let x = f.eval(target, &on, offset);
                let finder = Finder::Piece(k);
                let kept = old[v].filter(|p| p.finder == finder && p.x.distance(x) <= tol);
                kept.or_else(|| {
                    let anchor = piece.finder.query(x).and_then(|(point, _)| {
                        let p = point.position(source.head);
                        let (on_skin, _) = finders.skin.query(p)?;
                        Some(Anchor {
                            point,
                            on_skin,
                            offset: p - on_skin.position(source.head),
                        })
                    });
                    Some(Projection { x, finder, anchor })
                })
            });
            for (&v, p) in piece.vertices.iter().zip(found) {
                next[piece.target_mesh][v as usize] = p;
            }
        }
        let changed = next
            .iter()
            .zip(&self.projections)
            .map(|(n, o)| {
                (0..n.len() as u32)
                    .filter(|&v| {
                        let anchor =
                            |p: &[Option<Projection>]| p[v as usize].and_then(|p| p.anchor);
                        !same_anchor(anchor(n), anchor(o))
                    })
                    .collect()
            })
            .collect();
        self.projections = next;
        (changed, warnings)
    }

    /// Steps 4-5 for the vertices in `changed`: each source table its anchor lies on, the
    /// basis differences of its displaced points (per interval, as `clone_tables`).
    fn update_entries(
        &mut self,
        source: &CloneSource<'_>,
        rows_of: &[Vec<Vec<(u32, u32)>>],
        rbf: &Rbf,
        changed: &[Vec<u32>],
    ) {
        for (m, vertices) in changed.iter().enumerate() {
            let projections = &self.projections[m];
            let found: Vec<Vec<Entry>> = par_map(vertices.len(), |i| {
                let v = vertices[i] as usize;
                match projections[v].and_then(|p| p.anchor) {
                    Some(a) => vertex_entries(source, rows_of, rbf, &a),
                    None => Vec::new(),
                }
            });
            for (&v, e) in vertices.iter().zip(found) {
                self.entries[m][v as usize] = e;
            }
        }
    }

    /// Target vertices with at least one table entry.
    fn anchored(&self) -> usize {
        self.entries
            .iter()
            .flatten()
            .filter(|e| !e.is_empty())
            .count()
    }

    /// Step 6: every entry's motion under G's `weights`, per target FAPU, as tables in
    /// `clone_tables`' order (the skin's, then each other mesh's; source-table order within).
    fn tables(
        &self,
        source: &CloneSource<'_>,
        target_skin: usize,
        weights: &[DVec3],
        fapu_t: Fapu,
    ) -> Vec<FaceDefMesh> {
        let defs = &source.fat.meshes;
        let order = std::iter::once(target_skin)
            .chain((0..self.entries.len()).filter(|&m| m != target_skin));
        let mut out = Vec::new();
        for m in order {
            let mut by_def: BTreeMap<u32, FaceDefMesh> = BTreeMap::new();
            for (v, entries) in self.entries[m].iter().enumerate() {
                for e in entries {
                    let def = &defs[e.def as usize];
                    let tu = fapu_t.for_fap(def.fap) as f64;
                    let row: Vec<Vec3> = e
                        .basis
                        .chunks_exact(weights.len())
                        .map(|b| {
                            let y: DVec3 = b.iter().zip(weights).map(|(b, w)| *w * *b).sum();
                            (y / tu).as_vec3()
                        })
                        .collect();
                    // A non-finite row (a degenerate fit far from every point) is no motion.
                    if !row.iter().all(|r| r.is_finite()) {
                        continue;
                    }
                    let t = by_def.entry(e.def).or_insert_with(|| FaceDefMesh {
                        fap: def.fap,
                        mesh: m,
                        interval_borders: def.interval_borders.clone(),
                        vertices: Vec::new(),
                        displacements: Vec::new(),
                    });
                    t.vertices.push(v as u32);
                    t.displacements.extend(row);
                }
            }
            out.extend(by_def.into_values());
        }
        out
    }
}

fn same_anchor(a: Option<Anchor>, b: Option<Anchor>) -> bool {
    match (a, b) {
        (None, None) => true,
        (Some(a), Some(b)) => a.point == b.point && a.on_skin == b.on_skin && a.offset == b.offset,
        _ => false,
    }
}

/// G's weights in the order of [`basis`]: the centres', the offset, then the linear part's
/// columns (G(x) = Σ w_i φ_i(x) + o + L x).
fn weight_rows(rbf: &Rbf) -> Vec<DVec3> {
    let mut w = rbf.weights.clone();
    w.extend([
        rbf.offset,
        rbf.linear.x_axis,
        rbf.linear.y_axis,
        rbf.linear.z_axis,
    ]);
    w
}

/// b(x) = [φ(|x − c_i|)…, 1, x, y, z], pushed onto `out`: G(x) = Σ_j W_j b_j(x).
fn basis(rbf: &Rbf, x: DVec3, out: &mut Vec<f64>) {
    out.extend(rbf.centers.iter().map(|c| rbf.kernel.eval(c.distance(x))));
    out.extend([1.0, x.x, x.y, x.z]);
}

/// The table entries of one anchor: for each source table moving a corner of its triangle,
/// the source displacement there, and per interval the basis difference of G between the
/// displaced points at the interval's ends (`clone_tables`' steps 4-5 with G left open).
fn vertex_entries(
    source: &CloneSource<'_>,
    rows_of: &[Vec<Vec<(u32, u32)>>],
    rbf: &Rbf,
    a: &Anchor,
) -> Vec<Entry> {
    let smesh = &source.head.meshes[a.point.mesh];
    let tri = smesh.triangles[a.point.triangle as usize];
    // Source displacements at the anchor per table and interval (model units / FAPU).
    let mut d: BTreeMap<u32, Vec<Vec3>> = BTreeMap::new();
    for (c, &corner) in tri.iter().enumerate() {
        for &(t, i) in &rows_of[a.point.mesh][corner as usize] {
            let def = &source.fat.meshes[t as usize];
            let rows = def.displacements_of(i as usize);
            let acc = d.entry(t).or_insert_with(|| vec![Vec3::ZERO; rows.len()]);
            for (k, dk) in rows.iter().enumerate() {
                acc[k] += a.point.barycentric[c] * *dk;
            }
        }
    }
    let base = (a.on_skin.position(source.head) + a.offset).as_dvec3();
    let width = rbf.centers.len() + 4;
    let (mut lo_b, mut hi_b) = (Vec::with_capacity(width), Vec::with_capacity(width));
    d.into_iter()
        .filter(|(_, d)| d.iter().any(|x| *x != Vec3::ZERO))
        .map(|(t, d)| {
            let def = &source.fat.meshes[t as usize];
            let su = source.fat.fapu.for_fap(def.fap);
            let motion_at = |value: f32| -> Vec3 {
                d.iter()
                    .enumerate()
                    .map(|(k, dk)| interval_weight(&def.interval_borders, k, value) * su * *dk)
                    .sum()
            };
            let at = |value: f32| base + motion_at(value).as_dvec3();
            let mut out = Vec::with_capacity(width * d.len());
            for (lo, hi) in interval_spans(def) {
                lo_b.clear();
                hi_b.clear();
                basis(rbf, if lo == 0.0 { base } else { at(lo) }, &mut lo_b);
                basis(rbf, at(hi), &mut hi_b);
                let span = (hi - lo) as f64;
                out.extend(hi_b.iter().zip(&lo_b).map(|(h, l)| (h - l) / span));
            }
            Entry { def: t, basis: out }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::super::test_face::{face, unit_fat};
    use super::*;
    use crate::fat::FaceDefMesh;

    /// A source table for `fap` moving the grid's vertices near the mouth, by height.
    fn table(fap: u8, head: &Head) -> FaceDefMesh {
        let p = head.meshes[0].head_positions();
        let vertices: Vec<u32> = (0..p.len() as u32)
            .filter(|&v| p[v as usize].y.abs() <= 2.0)
            .collect();
        let displacements = vertices
            .iter()
            .map(|&v| Vec3::new(0.0, -0.01 * (2.5 - p[v as usize].y.abs()), 0.002))
            .collect();
        FaceDefMesh {
            fap,
            mesh: 0,
            interval_borders: Vec::new(),
            vertices,
            displacements,
        }
    }

    /// Largest entry difference of two FATs over the largest entry.
    fn difference(a: &Fat, b: &Fat) -> f32 {
        assert_eq!(a.meshes.len(), b.meshes.len());
        let (mut worst, mut largest) = (0.0f32, 0.0f32);
        for (s, t) in a.meshes.iter().zip(&b.meshes) {
            assert_eq!((s.fap, s.mesh, &s.vertices), (t.fap, t.mesh, &t.vertices));
            for (x, y) in s.displacements.iter().zip(&t.displacements) {
                largest = largest.max(x.length());
                worst = worst.max(x.distance(*y));
            }
        }
        worst / largest.max(f32::MIN_POSITIVE)
    }

    #[test]
    fn re_cloning_matches_a_full_clone_first_and_after_a_point_moves() {
        let (source_head, source_points) = face(&[]);
        let fat = unit_fat(vec![table(3, &source_head), table(5, &source_head)]);
        let source = CloneSource {
            head: &source_head,
            fat: &fat,
            feature_points: &source_points,
        };
        let (mut target, mut points) = face(&[]);
        // Another face: wider and longer, so F and G are not the identity.
        for p in &mut target.meshes[0].positions {
            *p *= Vec3::new(1.2, 1.1, 1.0);
        }
        points.declared_fapu = Some(fat.fapu);
        let options = CloneOptions::default();
        let full = |points: &FeaturePoints| {
            clone_fat(&source, &target, points, &options, &|_| {})
                .unwrap()
                .0
        };
        let mut recloner = Recloner::new(source, &target, options);
        let (first, report) = recloner.reclone(&points).unwrap();
        assert!(report.rebuilt);
        assert!(!first.meshes.is_empty());
        let d = difference(&full(&points), &first);
        assert!(d < 1e-4, "first clone {d}");
        // Move the chin one grid step: the pairs stay, so nothing is rebuilt.
        let (_, moved) = face(&[("2.1", 1, -3)]);
        points.points.insert(
            Label::parse("2.1").unwrap(),
            moved.points[&Label::parse("2.1").unwrap()],
        );
        let (again, report) = recloner.reclone(&points).unwrap();
        assert!(!report.rebuilt, "{report:?}");
        assert!(report.requeried > 0);
        let d = difference(&full(&points), &again);
        assert!(d < 1e-3, "after an edit {d}");
        // Removing a point changes the pairs: everything is rebuilt, and still matches.
        points.points.remove(&Label::parse("5.2").unwrap());
        let (third, report) = recloner.reclone(&points).unwrap();
        assert!(report.rebuilt);
        assert!(difference(&full(&points), &third) < 1e-4);
    }
}
