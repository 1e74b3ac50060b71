//! Surface distances from feature points: multi-source Dijkstra on mesh edges, truncated.
//!
//! The paper computes all pairs with Floyd's algorithm, O(N³); one Dijkstra per feature point,
//! stopped at the cutoff (the RBF support radius), is O(N log N) each. Edge paths overestimate
//! true geodesics by a few percent on irregular meshes, consistently on both heads. Seeds are
//! surface points: the three corners of the point's triangle start at their straight-line
//! distance to it, so a point inside a triangle is handled without inserting a vertex.
//!
//! Cloning now uses `FastMarching` (fast_marching.rs), which follows straight paths across
//! triangles; edge paths stay as the cheaper upper bound and the accuracy tests' baseline.

use crate::head::{Mesh, SurfacePoint};
use glam::Vec3;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Undirected edge adjacency of a mesh, built once (CSR).
pub struct EdgeGraph {
    offsets: Vec<u32>,
    neighbours: Vec<(u32, f32)>,
}

impl EdgeGraph {
    /// Edges of `triangles` over `positions` (#V, any frame), lengths Euclidean.
    pub fn new(positions: &[Vec3], triangles: &[[u32; 3]]) -> EdgeGraph {
        let mut edges: Vec<(u32, u32)> = Vec::with_capacity(triangles.len() * 6);
        for t in triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                if a != b {
                    edges.push((a, b));
                    edges.push((b, a));
                }
            }
        }
        edges.sort_unstable();
        edges.dedup();
        let mut offsets = vec![0u32; positions.len() + 1];
        for &(a, _) in &edges {
            offsets[a as usize + 1] += 1;
        }
        for i in 0..positions.len() {
            offsets[i + 1] += offsets[i];
        }
        let neighbours = edges
            .iter()
            .map(|&(a, b)| (b, positions[a as usize].distance(positions[b as usize])))
            .collect();
        EdgeGraph {
            offsets,
            neighbours,
        }
    }

    fn around(&self, v: u32) -> &[(u32, f32)] {
        &self.neighbours[self.offsets[v as usize] as usize..self.offsets[v as usize + 1] as usize]
    }

    /// Distances (#V) from `seeds` (vertex, initial distance), `f32::INFINITY` beyond `cutoff`
    /// or where the surface does not connect.
    pub fn distances(&self, seeds: &[(u32, f32)], cutoff: f32) -> Vec<f32> {
        let n = self.offsets.len() - 1;
        let mut dist = vec![f32::INFINITY; n];
        let mut heap = BinaryHeap::new();
        for &(v, d) in seeds {
            if d < dist[v as usize] {
                dist[v as usize] = d;
                heap.push(Item(d, v));
            }
        }
        while let Some(Item(d, v)) = heap.pop() {
            if d > dist[v as usize] || d > cutoff {
                continue;
            }
            for &(w, len) in self.around(v) {
                let nd = d + len;
                if nd < dist[w as usize] && nd <= cutoff {
                    dist[w as usize] = nd;
                    heap.push(Item(nd, w));
                }
            }
        }
        dist
    }

    /// Distances from a surface point of `mesh` (its triangle's corners seed the search).
    pub fn distances_from(
        &self,
        mesh: &Mesh,
        positions: &[Vec3],
        at: &SurfacePoint,
        cutoff: f32,
    ) -> Vec<f32> {
        let tri = mesh.triangles[at.triangle as usize];
        let p = at.locate(positions, &mesh.triangles);
        let seeds: Vec<(u32, f32)> = tri
            .iter()
            .map(|&v| (v, p.distance(positions[v as usize])))
            .collect();
        self.distances(&seeds, cutoff)
    }
}

/// Min-heap entry (distance, vertex).
#[derive(PartialEq)]
struct Item(f32, u32);

impl Eq for Item {}

impl PartialOrd for Item {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Item {
    fn cmp(&self, other: &Self) -> Ordering {
        other.0.total_cmp(&self.0).then(other.1.cmp(&self.1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An n × n grid of unit-spaced vertices in the plane z = 0, each square split in two.
    fn grid(n: u32, spacing: f32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let p = (0..n * n)
            .map(|i| Vec3::new((i % n) as f32 * spacing, (i / n) as f32 * spacing, 0.0))
            .collect();
        let mut t = Vec::new();
        for y in 0..n - 1 {
            for x in 0..n - 1 {
                let i = y * n + x;
                t.push([i, i + 1, i + n + 1]);
                t.push([i, i + n + 1, i + n]);
            }
        }
        (p, t)
    }

    #[test]
    fn plane_distances_are_the_shortest_edge_paths() {
        let h = 0.1;
        let (p, t) = grid(41, h);
        let g = EdgeGraph::new(&p, &t);
        let centre = 20 * 41 + 20;
        let d = g.distances(&[(centre, 0.0)], f32::INFINITY);
        for (v, &dv) in d.iter().enumerate() {
            let (dx, dy) = ((v % 41) as f32 - 20.0, (v / 41) as f32 - 20.0);
            // This grid's diagonals run along +x+y only: paths there take min(|dx|,|dy|)
            // diagonals, elsewhere they are Manhattan.
            let cells = if dx * dy >= 0.0 {
                let (a, b) = (dx.abs().max(dy.abs()), dx.abs().min(dy.abs()));
                a - b + b * std::f32::consts::SQRT_2
            } else {
                dx.abs() + dy.abs()
            };
            assert!(
                (dv - cells * h).abs() < 1e-4,
                "vertex {v}: {dv} vs {}",
                cells * h
            );
            // And never shorter than the true (Euclidean) distance on the plane.
            assert!(dv >= p[v].distance(p[centre as usize]) - 1e-4);
        }
    }

    #[test]
    fn cutoff_truncates_and_disconnected_parts_stay_infinite() {
        let (mut p, mut t) = grid(5, 1.0);
        let (p2, t2) = grid(3, 1.0);
        let base = p.len() as u32;
        p.extend(p2.iter().map(|q| *q + Vec3::new(100.0, 0.0, 0.0)));
        t.extend(t2.iter().map(|tri| tri.map(|v| v + base)));
        let d = EdgeGraph::new(&p, &t).distances(&[(0, 0.0)], 2.5);
        assert_eq!(d[1], 1.0);
        assert!(d[4].is_infinite(), "4 units away is past the cutoff");
        assert!(d[base as usize].is_infinite());
    }
}
