//! Deformation on the CPU for a CPU adapter (lavapipe, llvmpipe): the library's evaluator
//! (`fat::pose_row`) and the normals gather of `shaders/normals.wgsl`, over the machine's
//! cores, written into the [`Deformer`]'s position and normal buffers.
//!
//! On a CPU adapter the compute shaders run on the same cores as this code, JIT-compiled and
//! several times slower than plain Rust (issue 14: 7–10×), so the GPU path only costs there.

use super::context::Gpu;
use super::deformer::{Deformer, vertex_triangles};
use crate::fat::{FapValues, FatCsr, pose_row};
use crate::head::Head;
use glam::{Mat4, Vec3, Vec4};
use std::sync::Mutex;

/// Below this many rows one thread poses faster than several are started (NOTE: measured on
/// Song, 2 cores: threads cost ~30 µs a frame, Song's 5k rows take ~0.3 ms on one).
const MIN_ROWS_PER_THREAD: usize = 8192;

/// A head's CSR, rest rows and vertex → triangle lists, kept for posing on the CPU.
pub struct CpuDeformer {
    csr: FatCsr,
    /// #rows rest positions, head frame (meshes concatenated).
    rest: Vec<Vec3>,
    /// #rows: the mesh of each row.
    row_mesh: Vec<u32>,
    /// 3 rows per triangle, all meshes.
    triangles: Vec<u32>,
    /// #rows + 1 offsets into `incident` (triangle indices), as the GPU normals pass reads.
    incident_offsets: Vec<u32>,
    incident: Vec<u32>,
    /// This frame's posed positions (w = 1) and unit normals (w = 0), #rows each.
    scratch: Mutex<(Vec<Vec4>, Vec<Vec4>)>,
}

impl CpuDeformer {
    pub fn new(head: &Head, csr: FatCsr) -> CpuDeformer {
        let mut rest = Vec::new();
        let mut row_mesh = Vec::new();
        let mut triangles = Vec::new();
        for (m, mesh) in head.meshes.iter().enumerate() {
            let base = csr.mesh_offsets[m];
            rest.extend(
                mesh.positions
                    .iter()
                    .map(|&p| mesh.head_from_mesh.transform_point3(p)),
            );
            row_mesh.extend(std::iter::repeat_n(m as u32, mesh.positions.len()));
            triangles.extend(mesh.triangles.iter().flat_map(|t| t.map(|v| v + base)));
        }
        let (incident_offsets, incident) = vertex_triangles(rest.len(), &triangles);
        let rows = rest.len();
        CpuDeformer {
            csr,
            rest,
            row_mesh,
            triangles,
            incident_offsets,
            incident,
            scratch: Mutex::new((vec![Vec4::W; rows], vec![Vec4::Z; rows])),
        }
    }

    /// Poses the head for `values` (each FAP in its FAPU) and `transforms` (per mesh,
    /// `posed_from_deformed`) and queues the upload of positions and normals into
    /// `deformer`'s buffers (written at the next submit).
    pub fn upload(&self, gpu: &Gpu, deformer: &Deformer, values: &FapValues, transforms: &[Mat4]) {
        let mut guard = self.scratch.lock().unwrap_or_else(|e| e.into_inner());
        let (positions, normals) = &mut *guard;
        let threads = std::thread::available_parallelism()
            .map_or(1, |n| n.get())
            .min(positions.len() / MIN_ROWS_PER_THREAD)
            .max(1);
        let pose = |first: usize, out: &mut [Vec4]| {
            for (i, p) in out.iter_mut().enumerate() {
                let row = first + i;
                let transform = &transforms[self.row_mesh[row] as usize];
                *p = pose_row(&self.csr, values, row, self.rest[row], transform).extend(1.0);
            }
        };
        for_chunks(positions, threads, &pose);
        let posed: &[Vec4] = positions;
        // The same sum in the same order as `shaders/normals.wgsl`.
        let normal = |first: usize, out: &mut [Vec4]| {
            for (i, n) in out.iter_mut().enumerate() {
                let row = first + i;
                let mut sum = Vec3::ZERO;
                let range = self.incident_offsets[row]..self.incident_offsets[row + 1];
                for &t in &self.incident[range.start as usize..range.end as usize] {
                    let t = 3 * t as usize;
                    let [a, b, c] =
                        [0, 1, 2].map(|k| posed[self.triangles[t + k] as usize].truncate());
                    sum += (b - a).cross(c - a);
                }
                *n = sum.try_normalize().unwrap_or(Vec3::Z).extend(0.0);
            }
        };
        for_chunks(normals, threads, &normal);
        gpu.queue
            .write_buffer(deformer.positions(), 0, bytemuck::cast_slice(positions));
        gpu.queue
            .write_buffer(deformer.normals(), 0, bytemuck::cast_slice(normals));
    }
}

/// `f(first row, rows)` over `out` cut into `threads` contiguous pieces, on scoped threads.
fn for_chunks(out: &mut [Vec4], threads: usize, f: &(dyn Fn(usize, &mut [Vec4]) + Sync)) {
    if threads <= 1 {
        f(0, out);
        return;
    }
    let chunk = out.len().div_ceil(threads);
    std::thread::scope(|s| {
        let mut pieces = out.chunks_mut(chunk).enumerate();
        let mine = pieces.next();
        for (k, piece) in pieces {
            s.spawn(move || f(k * chunk, piece));
        }
        if let Some((_, piece)) = mine {
            f(0, piece);
        }
    });
}
