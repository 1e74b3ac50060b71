//! What one clone hands the next of the same source and target heads (the feature-point
//! editor re-clones after every edit): the structures that depend on neither head's feature
//! points, or only on the few a key names, each rebuilt exactly as a first clone builds it
//! when its key changes. Reuse never changes a result: [`super::clone_fat`] is a clone with
//! an empty memo.

use super::correspond::SourceFinders;
use super::match_pieces::SourcePiece;
use super::slit_side::{Slit, SlitSide};
use crate::head::{ClosestPoint, FeaturePoints, Head, Label, SurfacePoint};
use std::sync::{Arc, Mutex};

/// One value and the key it was computed for; another key computes it again.
pub(super) struct Keyed<K, V>(Mutex<Option<(K, Arc<V>)>>);

impl<K, V> Default for Keyed<K, V> {
    fn default() -> Self {
        Keyed(Mutex::new(None))
    }
}

impl<K: PartialEq, V> Keyed<K, V> {
    pub fn get(&self, key: K, compute: impl FnOnce() -> V) -> Arc<V> {
        self.try_get(key, || Ok::<V, ()>(compute()))
            .unwrap_or_else(|()| unreachable!("an infallible computation"))
    }

    /// [`Keyed::get`] for a computation that may fail; a failure is not kept.
    pub fn try_get<E>(&self, key: K, compute: impl FnOnce() -> Result<V, E>) -> Result<Arc<V>, E> {
        let mut slot = self.0.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((k, v)) = slot.as_ref()
            && *k == key
        {
            return Ok(v.clone());
        }
        let v = Arc::new(compute()?);
        *slot = Some((key, v.clone()));
        Ok(v)
    }
}

/// Several keyed values (one per matched source piece, per source table).
pub(super) struct KeyedMany<K, V>(Mutex<Vec<(K, Arc<V>)>>);

impl<K, V> Default for KeyedMany<K, V> {
    fn default() -> Self {
        KeyedMany(Mutex::new(Vec::new()))
    }
}

impl<K: PartialEq, V> KeyedMany<K, V> {
    pub fn get(&self, key: K, compute: impl FnOnce() -> V) -> Arc<V> {
        let mut all = self.0.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((_, v)) = all.iter().find(|(k, _)| *k == key) {
            return v.clone();
        }
        let v = Arc::new(compute());
        all.push((key, v.clone()));
        v
    }
}

/// The source finders' inputs: the source skin, the pairs' source points (which pieces are
/// the face) and the source's lip line (which triangles each lip keeps).
pub(super) type FinderKey = (usize, Vec<(Label, SurfacePoint)>, Option<Slit>);

/// Lip sides' inputs: the line, the mesh, and the lip midpoints 2.2 and 2.3 on it.
pub(super) type SidesKey = (Slit, usize, Option<SurfacePoint>, Option<SurfacePoint>);

/// Everything reusable between clones of one source onto one target.
#[derive(Default)]
pub(super) struct CloneMemo {
    /// The target skin's connected pieces (per vertex), by skin mesh.
    pub target_components: Keyed<usize, Vec<u32>>,
    /// Closest points on the target skin, by skin mesh.
    pub target_closest: Keyed<usize, Option<ClosestPoint>>,
    pub source_finders: Keyed<FinderKey, SourceFinders>,
    /// Every connected piece of every source mesh, by source skin.
    pub source_pieces: Keyed<usize, Vec<SourcePiece>>,
    /// The finder of each matched source piece: (mesh, triangles; `None` for all of it).
    pub piece_finders: KeyedMany<(usize, Option<Vec<u32>>), Option<ClosestPoint>>,
    /// The target's vertex sides of its lips.
    pub target_lip_sides: Keyed<SidesKey, Vec<SlitSide>>,
    /// The same for the source skin (correspondence's finders and step 7's roughness).
    pub source_lip_sides: Keyed<SidesKey, Vec<SlitSide>>,
    /// Per source mesh, per vertex: the (table, row) pairs that move it.
    pub source_rows: Keyed<(), Vec<Vec<Vec<(u32, u32)>>>>,
    /// A mesh's edges, by (source or target, mesh).
    pub edges: KeyedMany<(bool, usize), Vec<(u32, u32)>>,
    /// The source skin's edges that cross none of its slits (`smooth_jumps`), by source skin.
    pub source_joined: Keyed<usize, Vec<(u32, u32)>>,
    /// Per source table and interval: the source's vertex strain and the floor below which
    /// roughness does not count (`smooth_jumps`).
    pub source_strain: KeyedMany<(usize, usize), (Vec<f32>, f32)>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::Cell;

    #[test]
    fn a_keyed_value_is_computed_again_only_for_another_key() {
        let memo: Keyed<u32, u32> = Keyed::default();
        let runs = Cell::new(0);
        let square = |k: u32| {
            runs.set(runs.get() + 1);
            k * k
        };
        assert_eq!(*memo.get(3, || square(3)), 9);
        assert_eq!(*memo.get(3, || square(3)), 9);
        assert_eq!(runs.get(), 1);
        assert_eq!(*memo.get(4, || square(4)), 16);
        assert_eq!(runs.get(), 2);
        let failed: Result<_, &str> = memo.try_get(5, || Err("no"));
        assert!(failed.is_err());
        assert_eq!(*memo.get(4, || square(4)), 16, "a failure keeps nothing");
        assert_eq!(runs.get(), 2);
    }
}

impl CloneMemo {
    /// Each vertex's side of the lips of mesh `mesh` of `head` ([`Slit::vertex_sides`]), kept
    /// for the target or the source as `of_target` says; `None` without a lip line.
    pub fn lip_sides(
        &self,
        of_target: bool,
        points: &FeaturePoints,
        head: &Head,
        mesh: usize,
    ) -> Option<Arc<Vec<SlitSide>>> {
        let lips = Slit::lips(points, head)?;
        let at = |l: &str| Label::parse(l).and_then(|l| points.points.get(&l).copied());
        let slot = match of_target {
            true => &self.target_lip_sides,
            false => &self.source_lip_sides,
        };
        Some(slot.get((lips, mesh, at("2.2"), at("2.3")), || {
            lips.vertex_sides(points, head, mesh)
        }))
    }
}
