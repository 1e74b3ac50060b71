//! Re-cloning after an edit of the target's feature points (the feature-point editor): the
//! same steps as [`clone_fat`], keeping from one clone to the next what an edit leaves valid
//! (`clone_memo.rs`): the BVHs and connected pieces of both heads, the source finders while
//! the pairs are the same, the lips' sides while the lip points are, the source's strain per
//! table, which vertices each source table moves.
//!
//! What an edit does change is redone in full: F and G are refitted, and every target vertex
//! is projected through F again and its motion read back through G. F's centres are the
//! target's points, so moving one changes F at every vertex its kernels reach (the default
//! support reaches the whole face); keeping projections F moved "little" makes the tables
//! differ from a full clone's by several per cent near the lips, where the source's motion
//! changes fastest. So a re-clone equals [`clone_fat`] of the same points, to the bit.
//!
//! [`clone_fat`]: super::clone_fat

use super::CloneSource;
use super::clone_error::CloneError;
use super::clone_fat::{CloneReport, clone_fat_with};
use super::clone_memo::CloneMemo;
use super::options::CloneOptions;
use crate::fat::Fat;
use crate::head::{FeaturePoints, Head};
use std::time::{Duration, Instant};

/// What one [`Recloner::reclone`] did.
#[derive(Debug, Clone, Default)]
pub struct RecloneReport {
    /// What cloning reports (pairs, dropped points, warnings, stage times).
    pub clone: CloneReport,
    /// The first clone of this recloner: nothing was there to keep.
    pub first: bool,
    pub total: Duration,
}

/// Clones FATs onto one target again and again as its feature points change.
pub struct Recloner<'a> {
    source: CloneSource<'a>,
    target: &'a Head,
    options: CloneOptions,
    memo: CloneMemo,
    clones: usize,
}

impl<'a> Recloner<'a> {
    pub fn new(source: CloneSource<'a>, target: &'a Head, options: CloneOptions) -> Self {
        Recloner {
            source,
            target,
            options,
            memo: CloneMemo::default(),
            clones: 0,
        }
    }

    /// Clones for `points`: the same tables as [`super::clone_fat`] of them.
    pub fn reclone(&mut self, points: &FeaturePoints) -> Result<(Fat, RecloneReport), CloneError> {
        let start = Instant::now();
        let (fat, clone) = clone_fat_with(
            &self.source,
            self.target,
            points,
            &self.options,
            &|_| {},
            &self.memo,
        )?;
        self.clones += 1;
        let report = RecloneReport {
            clone,
            first: self.clones == 1,
            total: start.elapsed(),
        };
        Ok((fat, report))
    }
}

#[cfg(test)]
mod tests {
    use super::super::clone_fat;
    use super::super::test_face::{face, unit_fat};
    use super::*;
    use crate::fat::FaceDefMesh;
    use crate::head::Label;
    use glam::Vec3;

    /// A source table for `fap` moving the grid's vertices near the mouth, by height.
    fn table(fap: u8, head: &Head) -> FaceDefMesh {
        let p = head.meshes[0].head_positions();
        let vertices: Vec<u32> = (0..p.len() as u32)
            .filter(|&v| p[v as usize].y.abs() <= 2.0)
            .collect();
        let displacements = vertices
            .iter()
            .map(|&v| Vec3::new(0.0, -0.01 * (2.5 - p[v as usize].y.abs()), 0.002))
            .collect();
        FaceDefMesh {
            fap,
            mesh: 0,
            interval_borders: Vec::new(),
            vertices,
            displacements,
        }
    }

    /// Largest entry difference of two FATs over their largest entry; tables, vertices and
    /// their order must be the same.
    fn difference(a: &Fat, b: &Fat) -> f32 {
        assert_eq!(a.meshes.len(), b.meshes.len());
        let (mut worst, mut largest) = (0.0f32, 0.0f32);
        for (s, t) in a.meshes.iter().zip(&b.meshes) {
            assert_eq!((s.fap, s.mesh, &s.vertices), (t.fap, t.mesh, &t.vertices));
            for (x, y) in s.displacements.iter().zip(&t.displacements) {
                largest = largest.max(x.length());
                worst = worst.max(x.distance(*y));
            }
        }
        assert!(largest > 0.0, "the tables move something");
        worst / largest
    }

    #[test]
    fn re_cloning_equals_a_full_clone_first_after_a_point_moves_and_after_one_is_removed() {
        let (source_head, source_points) = face(&[]);
        let fat = unit_fat(vec![table(3, &source_head), table(5, &source_head)]);
        let source = CloneSource {
            head: &source_head,
            fat: &fat,
            feature_points: &source_points,
        };
        let (mut target, mut points) = face(&[]);
        // Another face: wider and longer, so F and G are not the identity.
        for p in &mut target.meshes[0].positions {
            *p *= Vec3::new(1.2, 1.1, 1.0);
        }
        points.declared_fapu = Some(fat.fapu);
        let options = CloneOptions::default();
        let full = |points: &FeaturePoints| {
            clone_fat(&source, &target, points, &options, &|_| {})
                .unwrap()
                .0
        };
        let mut recloner = Recloner::new(source, &target, options);
        let (first, report) = recloner.reclone(&points).unwrap();
        assert!(report.first);
        assert_eq!(difference(&full(&points), &first), 0.0, "first clone");
        // Move the chin one grid step (the lips' points stay, so their sides are kept), then a
        // lip corner (they are found again).
        for (label, dx, dy) in [("2.1", 1, -3), ("2.4", 2, 1)] {
            let (_, moved) = face(&[(label, dx, dy)]);
            let l = Label::parse(label).unwrap();
            points.points.insert(l, moved.points[&l]);
            let (again, report) = recloner.reclone(&points).unwrap();
            assert!(!report.first);
            assert_eq!(
                difference(&full(&points), &again),
                0.0,
                "after moving {label}"
            );
        }
        // Removing a point changes the pairs, so the source finders are built again.
        points.points.remove(&Label::parse("5.2").unwrap());
        let (third, _) = recloner.reclone(&points).unwrap();
        assert_eq!(
            difference(&full(&points), &third),
            0.0,
            "after removing 5.2"
        );
    }
}
