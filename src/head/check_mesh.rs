//! What every loader does last: refuse heads that cannot be drawn, repair what can be repaired
//! without touching the file's vertices, and count the oddities that are kept.
//!
//! Repairs change triangle lists only, never positions, their count or their order, so
//! anything written (OBJ, FAT JSON, glTF morphs) still matches the file vertex for vertex.

use super::load_head::HeadError;
use super::mesh::{Head, Mesh};
use std::collections::HashMap;

/// Applies the checks and repairs to a freshly loaded head; repairs are reported in
/// `warnings`, each naming the file and mesh.
pub(crate) fn finish_head(head: &mut Head, warnings: &mut Vec<String>) -> Result<(), HeadError> {
    let file = head.source.clone();
    for mesh in &mut head.meshes {
        if !mesh.head_from_mesh.is_finite() {
            return Err(HeadError::invalid(
                &file,
                format!("mesh {}: its transform is not finite", mesh.name),
            ));
        }
        // Finite file coordinates can still overflow once transformed (scale 1e30).
        if let Some(k) = mesh
            .head_positions()
            .iter()
            .position(|p| !p.is_finite() || p.abs().max_element() > MAX_COORDINATE)
        {
            return Err(HeadError::invalid(
                &file,
                format!(
                    "mesh {}: vertex {k} lies beyond ±{MAX_COORDINATE:e} in the head frame \
                     (coordinates or transforms too large to draw)",
                    mesh.name
                ),
            ));
        }
        let dropped = drop_repeated_corners(mesh);
        if let Some((count, first, corners)) = dropped {
            warnings.push(format!(
                "{file}: mesh {}: dropped {count} triangles with a repeated corner (first: \
                 triangle {first}, vertices {corners:?}); they have no area; vertices kept",
                mesh.name
            ));
        }
    }
    if head.triangle_count() == 0 {
        return Err(HeadError::NoTriangles {
            file,
            vertices: head.vertex_count(),
        });
    }
    Ok(())
}

/// Coordinates beyond this (in the head frame) would overflow f32 in lengths, normals and
/// the camera fit: 1e18 squared is still finite.
pub const MAX_COORDINATE: f32 = 1e18;

/// Removes triangles that use one vertex twice, keeping `triangle_uvs` and the material
/// ranges in step. Returns (count, index of the first in the file's triangle order, its
/// corners) when any were removed.
fn drop_repeated_corners(mesh: &mut Mesh) -> Option<(usize, usize, [u32; 3])> {
    let bad = |t: &[u32; 3]| t[0] == t[1] || t[1] == t[2] || t[0] == t[2];
    let first = mesh.triangles.iter().position(bad)?;
    let corners = mesh.triangles[first];
    let keep: Vec<bool> = mesh.triangles.iter().map(|t| !bad(t)).collect();
    let has_uvs = mesh.triangle_uvs.len() == mesh.triangles.len();
    let mut kept = 0u32;
    let mut new_index = Vec::with_capacity(keep.len() + 1);
    for &k in &keep {
        new_index.push(kept);
        kept += k as u32;
    }
    new_index.push(kept);
    let mut k = keep.iter();
    mesh.triangles
        .retain(|_| *k.next().expect("one flag per triangle"));
    if has_uvs {
        let mut k = keep.iter();
        mesh.triangle_uvs
            .retain(|_| *k.next().expect("one flag per triangle"));
    }
    for r in &mut mesh.material_ranges {
        r.start = new_index[r.start as usize];
        r.end = new_index[r.end as usize];
    }
    mesh.material_ranges.retain(|r| r.end > r.start);
    if mesh.material_ranges.is_empty() {
        // Every triangle went: one empty range keeps "ranges cover the triangles" true.
        mesh.material_ranges.push(super::mesh::MaterialRange {
            start: 0,
            end: 0,
            material: 0,
        });
    }
    Some((keep.len() - kept as usize, first, corners))
}

/// Most meshes one head may have; real heads have tens. Instancing (VRML `USE`, glTF nodes
/// listed twice) can multiply a few lines into millions.
pub const MAX_MESHES: usize = 10_000;
/// Most vertices and triangles, all meshes together (each 16 Mi: several GB of GPU buffers).
pub const MAX_ELEMENTS: usize = 1 << 24;

/// Running totals of what a loader has built, so instancing cannot exhaust memory.
#[derive(Default)]
pub(crate) struct Budget {
    meshes: usize,
    vertices: usize,
    triangles: usize,
}

impl Budget {
    /// Counts `mesh` in; `Err` (naming the mesh) once a limit is passed.
    pub(crate) fn add(&mut self, file: &str, mesh: &Mesh) -> Result<(), HeadError> {
        self.meshes += 1;
        self.vertices += mesh.positions.len();
        self.triangles += mesh.triangles.len();
        let what = if self.meshes > MAX_MESHES {
            format!("more than {MAX_MESHES} meshes")
        } else if self.vertices > MAX_ELEMENTS || self.triangles > MAX_ELEMENTS {
            format!("more than {MAX_ELEMENTS} vertices or triangles")
        } else {
            return Ok(());
        };
        Err(HeadError::invalid(
            file,
            format!(
                "mesh {}: the head has {what} (instanced too often?)",
                mesh.name
            ),
        ))
    }
}

/// `name`, or `name@2`, `name@3`, … when taken: unique mesh names in O(1) per mesh (a file
/// with a million `o a` lines must not take a million squared steps).
#[derive(Default)]
pub(crate) struct UniqueNames {
    taken: std::collections::HashSet<String>,
    next: HashMap<String, usize>,
}

impl UniqueNames {
    pub(crate) fn make(&mut self, name: &str) -> String {
        let mut unique = name.to_string();
        while self.taken.contains(&unique) {
            let k = self.next.entry(name.to_string()).or_insert(1);
            *k += 1;
            unique = format!("{name}@{k}");
        }
        self.taken.insert(unique.clone());
        unique
    }
}

/// Oddities a head may have that are kept as they are: they draw correctly, but they explain
/// surprises (a seam under motion, a clone that skips a piece). `faplay info` prints them.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct MeshStats {
    /// Triangles with three distinct corners but (near) zero area: they may open up when the
    /// face moves, and area-weighted normals ignore them meanwhile.
    pub zero_area: usize,
    /// Edges shared by more than two triangles.
    pub non_manifold_edges: usize,
    /// Connected pieces (through shared vertices).
    pub pieces: usize,
    /// Vertices at exactly the position of an earlier vertex (seams): not welded, so each
    /// moves by its own table entries.
    pub duplicate_vertices: usize,
    /// Vertices no triangle uses.
    pub unused_vertices: usize,
}

impl MeshStats {
    pub fn of(mesh: &Mesh) -> MeshStats {
        let n = mesh.positions.len();
        let p = &mesh.positions;
        let edge_sum: f32 = mesh
            .triangles
            .iter()
            .map(|t| p[t[0] as usize].distance(p[t[1] as usize]))
            .sum();
        let scale = (edge_sum / mesh.triangles.len().max(1) as f32).max(f32::MIN_POSITIVE);
        let zero_area = mesh
            .triangles
            .iter()
            .filter(|t| {
                let [a, b, c] = t.map(|i| p[i as usize]);
                // Twice the area against the squared edge scale: relative, so units do not matter.
                (b - a).cross(c - a).length() <= 1e-6 * scale * scale
            })
            .count();
        let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
        for t in &mesh.triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                *edges.entry((a.min(b), a.max(b))).or_default() += 1;
            }
        }
        let non_manifold_edges = edges.values().filter(|&&c| c > 2).count();
        // Union-find over triangle corners.
        let mut parent: Vec<u32> = (0..n as u32).collect();
        fn root(parent: &mut [u32], mut i: u32) -> u32 {
            while parent[i as usize] != i {
                parent[i as usize] = parent[parent[i as usize] as usize];
                i = parent[i as usize];
            }
            i
        }
        let mut used = vec![false; n];
        for t in &mesh.triangles {
            for &i in t {
                used[i as usize] = true;
            }
            for k in 1..3 {
                let (a, b) = (root(&mut parent, t[0]), root(&mut parent, t[k]));
                parent[a as usize] = b;
            }
        }
        let pieces = (0..n as u32)
            .filter(|&i| used[i as usize] && root(&mut parent, i) == i)
            .count();
        let mut seen = std::collections::HashSet::with_capacity(n);
        let duplicate_vertices = p
            .iter()
            .filter(|v| !seen.insert(v.to_array().map(f32::to_bits)))
            .count();
        MeshStats {
            zero_area,
            non_manifold_edges,
            pieces,
            duplicate_vertices,
            unused_vertices: used.iter().filter(|u| !**u).count(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::head::MaterialRange;
    use glam::Vec3;

    fn quad_with(triangles: Vec<[u32; 3]>) -> Mesh {
        Mesh::new(
            "m",
            vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y],
            triangles,
        )
    }

    #[test]
    fn repeated_corner_triangles_go_with_their_uvs_and_ranges() {
        let mut m = quad_with(vec![[0, 1, 2], [1, 1, 3], [0, 2, 3], [2, 2, 2]]);
        m.uvs = vec![glam::Vec2::ZERO; 4];
        m.triangle_uvs = vec![[0, 1, 2], [3, 3, 3], [0, 2, 3], [1, 1, 1]];
        m.materials.push(Default::default());
        m.material_ranges = vec![
            MaterialRange {
                start: 0,
                end: 2,
                material: 0,
            },
            MaterialRange {
                start: 2,
                end: 4,
                material: 1,
            },
        ];
        assert_eq!(drop_repeated_corners(&mut m), Some((2, 1, [1, 1, 3])));
        assert_eq!(m.triangles, [[0, 1, 2], [0, 2, 3]]);
        assert_eq!(m.triangle_uvs, [[0, 1, 2], [0, 2, 3]]);
        let r: Vec<(u32, u32, u32)> = m
            .material_ranges
            .iter()
            .map(|r| (r.start, r.end, r.material))
            .collect();
        assert_eq!(r, [(0, 1, 0), (1, 2, 1)]);
        assert_eq!(m.positions.len(), 4, "vertices are never touched");
    }

    #[test]
    fn stats_count_what_is_kept() {
        // Two triangles on edge 0-2, a third on it too (non-manifold), a zero-area sliver,
        // a separate triangle, an unused vertex and a duplicate of vertex 1.
        let mut m = quad_with(vec![[0, 1, 2], [0, 2, 3], [2, 0, 4], [0, 1, 5], [6, 7, 8]]);
        m.positions.extend([
            Vec3::new(1.0, 1.0, 1.0),
            Vec3::new(0.5, 0.0, 0.0),
            Vec3::new(5.0, 0.0, 0.0),
            Vec3::new(6.0, 0.0, 0.0),
            Vec3::new(5.0, 1.0, 0.0),
            Vec3::X,
        ]);
        let s = MeshStats::of(&m);
        assert_eq!(
            s,
            MeshStats {
                zero_area: 1,
                non_manifold_edges: 1,
                pieces: 2,
                duplicate_vertices: 1,
                unused_vertices: 1,
            }
        );
    }
}
