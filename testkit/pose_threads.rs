//! The CPU pose of [`faplay::fat::pose`] split over threads by row ranges, for the benchmark's
//! multi-thread CPU column. Same arithmetic per vertex, so the result is bit-identical.

use faplay::fat::{FapValues, Fat, FatCsr, mesh_transforms, pose_vertex};
use faplay::head::Head;
use glam::{Mat4, Vec3};

/// Rows per work item: small enough to balance, large enough to keep the overhead out.
const CHUNK_ROWS: usize = 4096;

/// [`faplay::fat::pose`] on up to `threads` threads (`std::thread::scope`; 0 or 1: this one).
pub fn pose_threads(
    head: &Head,
    fat: &Fat,
    csr: &FatCsr,
    values: &FapValues,
    threads: usize,
) -> Vec<Vec<Vec3>> {
    let transforms = mesh_transforms(fat, head.meshes.len(), values);
    let mut out: Vec<Vec<Vec3>> = head
        .meshes
        .iter()
        .map(|m| vec![Vec3::ZERO; m.positions.len()])
        .collect();
    // Work items (mesh, first vertex, output rows), dealt round-robin to the threads.
    let mut items: Vec<(usize, usize, &mut [Vec3])> = Vec::new();
    for (m, rows) in out.iter_mut().enumerate() {
        for (c, chunk) in rows.chunks_mut(CHUNK_ROWS).enumerate() {
            items.push((m, c * CHUNK_ROWS, chunk));
        }
    }
    let threads = threads.clamp(1, items.len().max(1));
    let mut buckets: Vec<Vec<(usize, usize, &mut [Vec3])>> =
        (0..threads).map(|_| Vec::new()).collect();
    for (i, item) in items.into_iter().enumerate() {
        buckets[i % threads].push(item);
    }
    let work = |bucket: Vec<(usize, usize, &mut [Vec3])>| {
        for (m, first, rows) in bucket {
            pose_rows(head, csr, values, m, &transforms[m], first, rows);
        }
    };
    let mut buckets = buckets.into_iter();
    let mine = buckets.next().unwrap_or_default();
    std::thread::scope(|s| {
        for bucket in buckets {
            s.spawn(|| work(bucket));
        }
        work(mine);
    });
    out
}

/// Vertices `first .. first + out.len()` of mesh `m`, exactly as `fat::pose` computes them.
fn pose_rows(
    head: &Head,
    csr: &FatCsr,
    values: &FapValues,
    m: usize,
    transform: &Mat4,
    first: usize,
    out: &mut [Vec3],
) {
    for (i, slot) in out.iter_mut().enumerate() {
        *slot = pose_vertex(head, csr, values, m, first + i, transform);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faplay::fat::{FaceDefMesh, FaceDefTransform, TransformKind, pose};
    use faplay::head::Mesh;
    use faplay::mpeg4::{Fapu, NUM_FAPS};

    #[test]
    fn equals_the_single_thread_pose_bit_for_bit() {
        // Two meshes, one spanning several chunks, a piecewise table and a rotation.
        let n = 2 * CHUNK_ROWS + 17;
        let positions: Vec<Vec3> = (0..n).map(|i| Vec3::new(i as f32, 0.5, -1.0)).collect();
        let triangles: Vec<[u32; 3]> = (0..n as u32 - 2).map(|i| [i, i + 1, i + 2]).collect();
        let big = Mesh::new("big", positions, triangles);
        let small = Mesh::new("small", vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]]);
        let head = Head {
            source: "t".into(),
            meshes: vec![big, small],
        };
        let vertices: Vec<u32> = (0..n as u32).step_by(3).collect();
        let displacements = vertices
            .iter()
            .flat_map(|&v| [Vec3::splat(v as f32 * 1e-3), Vec3::new(0.0, -0.01, 0.02)])
            .collect();
        let fat = Fat {
            fapu: Fapu::from_distances(1024.0, 1024.0, 1024.0, 2048.0, 1024.0),
            meshes: vec![FaceDefMesh {
                fap: 3,
                mesh: 0,
                interval_borders: vec![100.0],
                vertices,
                displacements,
            }],
            transforms: vec![FaceDefTransform {
                fap: 49,
                meshes: vec![1],
                kind: TransformKind::Rotation {
                    axis: Vec3::Y,
                    pivot: Vec3::ZERO,
                },
            }],
        };
        let csr = FatCsr::build(&head, &fat);
        let values =
            faplay::mpeg4::fap_vector(&[("open_jaw", 170.0), ("head_yaw", 12345.0)]).unwrap();
        let one = pose(&head, &fat, &csr, &values);
        for threads in [0, 1, 2, 3, 64] {
            assert_eq!(
                pose_threads(&head, &fat, &csr, &values, threads),
                one,
                "{threads}"
            );
        }
    }
}
