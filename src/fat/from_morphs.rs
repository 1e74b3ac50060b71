//! Face Animation Tables from FAP-named morph targets (glTF shape keys).
//!
//! A target named after a FAP (its MPEG-4 name, BIFS alias or `fapN`, any case) is the
//! displacement at FAP value `amplitude` (1024 unless `mesh.extras.fapAmplitudes` says
//! otherwise), so its table entry is `d = displacement / (amplitude · FAPU)`, one interval.
//! A target named `viseme_PP` … or `expression_joy` … is the head's own viseme or expression
//! at full strength ([`Channel`]): its table entry is the displacement itself, at weight 1.

use super::table::{FaceDefMesh, Fat};
use crate::head::{Head, Morph};
use crate::mpeg4::{Channel, Fapu};

/// Tables of every FAP-named morph; other names are reported and ignored.
pub fn fat_from_morphs(head: &Head, morphs: &[Morph], fapu: Fapu) -> (Fat, Vec<String>) {
    channel_tables(head, morphs.iter(), fapu, |c| {
        !matches!(c, Channel::Fap(1 | 2))
    })
}

/// Tables of the head's own visemes and expressions only (`viseme_*`, `expression_*` morphs),
/// to add to tables from elsewhere (an FDP, a clone); other targets are left to those.
pub fn fat_from_viseme_morphs(head: &Head, morphs: &[Morph], fapu: Fapu) -> Fat {
    let weights = morphs
        .iter()
        .filter(|m| Channel::by_name(&m.name).is_some_and(|c| c.is_weight()));
    channel_tables(head, weights, fapu, |c| c.is_weight()).0
}

fn channel_tables<'a>(
    head: &Head,
    morphs: impl Iterator<Item = &'a Morph>,
    fapu: Fapu,
    wanted: impl Fn(Channel) -> bool,
) -> (Fat, Vec<String>) {
    let mut warnings = Vec::new();
    let mut meshes = Vec::new();
    for m in morphs {
        let mesh = &head.meshes[m.mesh];
        let Some(channel) = Channel::by_name(&m.name).filter(|&c| wanted(c)) else {
            warnings.push(format!(
                "{}: morph target {:?} names no low-level FAP and no viseme_ or expression_ \
                 (README \"Visemes and expressions\"); ignored",
                mesh.name, m.name
            ));
            continue;
        };
        // A viseme's or expression's target is its displacement at weight 1, whatever amplitude
        // the file gives its FAP targets.
        let scale = match channel.is_weight() {
            true => 1.0,
            false => m.amplitude * fapu.for_fap(channel.number()),
        };
        let (vertices, displacements) = m
            .displacements
            .iter()
            .enumerate()
            .filter(|(_, d)| **d != glam::Vec3::ZERO)
            .map(|(v, d)| (v as u32, mesh.head_from_mesh.transform_vector3(*d) / scale))
            .unzip();
        meshes.push(FaceDefMesh {
            fap: channel.number(),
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
