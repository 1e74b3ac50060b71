//! Face Animation Tables: how each vertex of one head moves per unit of each FAP.
//!
//! Follows MPEG-4's FaceDefTables (ISO/IEC 14496-1 BIFS `FaceDefMesh`, `FaceDefTransform`):
//! a `FaceDefMesh` gives, per vertex it moves, one displacement per interval between
//! `intervalBorders`, piecewise linear in the FAP value; a `FaceDefTransform` moves a whole
//! mesh rigidly, proportionally to the FAP value.
//!
//! Units: a displacement `d` is in model units per FAPU, so FAP value `F` (in FAP units)
//! moves a vertex by `F · FAPU(fap) · d` on its interval. Tables therefore scale with the
//! head's own FAPU, which [`Fat::fapu`] records.

use crate::mpeg4::Fapu;
use glam::Vec3;

/// The animation tables of one head.
#[derive(Debug, Clone, PartialEq)]
pub struct Fat {
    /// FAPU the displacements are expressed in.
    pub fapu: Fapu,
    pub meshes: Vec<FaceDefMesh>,
    /// Applied after the mesh deformations, in this order (each about its own pivot).
    pub transforms: Vec<FaceDefTransform>,
}

/// Sparse per-vertex displacements of one mesh for one FAP.
#[derive(Debug, Clone, PartialEq)]
pub struct FaceDefMesh {
    /// FAP number 3..=68, or a channel of the head's own viseme or expression 69..=90
    /// ([`crate::mpeg4::Channel`]; its value is a weight, its displacements per unit weight).
    pub fap: u8,
    /// Index into `Head::meshes`.
    pub mesh: usize,
    /// Interior interval borders in FAP units, strictly increasing; `n` borders make `n + 1`
    /// intervals, the outer ones unbounded. Empty: one interval, `P' = P + F·FAPU·d`.
    pub interval_borders: Vec<f32>,
    /// Vertices this FAP moves (indices into the mesh's positions), strictly increasing.
    pub vertices: Vec<u32>,
    /// #vertices × (#borders + 1) displacements in the head frame, vertex-major, in model
    /// units per FAPU.
    pub displacements: Vec<Vec3>,
}

impl FaceDefMesh {
    pub fn interval_count(&self) -> usize {
        self.interval_borders.len() + 1
    }

    /// The displacements of the k-th moved vertex, one per interval.
    pub fn displacements_of(&self, k: usize) -> &[Vec3] {
        let n = self.interval_count();
        &self.displacements[k * n..(k + 1) * n]
    }
}

/// A rigid (or scaling) motion of whole meshes for one FAP.
#[derive(Debug, Clone, PartialEq)]
pub struct FaceDefTransform {
    pub fap: u8,
    /// Indices into `Head::meshes`.
    pub meshes: Vec<usize>,
    pub kind: TransformKind,
}

/// What a FAP value `F` does to a mesh, with `a = F · FAPU(fap)` (radians for AU FAPs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TransformKind {
    /// Right-handed rotation by `a` radians about the unit `axis` through `pivot` (head frame).
    Rotation { axis: Vec3, pivot: Vec3 },
    /// Translation by `a · direction` (direction in model units per FAPU).
    Translation { direction: Vec3 },
    /// Scale by `1 + a · factor` per axis about `pivot`.
    Scale { factor: Vec3, pivot: Vec3 },
}

/// The FAP-weight of interval `k` for value `f`: the signed length of `[0, f] ∩ interval k`,
/// so `Σ_k weight_k · d_k` is the piecewise-linear displacement (ISO/IEC 14496-1 FaceDefMesh).
/// `borders` are the interior borders; the same expression is used by `shaders/deform.wgsl`.
#[inline]
pub fn interval_weight(borders: &[f32], k: usize, f: f32) -> f32 {
    let lo = if k == 0 {
        f32::NEG_INFINITY
    } else {
        borders[k - 1]
    };
    let hi = if k == borders.len() {
        f32::INFINITY
    } else {
        borders[k]
    };
    f.clamp(lo, hi) - 0f32.clamp(lo, hi)
}

impl Fat {
    /// FAPs that have a table entry or a transform, ascending.
    pub fn faps(&self) -> Vec<u8> {
        let mut f: Vec<u8> = self
            .meshes
            .iter()
            .map(|m| m.fap)
            .chain(self.transforms.iter().map(|t| t.fap))
            .collect();
        f.sort_unstable();
        f.dedup();
        f
    }

    /// Number of (vertex, FAP) entries, the sparse size a deformer works through.
    pub fn entry_count(&self) -> usize {
        self.meshes.iter().map(|m| m.vertices.len()).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_interval_is_linear() {
        assert_eq!(interval_weight(&[], 0, 300.0), 300.0);
        assert_eq!(interval_weight(&[], 0, -20.0), -20.0);
    }

    #[test]
    fn interval_weights_sum_to_the_value_and_split_at_borders() {
        let b = [-100.0, 0.0, 200.0];
        for f in [-250.0f32, -100.0, -40.0, 0.0, 50.0, 200.0, 900.0] {
            let w: Vec<f32> = (0..4).map(|k| interval_weight(&b, k, f)).collect();
            assert_eq!(w.iter().sum::<f32>(), f, "{f}: {w:?}");
        }
        assert_eq!(
            (0..4)
                .map(|k| interval_weight(&b, k, 300.0))
                .collect::<Vec<_>>(),
            [0.0, 0.0, 200.0, 100.0]
        );
        assert_eq!(
            (0..4)
                .map(|k| interval_weight(&b, k, -150.0))
                .collect::<Vec<_>>(),
            [-50.0, -100.0, 0.0, 0.0]
        );
    }

    #[test]
    fn borders_not_containing_zero_still_measure_from_zero() {
        // Interval 1 is [50, 150]: a value of 100 covers (-inf,50] from 0 to 50, then 50 of [50,150].
        let b = [50.0, 150.0];
        let w: Vec<f32> = (0..3).map(|k| interval_weight(&b, k, 100.0)).collect();
        assert_eq!(w, [50.0, 50.0, 0.0]);
    }
}
