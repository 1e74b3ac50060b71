//! Face Animation Tables from FAP-named morph targets (glTF shape keys).
//!
//! A target named after a FAP (its MPEG-4 name, BIFS alias or `fapN`, any case) is the
//! displacement at FAP value `amplitude` (1024 unless `mesh.extras.fapAmplitudes` says
//! otherwise), so its table entry is `d = displacement / (amplitude · FAPU)`, one interval.

use super::table::{FaceDefMesh, Fat};
use crate::head::{Head, Morph};
use crate::mpeg4::{self, Fapu};

/// Tables of every FAP-named morph; other names are reported and ignored.
pub fn fat_from_morphs(head: &Head, morphs: &[Morph], fapu: Fapu) -> (Fat, Vec<String>) {
    let mut warnings = Vec::new();
    let mut meshes = Vec::new();
    for m in morphs {
        let mesh = &head.meshes[m.mesh];
        let Some(info) = mpeg4::fap_by_name(&m.name).filter(|f| f.number > 2) else {
            warnings.push(format!(
                "{}: morph target {:?} names no low-level FAP; ignored",
                mesh.name, m.name
            ));
            continue;
        };
        let scale = m.amplitude * fapu.for_fap(info.number);
        let (vertices, displacements) = m
            .displacements
            .iter()
            .enumerate()
            .filter(|(_, d)| **d != glam::Vec3::ZERO)
            .map(|(v, d)| (v as u32, mesh.head_from_mesh.transform_vector3(*d) / scale))
            .unzip();
        meshes.push(FaceDefMesh {
            fap: info.number,
            mesh: m.mesh,
            interval_borders: Vec::new(),
            vertices,
            displacements,
        });
    }
    (
        Fat {
            fapu,
            meshes,
            transforms: Vec::new(),
        },
        warnings,
    )
}
