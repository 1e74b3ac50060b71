//! CPU pose of a head for a vector of shown values (68 FAPs, then the head's own viseme and
//! expression weights): the reference the GPU path is tested against.

use super::compile_csr::FatCsr;
use super::table::{Fat, TransformKind, interval_weight};
pub use crate::fap::FapValues;
use crate::head::Head;
use glam::{Mat4, Quat, Vec3};

/// Per-mesh rigid transforms for `values`, `posed_from_deformed` in the head frame: the FAT's
/// transforms composed in table order (a later one applies after an earlier one).
pub fn mesh_transforms(fat: &Fat, mesh_count: usize, values: &FapValues) -> Vec<Mat4> {
    let mut out = vec![Mat4::IDENTITY; mesh_count];
    for t in &fat.transforms {
        let f = values[t.fap as usize - 1];
        if f == 0.0 {
            continue;
        }
        let a = f * fat.fapu.for_fap(t.fap);
        let m = match t.kind {
            TransformKind::Rotation { axis, pivot } => {
                Mat4::from_translation(pivot)
                    * Mat4::from_quat(Quat::from_axis_angle(axis.normalize_or_zero(), a))
                    * Mat4::from_translation(-pivot)
            }
            TransformKind::Translation { direction } => Mat4::from_translation(direction * a),
            TransformKind::Scale { factor, pivot } => {
                Mat4::from_translation(pivot)
                    * Mat4::from_scale(Vec3::ONE + factor * a)
                    * Mat4::from_translation(-pivot)
            }
        };
        for &mesh in &t.meshes {
            if let Some(slot) = out.get_mut(mesh) {
                *slot = m * *slot;
            }
        }
    }
    out
}

/// Posed positions of every mesh, head frame (#meshes lists of #V positions):
/// `P' = M_mesh · (head_from_mesh · P + Σ_entries Σ_k w_k(F) · d_k)`.
pub fn pose(head: &Head, fat: &Fat, csr: &FatCsr, values: &FapValues) -> Vec<Vec<Vec3>> {
    let transforms = mesh_transforms(fat, head.meshes.len(), values);
    (0..head.meshes.len())
        .map(|m| {
            (0..head.meshes[m].positions.len())
                .map(|v| pose_vertex(head, csr, values, m, v, &transforms[m]))
                .collect()
        })
        .collect()
}

/// One vertex `v` of mesh `m`: its rest position in the head frame plus its CSR entries, then
/// `transform` (the mesh's from [`mesh_transforms`]). Shared by every CPU evaluator.
#[inline]
pub fn pose_vertex(
    head: &Head,
    csr: &FatCsr,
    values: &FapValues,
    m: usize,
    v: usize,
    transform: &Mat4,
) -> Vec3 {
    let mesh = &head.meshes[m];
    let row = csr.mesh_offsets[m] as usize + v;
    let rest = mesh.head_from_mesh.transform_point3(mesh.positions[v]);
    pose_row(csr, values, row, rest, transform)
}

/// Row `row` of `csr` (meshes concatenated) from its rest position `rest` (head frame, model
/// units): `transform · (rest + Σ_entries Σ_k w_k(F) · d_k)`, the arithmetic of
/// `shaders/deform.wgsl`.
#[inline]
pub fn pose_row(
    csr: &FatCsr,
    values: &FapValues,
    row: usize,
    rest: Vec3,
    transform: &Mat4,
) -> Vec3 {
    let mut q = rest;
    for e in &csr.entries[csr.row_offsets[row] as usize..csr.row_offsets[row + 1] as usize] {
        let f = values[e.fap as usize];
        if f == 0.0 {
            continue;
        }
        let borders =
            &csr.borders[e.border_start as usize..(e.border_start + e.border_count) as usize];
        for k in 0..=borders.len() {
            q += interval_weight(borders, k, f)
                * Vec3::from(csr.displacements[e.displacement_start as usize + k]);
        }
    }
    transform.transform_point3(q)
}

/// Convenience for one pose: builds the CSR and poses.
pub fn pose_once(head: &Head, fat: &Fat, values: &FapValues) -> Vec<Vec<Vec3>> {
    pose(head, fat, &FatCsr::build(head, fat), values)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fat::table::{FaceDefMesh, FaceDefTransform};
    use crate::head::Mesh;
    use crate::mpeg4::Fapu;

    /// A FAP's number from its name: the tests say which FAP, not an index.
    fn fap(name: &str) -> u8 {
        crate::mpeg4::fap_by_name(name).unwrap().number
    }

    fn setup() -> (Head, Fat) {
        let mesh = Mesh::new("m", vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]]);
        let head = Head {
            source: "t".into(),
            meshes: vec![
                mesh.clone(),
                Mesh {
                    name: "eye".into(),
                    ..mesh
                },
            ],
        };
        let fapu = Fapu::from_distances(1024.0, 1024.0, 1024.0, 2048.0, 1024.0); // MNS = 2 per unit
        let fat = Fat {
            fapu,
            meshes: vec![
                // open_jaw, piecewise: 0.001 per MNS up to 100, then 0.003.
                FaceDefMesh {
                    fap: fap("open_jaw"),
                    mesh: 0,
                    interval_borders: vec![0.0, 100.0],
                    vertices: vec![1],
                    displacements: vec![
                        Vec3::ZERO,
                        Vec3::new(0.0, -0.001, 0.0),
                        Vec3::new(0.0, -0.003, 0.0),
                    ],
                },
            ],
            transforms: vec![FaceDefTransform {
                fap: fap("head_yaw"),
                meshes: vec![1],
                kind: TransformKind::Rotation {
                    axis: Vec3::Y,
                    pivot: Vec3::ZERO,
                },
            }],
        };
        (head, fat)
    }

    #[test]
    fn piecewise_linear_displacement_uses_fapu() {
        let (head, fat) = setup();
        let mut values = [0.0; crate::mpeg4::NUM_CHANNELS];
        values[fap("open_jaw") as usize - 1] = 150.0;
        let posed = pose_once(&head, &fat, &values);
        // 100·2·0.001 + 50·2·0.003 = 0.5 down.
        assert!(
            (posed[0][1] - Vec3::new(1.0, -0.5, 0.0)).length() < 1e-6,
            "{}",
            posed[0][1]
        );
        assert_eq!(posed[0][0], Vec3::ZERO);
        assert_eq!(
            posed[1], head.meshes[1].positions,
            "open_jaw has no entry on mesh 1"
        );
    }

    #[test]
    fn rotation_in_angle_units_turns_x_towards_minus_z() {
        let (head, fat) = setup();
        let mut values = [0.0; crate::mpeg4::NUM_CHANNELS];
        values[fap("head_yaw") as usize - 1] = std::f32::consts::FRAC_PI_2 / 1e-5; // a quarter turn in AU
        let posed = pose_once(&head, &fat, &values);
        assert!(
            (posed[1][1] - Vec3::new(0.0, 0.0, -1.0)).length() < 1e-4,
            "{}",
            posed[1][1]
        );
    }
}
