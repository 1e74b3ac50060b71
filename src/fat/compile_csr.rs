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
    /// FAP index 0..68 (FAP number − 1).
    pub fap: u32,
    /// Interior interval borders are `borders[border_start .. border_start + border_count]`.
    pub border_start: u32,
    pub border_count: u32,
    /// `border_count + 1` displacements start here in `displacements`.
    pub displacement_start: u32,
}

/// CSR over all vertices of a head, meshes concatenated in head order.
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
        let mut entries = vec![
            FatEntry {
                fap: 0,
                border_start: 0,
                border_count: 0,
                displacement_start: 0
            };
            total
        ];
        let mut borders = Vec::new();
        let mut displacements =
            Vec::with_capacity(fat.meshes.iter().map(|d| d.displacements.len()).sum());
        for def in &fat.meshes {
            let border_start = borders.len() as u32;
            borders.extend_from_slice(&def.interval_borders);
            let scale = fat.fapu.for_fap(def.fap);
            for (k, &v) in def.vertices.iter().enumerate() {
                let row = (mesh_offsets[def.mesh] + v) as usize;
                entries[fill[row] as usize] = FatEntry {
                    fap: def.fap as u32 - 1,
                    border_start,
                    border_count: def.interval_borders.len() as u32,
                    displacement_start: displacements.len() as u32,
                };
                fill[row] += 1;
                displacements.extend(
                    def.displacements_of(k)
                        .iter()
                        .map(|d| (*d * scale).to_array()),
                );
            }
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
