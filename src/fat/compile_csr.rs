//! The sparse FAT as CSR by vertex: for each vertex, its list of (FAP, interval displacements).
//!
//! One format, two evaluators: the CPU reference (`evaluate.rs`) and the GPU deformer walk the
//! same arrays, so one thread per vertex gathers without atomics and cost follows non-zeros.

use super::table::Fat;
use crate::head::Head;

/// One (vertex, FAP) entry. Keep in sync with `shaders/deform.wgsl` (`FatEntry`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct FatEntry {
    /// Channel index 0..90 (FAP number − 1, then the head's visemes and expressions:
    /// [`crate::mpeg4::Channel`]).
    pub fap: u32,
    /// Interior interval borders are `borders[border_start .. border_start + border_count]`.
    pub border_start: u32,
    pub border_count: u32,
    /// `border_count + 1` displacements start here in `displacements`.
    pub displacement_start: u32,
}

/// CSR over all vertices of a head, meshes concatenated in head order. Entries and their
/// displacements are both in row order.
#[derive(Debug, Clone, PartialEq)]
pub struct FatCsr {
    /// #meshes + 1: vertex `v` of mesh `m` is row `mesh_offsets[m] + v`.
    pub mesh_offsets: Vec<u32>,
    /// #rows + 1: entries of row `r` are `entries[row_offsets[r] .. row_offsets[r + 1]]`.
    pub row_offsets: Vec<u32>,
    pub entries: Vec<FatEntry>,
    /// Interval borders in FAP units.
    pub borders: Vec<f32>,
    /// Displacements in the head frame, in model units per FAP unit (the FAT's FAPU folded in).
    pub displacements: Vec<[f32; 3]>,
}

impl FatCsr {
    /// Builds the CSR of `fat` over `head`'s vertices. Entries of one vertex are in FAT order.
    pub fn build(head: &Head, fat: &Fat) -> FatCsr {
        let mut mesh_offsets = vec![0u32];
        for m in &head.meshes {
            mesh_offsets.push(mesh_offsets.last().unwrap() + m.positions.len() as u32);
        }
        let rows = *mesh_offsets.last().unwrap() as usize;
        let mut counts = vec![0u32; rows + 1];
        for def in &fat.meshes {
            for &v in &def.vertices {
                counts[(mesh_offsets[def.mesh] + v) as usize + 1] += 1;
            }
        }
        let mut row_offsets = counts;
        for r in 0..rows {
            row_offsets[r + 1] += row_offsets[r];
        }
        let mut fill = row_offsets.clone();
        let total = row_offsets[rows] as usize;
        // First place each entry (table d, moved vertex k) in its row, then lay the
        // displacements out in entry order, so any row range owns one contiguous run of
        // displacements (the GPU splits tables into chunks by row range).
        let mut source = vec![(0usize, 0usize); total];
        let mut border_starts = Vec::with_capacity(fat.meshes.len());
        let mut borders = Vec::new();
        for (d, def) in fat.meshes.iter().enumerate() {
            border_starts.push(borders.len() as u32);
            borders.extend_from_slice(&def.interval_borders);
            for (k, &v) in def.vertices.iter().enumerate() {
                let row = (mesh_offsets[def.mesh] + v) as usize;
                source[fill[row] as usize] = (d, k);
                fill[row] += 1;
            }
        }
        let mut entries = Vec::with_capacity(total);
        let mut displacements =
            Vec::with_capacity(fat.meshes.iter().map(|d| d.displacements.len()).sum());
        for (d, k) in source {
            let def = &fat.meshes[d];
            entries.push(FatEntry {
                fap: def.fap as u32 - 1,
                border_start: border_starts[d],
                border_count: def.interval_borders.len() as u32,
                displacement_start: displacements.len() as u32,
            });
            let scale = fat.fapu.for_fap(def.fap);
            displacements.extend(
                def.displacements_of(k)
                    .iter()
                    .map(|v| (*v * scale).to_array()),
            );
        }
        FatCsr {
            mesh_offsets,
            row_offsets,
            entries,
            borders,
            displacements,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fat::FaceDefMesh;
    use crate::head::Mesh;
    use crate::mpeg4::Fapu;
    use glam::Vec3;

    #[test]
    fn regression_displacements_follow_row_order_so_row_chunks_are_contiguous() {
        // Two tables over the same vertices: FAT order (by table) differs from row order.
        let mesh = Mesh::new("m", vec![Vec3::ZERO; 3], vec![[0, 1, 2]]);
        let head = Head {
            source: "t".into(),
            meshes: vec![mesh],
        };
        let def = |fap, d: f32| FaceDefMesh {
            fap,
            mesh: 0,
            interval_borders: vec![],
            vertices: vec![0, 2],
            displacements: vec![Vec3::splat(d), Vec3::splat(d + 1.0)],
        };
        let fat = Fat {
            fapu: Fapu::from_distances(1024.0, 1024.0, 1024.0, 1024.0, 1024.0),
            meshes: vec![def(3, 10.0), def(4, 20.0)],
            transforms: vec![],
        };
        let csr = FatCsr::build(&head, &fat);
        assert_eq!(csr.row_offsets, vec![0, 2, 2, 4]);
        let starts: Vec<u32> = csr.entries.iter().map(|e| e.displacement_start).collect();
        assert_eq!(starts, vec![0, 1, 2, 3], "row-major");
        let xs: Vec<f32> = csr.displacements.iter().map(|d| d[0]).collect();
        assert_eq!(xs, vec![10.0, 20.0, 11.0, 21.0]);
    }
}
