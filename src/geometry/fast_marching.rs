//! Surface distances from feature points by fast marching on the triangle mesh, truncated.
//!
//! Kimmel & Sethian 1998, "Computing geodesic paths on manifolds" (PNAS 95): Dijkstra's order
//! of acceptance, but a vertex is reached across a triangle whose other two corners are known,
//! not only along edges. Edge paths (`EdgeGraph`) overestimate by up to 8 % where a grid has
//! the diagonal and by √2 − 1 where it does not, whatever the edge length; across-triangle
//! updates are first-order accurate, so the error shrinks with the edges.
//!
//! The triangle update places the wave's source where it is at distances `dA`, `dB` from the
//! two known corners (a "virtual source", Novotni & Klein 2002, "Computing geodesic distances on
//! triangular meshes", WSCG) rather than fitting a plane wave: it is exact on a plane whenever
//! the known values are, so the only error on flat patches comes from edge fallbacks, and on a
//! curved surface from the curvature the unfolding ignores.
//!
//! Seeds are surface points: their triangle's corners start at their straight-line distance, so
//! a point inside a triangle needs no inserted vertex (and the first ring is exact on a plane).

use crate::head::{Mesh, SurfacePoint};
use glam::Vec3;
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::sync::atomic::{AtomicUsize, Ordering as AtomicOrdering};

/// One triangle `v a b` seen from its corner `v`, with its edge lengths.
#[derive(Clone, Copy)]
struct Corner {
    a: u32,
    b: u32,
    /// |v a|, |v b|, |a b|.
    va: f32,
    vb: f32,
    ab: f32,
}

/// Triangle rings of a mesh for fast marching, built once per mesh and shared by all rows.
pub struct FastMarching {
    offsets: Vec<u32>,
    corners: Vec<Corner>,
    /// Per vertex, the virtual triangles it is a known corner of (CSR).
    virtual_offsets: Vec<u32>,
    virtuals: Vec<Virtual>,
    /// The march's own index of each mesh vertex (a spatial order, see `spatial_order`).
    inner_of: Vec<u32>,
}

/// A virtual triangle `v other target` that splits an obtuse angle at `target` (Kimmel &
/// Sethian 1998's treatment of obtuse triangles); it only ever updates `target`.
#[derive(Clone, Copy)]
struct Virtual {
    target: u32,
    other: u32,
    /// |v target|, |v other|, |other target|, measured in the unfolding.
    to_target: f32,
    to_other: f32,
    across: f32,
}

impl FastMarching {
    /// Rings of `triangles` over `positions` (#V, any frame), lengths Euclidean. Degenerate
    /// triangles (a repeated index) are skipped; zero-area ones with distinct corners stay and
    /// only ever contribute edge updates.
    pub fn new(positions: &[Vec3], triangles: &[[u32; 3]]) -> FastMarching {
        let n = positions.len();
        let inner_of = spatial_order(positions);
        let mut inner_positions = vec![Vec3::ZERO; n];
        for (p, &i) in positions.iter().zip(&inner_of) {
            inner_positions[i as usize] = *p;
        }
        let positions = &inner_positions[..];
        let triangles: Vec<[u32; 3]> = triangles
            .iter()
            .map(|t| t.map(|v| inner_of[v as usize]))
            .collect();
        let proper = |t: &&[u32; 3]| t[0] != t[1] && t[1] != t[2] && t[2] != t[0];
        let mut offsets = vec![0u32; n + 1];
        for t in triangles.iter().filter(proper) {
            for &v in t {
                offsets[v as usize + 1] += 1;
            }
        }
        for i in 0..n {
            offsets[i + 1] += offsets[i];
        }
        let mut fill = offsets.clone();
        let blank = Corner {
            a: 0,
            b: 0,
            va: 0.0,
            vb: 0.0,
            ab: 0.0,
        };
        let mut corners = vec![blank; offsets[n] as usize];
        let len = |i: u32, j: u32| positions[i as usize].distance(positions[j as usize]);
        for t in triangles.iter().filter(proper) {
            for k in 0..3 {
                let (v, a, b) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
                corners[fill[v as usize] as usize] = Corner {
                    a,
                    b,
                    va: len(v, a),
                    vb: len(v, b),
                    ab: len(a, b),
                };
                fill[v as usize] += 1;
            }
        }
        let (virtual_offsets, virtuals) = split_obtuse_angles(positions, &triangles);
        FastMarching {
            offsets,
            corners,
            virtual_offsets,
            virtuals,
            inner_of,
        }
    }

    fn virtuals_of(&self, v: u32) -> &[Virtual] {
        let (i, j) = (
            self.virtual_offsets[v as usize],
            self.virtual_offsets[v as usize + 1],
        );
        &self.virtuals[i as usize..j as usize]
    }

    fn ring(&self, v: u32) -> &[Corner] {
        &self.corners[self.offsets[v as usize] as usize..self.offsets[v as usize + 1] as usize]
    }

    /// Distances (#V) from `seeds` (vertex, initial distance), `f32::INFINITY` beyond `cutoff`
    /// or where the surface does not connect.
    pub fn distances(&self, seeds: &[(u32, f32)], cutoff: f32) -> Vec<f32> {
        let n = self.offsets.len() - 1;
        // A known (accepted) vertex keeps its distance negated: one array read per neighbour
        // instead of two, which is most of the march's memory traffic.
        let mut dist = vec![f32::INFINITY; n];
        let known = |x: f32| x.is_sign_negative();
        let mut heap = BinaryHeap::new();
        for &(v, d) in seeds {
            let v = self.inner_of[v as usize];
            if d < dist[v as usize] && d <= cutoff {
                dist[v as usize] = d;
                heap.push(key(d, v));
            }
        }
        while let Some(Reverse(k)) = heap.pop() {
            let (d, v) = (f32::from_bits((k >> 32) as u32), k as u32);
            if known(dist[v as usize]) || d > dist[v as usize] {
                continue;
            }
            dist[v as usize] = -d;
            for c in self.ring(v) {
                // Each of the triangle's other corners, reached from v along the edge, or across
                // the triangle when the third corner is known too.
                for (target, other, to_target, to_other) in
                    [(c.a, c.b, c.va, c.vb), (c.b, c.a, c.vb, c.va)]
                {
                    let now = dist[target as usize];
                    if known(now) {
                        continue;
                    }
                    let mut nd = d + to_target;
                    let at_other = dist[other as usize];
                    if known(at_other)
                        && let Some(t) = across_triangle(d, -at_other, to_other, to_target, c.ab)
                    {
                        nd = nd.min(t);
                    }
                    if nd < now && nd <= cutoff {
                        dist[target as usize] = nd;
                        heap.push(key(nd, target));
                    }
                }
            }
            for w in self.virtuals_of(v) {
                let (now, at_other) = (dist[w.target as usize], dist[w.other as usize]);
                if known(now) || !known(at_other) {
                    continue;
                }
                let across = across_triangle(d, -at_other, w.to_other, w.to_target, w.across);
                if let Some(nd) = across.filter(|&nd| nd < now && nd <= cutoff) {
                    dist[w.target as usize] = nd;
                    heap.push(key(nd, w.target));
                }
            }
        }
        self.inner_of
            .iter()
            .map(|&i| dist[i as usize].abs())
            .collect()
    }

    /// Distances from a surface point of `mesh` (its triangle's corners seed the march).
    pub fn distances_from(
        &self,
        mesh: &Mesh,
        positions: &[Vec3],
        at: &SurfacePoint,
        cutoff: f32,
    ) -> Vec<f32> {
        self.distances(&seeds_of(mesh, positions, at), cutoff)
    }

    /// One row of `distances_from` per point, on `threads` threads (rows are independent; each
    /// thread takes the next unclaimed point, so uneven truncation still balances).
    pub fn rows_from(
        &self,
        mesh: &Mesh,
        positions: &[Vec3],
        points: &[SurfacePoint],
        cutoff: f32,
        threads: usize,
    ) -> Vec<Vec<f32>> {
        let next = AtomicUsize::new(0);
        let work = || {
            let mut out = Vec::new();
            loop {
                let i = next.fetch_add(1, AtomicOrdering::Relaxed);
                let Some(sp) = points.get(i) else { break };
                out.push((i, self.distances_from(mesh, positions, sp, cutoff)));
            }
            out
        };
        let threads = threads.clamp(1, points.len().max(1));
        let mut rows: Vec<Option<Vec<f32>>> = vec![None; points.len()];
        std::thread::scope(|s| {
            let handles: Vec<_> = (1..threads).map(|_| s.spawn(work)).collect();
            let mine = work();
            for (i, row) in mine
                .into_iter()
                .chain(handles.into_iter().flat_map(|h| h.join().unwrap()))
            {
                rows[i] = Some(row);
            }
        });
        rows.into_iter().map(Option::unwrap).collect()
    }
}

/// The corners of `at`'s triangle at their straight-line distance to it.
fn seeds_of(mesh: &Mesh, positions: &[Vec3], at: &SurfacePoint) -> Vec<(u32, f32)> {
    let tri = mesh.triangles[at.triangle as usize];
    let p = at.locate(positions, &mesh.triangles);
    tri.iter()
        .map(|&v| (v, p.distance(positions[v as usize])))
        .collect()
}

/// Each vertex's index in a Morton (Z-order) sort of the positions. The march visits vertices
/// in the order the front sweeps the surface and reads each one's ring; with rings stored in
/// mesh order (a subdivided head appends midpoints far from their corners) nearly every ring
/// is a cache miss, which was the largest cost of a row on a 183k-vertex head.
fn spatial_order(positions: &[Vec3]) -> Vec<u32> {
    let lo = positions
        .iter()
        .fold(Vec3::splat(f32::MAX), |a, p| a.min(*p));
    let hi = positions
        .iter()
        .fold(Vec3::splat(f32::MIN), |a, p| a.max(*p));
    let scale = (hi - lo).max_element().max(f32::MIN_POSITIVE);
    // 21 bits per axis interleaved into 63.
    let spread = |x: f32| -> u64 {
        let mut v = ((x.clamp(0.0, 1.0) * ((1 << 21) - 1) as f32) as u64) & 0x1f_ffff;
        v = (v | v << 32) & 0x1f_0000_0000_ffff;
        v = (v | v << 16) & 0x1f_0000_ff00_00ff;
        v = (v | v << 8) & 0x100f_00f0_0f00_f00f;
        v = (v | v << 4) & 0x10c3_0c30_c30c_30c3;
        (v | v << 2) & 0x1249_2492_4924_9249
    };
    let code = |p: &Vec3| {
        let q = (*p - lo) / scale;
        spread(q.x) | spread(q.y) << 1 | spread(q.z) << 2
    };
    let mut by_code: Vec<(u64, u32)> = positions
        .iter()
        .enumerate()
        .map(|(i, p)| (if p.is_finite() { code(p) } else { u64::MAX }, i as u32))
        .collect();
    by_code.sort_unstable();
    let mut inner_of = vec![0u32; positions.len()];
    for (rank, &(_, i)) in by_code.iter().enumerate() {
        inner_of[i as usize] = rank as u32;
    }
    inner_of
}

/// −cos of the smallest angle split: 100°.
// NOTE: an angle of 90° + δ left unsplit only costs the wave arriving within δ of one of its
// edges the edge fallback along that edge, at most 1 − cos δ of it (1.5 % at 100°); on Song's
// subdivided skin 44 % of the obtuse angles are under 100°, and their virtual triangles took
// a sixth of a row's time.
const SPLIT_ABOVE_COS: f64 = 0.173_648_18;

/// How many triangles the search for a vertex splitting an obtuse angle unfolds at most.
// NOTE: not tuned. The section to land in is 180° − θ wide, so wider angles need longer walks;
// 12 bounds the cost per corner, and a corner whose walk finds nothing keeps its edge updates,
// which are only less accurate.
const UNFOLD_STEPS: usize = 12;

/// Virtual triangles for every obtuse corner C of a triangle A B C: the triangles across AB
/// are unfolded into the plane of A B C until a vertex D lands in the section of directions
/// at C that make both A C D and D C B non-obtuse at C (Kimmel & Sethian 1998). There the
/// wave's straight path to C can be followed across A D or D B, where the real triangles' edge
/// fallback would bend it along C A or C B. Returned as CSR by known corner (A, D and B).
fn split_obtuse_angles(positions: &[Vec3], triangles: &[[u32; 3]]) -> (Vec<u32>, Vec<Virtual>) {
    let edges = EdgeTriangles::new(triangles);
    let mut found: Vec<(u32, Virtual)> = Vec::new();
    for (ti, t) in triangles.iter().enumerate() {
        if t[0] == t[1] || t[1] == t[2] || t[2] == t[0] {
            continue;
        }
        for k in 0..3 {
            let corners = [t[k], t[(k + 1) % 3], t[(k + 2) % 3]];
            unfold_obtuse_corner(positions, &edges, ti as u32, corners, &mut found);
        }
    }
    found.sort_unstable_by_key(|f| f.0);
    let mut offsets = vec![0u32; positions.len() + 1];
    for f in &found {
        offsets[f.0 as usize + 1] += 1;
    }
    for i in 0..positions.len() {
        offsets[i + 1] += offsets[i];
    }
    (offsets, found.into_iter().map(|f| f.1).collect())
}

/// Each undirected edge's triangles, for walking across edges.
struct EdgeTriangles<'a> {
    /// (edge key, triangle), sorted.
    edges: Vec<(u64, u32)>,
    triangles: &'a [[u32; 3]],
}

impl<'a> EdgeTriangles<'a> {
    fn key(a: u32, b: u32) -> u64 {
        (a.min(b) as u64) << 32 | a.max(b) as u64
    }

    fn new(triangles: &'a [[u32; 3]]) -> Self {
        let mut edges: Vec<(u64, u32)> = Vec::with_capacity(triangles.len() * 3);
        for (i, t) in triangles.iter().enumerate() {
            for k in 0..3 {
                if t[k] != t[(k + 1) % 3] {
                    edges.push((Self::key(t[k], t[(k + 1) % 3]), i as u32));
                }
            }
        }
        edges.sort_unstable();
        EdgeTriangles { edges, triangles }
    }

    /// The third corner of a triangle on edge p q other than triangle `from`.
    fn across(&self, p: u32, q: u32, from: u32) -> Option<(u32, u32)> {
        let k = Self::key(p, q);
        let start = self.edges.partition_point(|e| e.0 < k);
        self.edges[start..]
            .iter()
            .take_while(|e| e.0 == k)
            .find(|e| e.1 != from)
            .and_then(|e| {
                let t = self.triangles[e.1 as usize];
                let r = *t.iter().find(|&&v| v != p && v != q)?;
                Some((e.1, r))
            })
    }
}

/// The walk of [`split_obtuse_angles`] from corner C of triangle `ti` = C A B (`corners`),
/// when C is obtuse: pushes its four virtual triangles to `found` when a vertex D lands in C's
/// section within [`UNFOLD_STEPS`] triangles.
fn unfold_obtuse_corner(
    positions: &[Vec3],
    edges: &EdgeTriangles<'_>,
    ti: u32,
    [c, a, b]: [u32; 3],
    found: &mut Vec<(u32, Virtual)>,
) {
    let at = |v: u32| positions[v as usize].as_dvec3();
    let (ca, cb) = (at(a) - at(c), at(b) - at(c));
    if ca.dot(cb) >= -SPLIT_ABOVE_COS * ca.length() * cb.length() {
        return;
    }
    // The plane of A B C with C at the origin and A on +x.
    let (la, lb) = (ca.length(), cb.length());
    if la == 0.0 || lb == 0.0 {
        return;
    }
    let ex = ca / la;
    let bx = cb.dot(ex);
    let by = (lb * lb - bx * bx).max(0.0).sqrt();
    let a2 = glam::DVec2::new(la, 0.0);
    let b2 = glam::DVec2::new(bx, by);
    let (ua, ub) = (a2 / la, b2 / lb);
    // Walk across p q (p on A's side), away from the apex `away` of the last triangle.
    let (mut p, mut q, mut p2, mut q2) = (a, b, a2, b2);
    let (mut from, mut away) = (ti, glam::DVec2::ZERO);
    for _ in 0..UNFOLD_STEPS {
        let Some((tri, r)) = edges.across(p, q, from) else {
            break;
        };
        let pq = q2 - p2;
        let lpq = pq.length();
        if lpq == 0.0 {
            break;
        }
        let e = pq / lpq;
        let mut n = e.perp();
        if n.dot(away - p2) > 0.0 {
            n = -n;
        }
        let (lpr, lqr) = (at(p).distance(at(r)), at(q).distance(at(r)));
        let x = (lpr * lpr - lqr * lqr + lpq * lpq) / (2.0 * lpq);
        let r2 = p2 + e * x + n * (lpr * lpr - x * x).max(0.0).sqrt();
        let (sa, sb) = (r2.dot(ua), r2.dot(ub));
        if sa >= 0.0 && sb >= 0.0 {
            let cd = r2.length() as f32;
            let (ad, db) = (r2.distance(a2) as f32, r2.distance(b2) as f32);
            let (la, lb) = (la as f32, lb as f32);
            let triangle = |known: u32, other: u32, to_target, to_other, across| {
                (
                    known,
                    Virtual {
                        target: c,
                        other,
                        to_target,
                        to_other,
                        across,
                    },
                )
            };
            found.push(triangle(a, r, la, ad, cd));
            found.push(triangle(r, a, cd, ad, la));
            found.push(triangle(r, b, cd, db, lb));
            found.push(triangle(b, r, lb, db, cd));
            break;
        }
        // Keep the section between the new vertex and the side it fell short of.
        away = if sa < 0.0 { q2 } else { p2 };
        if sa < 0.0 {
            (q, q2) = (r, r2);
        } else {
            (p, p2) = (r, r2);
        }
        from = tri;
    }
}

/// Distance at C across triangle A B C from known `da` at A and `db` at B, with |AB| = `c`,
/// |AC| = `b`, |BC| = `a`; `None` when the wave does not enter C through edge AB (the caller
/// then keeps the edge updates, Kimmel & Sethian 1998's fallback for the non-causal case).
fn across_triangle(da: f32, db: f32, c: f32, b: f32, a: f32) -> Option<f32> {
    // f64: the virtual source's height is a difference of squares of distances that can be
    // hundreds of edges long; in f32 it would cancel to noise for sources nearly in line with AB.
    let (da, db, c, b, a) = (da as f64, db as f64, c as f64, b as f64, a as f64);
    if c <= 0.0 {
        return None;
    }
    // A at the origin, B on +x, C above the x axis.
    let cx = (b * b - a * a + c * c) / (2.0 * c);
    let cy = (b * b - cx * cx).max(0.0).sqrt();
    // The virtual source S, at distances da from A and db from B, unfolded below AB.
    let sx = (da * da - db * db + c * c) / (2.0 * c);
    let sy2 = da * da - sx * sx;
    if sy2 < 0.0 {
        // |da − db| > c: the known values contradict the triangle inequality along AB (edge-
        // path overestimates upstream); no planar source fits them.
        return None;
    }
    let sy = -sy2.sqrt();
    // Where the straight path S → C crosses the line AB; it must cross within the edge.
    let h = cy - sy;
    if h <= 0.0 {
        return None;
    }
    let x = sx + (cx - sx) * (-sy / h);
    if !(0.0..=c).contains(&x) {
        return None;
    }
    Some(((cx - sx).powi(2) + h * h).sqrt() as f32)
}

/// Min-heap key of (distance, vertex): non-negative floats order as their bits, so one
/// integer comparison replaces `total_cmp` and a tie-break (the heap's pops are a third of the
/// march's time).
fn key(d: f32, v: u32) -> Reverse<u64> {
    Reverse(((d.to_bits() as u64) << 32) | v as u64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f32::consts::PI;

    /// A small deterministic generator (xorshift64*), so the meshes are the same on every run.
    struct Rng(u64);

    impl Rng {
        fn unit(&mut self) -> f32 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 40) as f32 / (1u64 << 24) as f32
        }
    }

    /// An n × n grid of spacing `h` in z = 0, each vertex moved by up to `jitter` × h in x and
    /// y, each square split along a diagonal picked by `rng` (or always +x+y without one).
    fn grid(n: u32, h: f32, jitter: f32, mut rng: Option<Rng>) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let mut p: Vec<Vec3> = (0..n * n)
            .map(|i| Vec3::new((i % n) as f32 * h, (i / n) as f32 * h, 0.0))
            .collect();
        let mut t = Vec::new();
        for y in 0..n - 1 {
            for x in 0..n - 1 {
                let i = y * n + x;
                let flip = rng.as_mut().is_some_and(|r| r.unit() < 0.5);
                if flip {
                    t.push([i, i + 1, i + n]);
                    t.push([i + 1, i + n + 1, i + n]);
                } else {
                    t.push([i, i + 1, i + n + 1]);
                    t.push([i, i + n + 1, i + n]);
                }
            }
        }
        if let Some(r) = rng.as_mut() {
            for q in &mut p {
                *q += Vec3::new(r.unit() - 0.5, r.unit() - 0.5, 0.0) * 2.0 * jitter * h;
            }
        }
        (p, t)
    }

    /// The icosahedron subdivided `levels` times, on the unit sphere.
    fn icosphere(levels: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let g = (1.0 + 5f32.sqrt()) / 2.0;
        let mut p: Vec<Vec3> = [
            [-1.0, g, 0.0],
            [1.0, g, 0.0],
            [-1.0, -g, 0.0],
            [1.0, -g, 0.0],
            [0.0, -1.0, g],
            [0.0, 1.0, g],
            [0.0, -1.0, -g],
            [0.0, 1.0, -g],
            [g, 0.0, -1.0],
            [g, 0.0, 1.0],
            [-g, 0.0, -1.0],
            [-g, 0.0, 1.0],
        ]
        .iter()
        .map(|&a| Vec3::from_array(a).normalize())
        .collect();
        #[rustfmt::skip]
        let mut t: Vec<[u32; 3]> = vec![
            [0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11],
            [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8],
            [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9],
            [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1],
        ];
        for _ in 0..levels {
            let mut mid = std::collections::HashMap::new();
            let mut at = |a: u32, b: u32, p: &mut Vec<Vec3>| {
                *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                    p.push(((p[a as usize] + p[b as usize]) * 0.5).normalize());
                    p.len() as u32 - 1
                })
            };
            t = t
                .iter()
                .flat_map(|&[a, b, c]| {
                    let (ab, bc, ca) = (at(a, b, &mut p), at(b, c, &mut p), at(c, a, &mut p));
                    [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]
                })
                .collect();
        }
        (p, t)
    }

    /// A unit UV sphere: `rings` latitude bands, `segments` longitudes, poles single vertices.
    fn uv_sphere(rings: u32, segments: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let mut p = vec![Vec3::Z];
        for r in 1..rings {
            let theta = PI * r as f32 / rings as f32;
            for s in 0..segments {
                let phi = 2.0 * PI * s as f32 / segments as f32;
                p.push(Vec3::new(
                    theta.sin() * phi.cos(),
                    theta.sin() * phi.sin(),
                    theta.cos(),
                ));
            }
        }
        p.push(-Vec3::Z);
        let south = p.len() as u32 - 1;
        let at = |r: u32, s: u32| 1 + (r - 1) * segments + s % segments;
        let mut t = Vec::new();
        for s in 0..segments {
            t.push([0, at(1, s), at(1, s + 1)]);
            t.push([south, at(rings - 1, s + 1), at(rings - 1, s)]);
            for r in 1..rings - 1 {
                t.push([at(r, s), at(r + 1, s), at(r + 1, s + 1)]);
                t.push([at(r, s), at(r + 1, s + 1), at(r, s + 1)]);
            }
        }
        (p, t)
    }

    /// Max and mean |d − exact| over vertices with a finite result, in mean edge lengths, and
    /// the worst relative error where the exact distance is over 5 edges.
    fn errors(mesh: &Mesh, d: &[f32], exact: &impl Fn(Vec3) -> f32) -> (f32, f32, f32) {
        let h = mesh.mean_edge_length();
        let (mut max, mut sum, mut n, mut rel) = (0f32, 0f64, 0usize, 0f32);
        for (p, &dv) in mesh.positions.iter().zip(d) {
            assert!(dv.is_finite(), "every vertex is reachable here");
            let e = exact(*p);
            let err = (dv - e).abs();
            max = max.max(err);
            sum += err as f64;
            n += 1;
            if e > 5.0 * h {
                rel = rel.max(err / e);
            }
        }
        (max / h, (sum / n as f64) as f32 / h, rel)
    }

    /// Fast-marching errors (max, mean, relative) as `errors`, after printing them beside the
    /// edge paths' for the same seed, and checking the march beats the edge paths.
    fn compare(
        name: &str,
        mesh: &Mesh,
        at: &SurfacePoint,
        exact: impl Fn(Vec3) -> f32,
    ) -> (f32, f32, f32) {
        let fm = errors(mesh, &march(mesh, at, f32::INFINITY), &exact);
        let graph = crate::geometry::EdgeGraph::new(&mesh.positions, &mesh.triangles);
        let edge = errors(
            mesh,
            &graph.distances_from(mesh, &mesh.positions, at, f32::INFINITY),
            &exact,
        );
        eprintln!(
            "{name}: fast marching max {:.3} mean {:.4} edges, relative {:.4}; \
             edge paths max {:.3} mean {:.4} edges, relative {:.4}",
            fm.0, fm.1, fm.2, edge.0, edge.1, edge.2
        );
        assert!(fm.1 < edge.1, "no better than edge paths");
        fm
    }

    fn march(mesh: &Mesh, at: &SurfacePoint, cutoff: f32) -> Vec<f32> {
        FastMarching::new(&mesh.positions, &mesh.triangles).distances_from(
            mesh,
            &mesh.positions,
            at,
            cutoff,
        )
    }

    fn point(mesh: &Mesh, triangle: u32, barycentric: [f32; 3]) -> (SurfacePoint, Vec3) {
        let sp = SurfacePoint {
            mesh: 0,
            triangle,
            barycentric,
        };
        let p = sp.locate(&mesh.positions, &mesh.triangles);
        (sp, p)
    }

    #[test]
    fn plane_distances_match_euclidean_on_a_regular_grid() {
        let (p, t) = grid(61, 0.1, 0.0, None);
        let mesh = Mesh::new("grid", p, t);
        let centre = 30 * 61 + 30;
        let tri = mesh.triangles.iter().position(|t| t[0] == centre).unwrap() as u32;
        let (sp, c) = point(&mesh, tri, [1.0, 0.0, 0.0]);
        let (max, mean, rel) = compare("regular grid", &mesh, &sp, |q| q.distance(c));
        assert!(
            max < 0.05 && mean < 0.01 && rel < 0.01,
            "max {max} mean {mean} edges, relative {rel}"
        );
    }

    #[test]
    fn plane_distances_match_euclidean_on_a_jittered_grid() {
        let (p, t) = grid(61, 0.1, 0.3, Some(Rng(0x9e37_79b9_7f4a_7c15)));
        let mesh = Mesh::new("jittered", p, t);
        let (sp, c) = point(&mesh, 3600, [0.2, 0.5, 0.3]);
        let (max, mean, rel) = compare("jittered grid", &mesh, &sp, |q| q.distance(c));
        assert!(
            max < 0.5 && mean < 0.05 && rel < 0.03,
            "max {max} mean {mean} edges, relative {rel}"
        );
    }

    /// Rows of `n` points, each row shifted by half a spacing and only `squash` × h above the
    /// last: every triangle is an isoceles cap, obtuse at its apex (127° for squash 0.25).
    fn caps(n: u32, h: f32, squash: f32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let rows = (n as f32 / squash) as u32;
        let p = (0..rows * n)
            .map(|i| {
                let (x, y) = (i % n, i / n);
                Vec3::new(
                    (x as f32 + 0.5 * (y % 2) as f32) * h,
                    y as f32 * squash * h,
                    0.0,
                )
            })
            .collect();
        let mut t = Vec::new();
        for y in 0..rows - 1 {
            for x in 0..n - 1 {
                let (i, j) = (y * n + x, (y + 1) * n + x);
                if y % 2 == 0 {
                    t.push([i, i + 1, j]);
                    t.push([i + 1, j + 1, j]);
                } else {
                    t.push([i, j + 1, j]);
                    t.push([i, i + 1, j + 1]);
                }
            }
        }
        (p, t)
    }

    #[test]
    fn plane_distances_stay_close_on_obtuse_triangles() {
        let (p, t) = caps(41, 0.1, 0.25);
        let mesh = Mesh::new("caps", p, t);
        let (sp, c) = point(&mesh, 6000, [0.3, 0.3, 0.4]);
        let (max, mean, rel) = compare("obtuse caps", &mesh, &sp, |q| q.distance(c));
        assert!(
            max < 2.0 && mean < 1.0,
            "max {max} mean {mean} edges, relative {rel}"
        );
    }

    #[test]
    fn sphere_distances_match_great_circles_on_an_icosphere() {
        let (p, t) = icosphere(5);
        let mesh = Mesh::new("icosphere", p, t);
        let (sp, c) = point(&mesh, 7, [0.3, 0.3, 0.4]);
        let c = c.normalize();
        let great = |q: Vec3| q.normalize().dot(c).clamp(-1.0, 1.0).acos();
        let (max, mean, rel) = compare("icosphere", &mesh, &sp, great);
        assert!(
            max < 1.0 && mean < 0.2 && rel < 0.02,
            "max {max} mean {mean} edges, relative {rel}"
        );
    }

    #[test]
    fn sphere_distances_match_great_circles_on_a_uv_sphere() {
        let (p, t) = uv_sphere(64, 128);
        let mesh = Mesh::new("uv", p, t);
        // On the equator, so paths cross the thin polar triangles and the long equatorial ones.
        let tri = (0..mesh.triangles.len() as u32)
            .find(|&i| {
                let c = mesh.triangles[i as usize].map(|v| mesh.positions[v as usize]);
                (c[0].z.abs() + c[1].z.abs() + c[2].z.abs()) < 0.08
            })
            .unwrap();
        let (sp, c) = point(&mesh, tri, [0.3, 0.3, 0.4]);
        let c = c.normalize();
        let great = |q: Vec3| q.normalize().dot(c).clamp(-1.0, 1.0).acos();
        let (max, mean, rel) = compare("uv sphere", &mesh, &sp, great);
        assert!(
            max < 1.5 && mean < 0.2 && rel < 0.03,
            "max {max} mean {mean} edges, relative {rel}"
        );
    }

    #[test]
    fn a_seed_inside_a_triangle_starts_at_its_corners_distances() {
        let (p, t) = grid(11, 1.0, 0.0, None);
        let mesh = Mesh::new("grid", p, t);
        let (sp, c) = point(&mesh, 50, [0.6, 0.3, 0.1]);
        let d = march(&mesh, &sp, f32::INFINITY);
        for v in mesh.triangles[50] {
            assert_eq!(d[v as usize], c.distance(mesh.positions[v as usize]));
        }
        // A planar first ring is exact: the virtual source is the seed itself.
        let (max, _, _) = errors(&mesh, &d, &|q| q.distance(c));
        assert!(max < 0.05, "max {max} edges");
    }

    #[test]
    fn cutoff_truncates_and_disconnected_parts_stay_infinite() {
        let (mut p, mut t) = grid(21, 1.0, 0.0, None);
        let (p2, t2) = grid(3, 1.0, 0.0, None);
        let base = p.len() as u32;
        p.extend(p2.iter().map(|q| *q + Vec3::new(100.0, 0.0, 0.0)));
        t.extend(t2.iter().map(|tri| tri.map(|v| v + base)));
        let fm = FastMarching::new(&p, &t);
        let full = fm.distances(&[(0, 0.0)], f32::INFINITY);
        let cut = fm.distances(&[(0, 0.0)], 7.5);
        assert!(full[base as usize].is_infinite());
        for (v, (&f, &c)) in full.iter().zip(&cut).enumerate().take(base as usize) {
            if f <= 7.4 {
                assert!((f - c).abs() < 1e-5, "vertex {v}: {c} truncated vs {f}");
            } else if f > 7.6 {
                assert!(c.is_infinite(), "vertex {v} at {f} is past the cutoff: {c}");
            }
        }
        assert!(cut.iter().filter(|d| d.is_finite()).count() > 40);
    }

    #[test]
    fn rows_on_several_threads_are_the_rows_of_one() {
        let (p, t) = icosphere(3);
        let mesh = Mesh::new("icosphere", p, t);
        let fm = FastMarching::new(&mesh.positions, &mesh.triangles);
        let points: Vec<SurfacePoint> = (0..7)
            .map(|i| point(&mesh, 97 * i, [0.5, 0.25, 0.25]).0)
            .collect();
        let rows = fm.rows_from(&mesh, &mesh.positions, &points, 1.0, 3);
        for (sp, row) in points.iter().zip(&rows) {
            assert_eq!(*row, fm.distances_from(&mesh, &mesh.positions, sp, 1.0));
        }
    }
}
