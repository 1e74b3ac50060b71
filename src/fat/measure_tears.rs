//! Tear figures of a head's tables: each FAP posed alone at a strong, comparable value, then
//! [`crate::geometry::tear_metrics_except`] over the skin mesh, edges across a slit left out
//! of the strain. `faplay info` and `faplay bench clone` report these.

use super::evaluate::{FapValues, pose_once};
use super::table::Fat;
use crate::geometry::{TearMetrics, tear_metrics_except};
use crate::head::Head;
use crate::mpeg4::NUM_FAPS;
use glam::Vec3;

/// The share of the head's diagonal the most-moved vertex moves at the value tears are
/// measured at (`faplay bench clone`'s amplitude): a strong but plausible expression.
pub const TEAR_FRACTION: f32 = 0.03;

/// Displacement of every vertex of every mesh for `values` (#meshes × #V, head frame).
pub fn displacement(head: &Head, fat: &Fat, values: &FapValues) -> Vec<Vec<Vec3>> {
    let posed = pose_once(head, fat, values);
    head.meshes
        .iter()
        .zip(posed)
        .map(|(m, p)| {
            m.head_positions()
                .iter()
                .zip(p)
                .map(|(a, b)| b - *a)
                .collect()
        })
        .collect()
}

/// `values` with only `fap` set to `value`.
pub fn one_fap(fap: u8, value: f32) -> FapValues {
    let mut values: FapValues = [0.0; crate::mpeg4::NUM_CHANNELS];
    values[fap as usize - 1] = value;
    values
}

/// The value at which the most-moved vertex (any mesh) moves `fraction` of the head's
/// diagonal; 256 when the FAP moves nothing.
pub fn value_moving(head: &Head, fat: &Fat, fap: u8, fraction: f32) -> f32 {
    let probe = 256.0;
    let m = displacement(head, fat, &one_fap(fap, probe))
        .iter()
        .flatten()
        .map(|d| d.length())
        .fold(0.0f32, f32::max);
    if m <= 0.0 {
        return probe;
    }
    probe * fraction * head.diagonal() / m
}

/// Tear metrics of `values` on mesh `skin`, the edges `skip` names (vertex indices of
/// `skin`; `clone::SlitSides::apart`, across a slit) left out of the strain.
pub fn skin_tears(
    head: &Head,
    fat: &Fat,
    skin: usize,
    values: &FapValues,
    skip: &dyn Fn(u32, u32) -> bool,
) -> TearMetrics {
    let d = displacement(head, fat, values);
    let mesh = &head.meshes[skin];
    tear_metrics_except(&mesh.head_positions(), &mesh.triangles, &d[skin], skip)
}

/// One FAP's tears at its measuring value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FapTears {
    pub fap: u8,
    pub value: f32,
    pub metrics: TearMetrics,
}

/// Every FAP with a table on `skin`, at the value moving [`TEAR_FRACTION`] of the diagonal;
/// `skip` as [`skin_tears`].
pub fn fap_tears(
    head: &Head,
    fat: &Fat,
    skin: usize,
    skip: &dyn Fn(u32, u32) -> bool,
) -> Vec<FapTears> {
    let mut faps: Vec<u8> = fat
        .meshes
        .iter()
        // FAPs only: a head's own viseme and expression channels are authored weights.
        .filter(|d| d.mesh == skin && (3..=NUM_FAPS as u8).contains(&d.fap))
        .map(|d| d.fap)
        .collect();
    faps.sort_unstable();
    faps.dedup();
    faps.into_iter()
        .map(|fap| {
            let value = value_moving(head, fat, fap, TEAR_FRACTION);
            FapTears {
                fap,
                value,
                metrics: skin_tears(head, fat, skin, &one_fap(fap, value), skip),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fat::FaceDefMesh;
    use crate::head::Mesh;
    use crate::mpeg4::Fapu;

    #[test]
    fn a_one_vertex_table_tears_its_edges_at_the_stated_share_of_the_diagonal() {
        // A unit square split in two; FAP 3 moves vertex 2 alone along −y.
        let positions = vec![
            Vec3::ZERO,
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ];
        let head = Head {
            source: "t".into(),
            meshes: vec![Mesh::new("skin", positions, vec![[0, 1, 2], [0, 2, 3]])],
        };
        let fapu = Fapu::from_distances(1.0, 1.0, 1.0, 1.0, 1.0);
        let fat = Fat {
            fapu,
            meshes: vec![FaceDefMesh {
                fap: 3,
                mesh: 0,
                interval_borders: Vec::new(),
                vertices: vec![2],
                displacements: vec![Vec3::new(0.0, -1.0, 0.0)],
            }],
            transforms: Vec::new(),
        };
        let t = fap_tears(&head, &fat, 0, &|_, _| false);
        assert_eq!(t.len(), 1);
        let moved = TEAR_FRACTION * 2f32.sqrt();
        assert!((t[0].metrics.largest - moved).abs() < 1e-5, "{t:?}");
        // Edges 1-2 and 2-3 have length 1, edge 0-2 length √2: the largest strain is `moved`.
        assert!((t[0].metrics.strain_max - moved).abs() < 1e-5, "{t:?}");
        assert_eq!(t[0].metrics.flipped, 0);
    }
}
