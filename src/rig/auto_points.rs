//! Feature points for a head that came with none: placed from landmarks
//! ([`crate::landmarks`]), pupils snapped onto the eyeballs, kept in a cache keyed by the head
//! file's content so the next load reads them back instead of placing them again.

use crate::head::{
    self, FeaturePoints, Head, Label, LoadedFeaturePoints, SidecarPoint, feature_points_json,
};
use crate::landmarks::{FaceModels, PlaceError, PlacedPoints, place_feature_points};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Version of the placement written into cache names: bump it when placement changes, so a
/// cache never hands back points an older placement made.
const PLACEMENT_VERSION: u32 = 2;

/// Points placed automatically, ready for load time and for writing as a sidecar.
#[derive(Debug, Clone)]
pub struct AutoPoints {
    pub loaded: LoadedFeaturePoints,
    /// The sidecar text (head frame positions, method and confidence per point).
    pub sidecar: String,
    /// Points placed with low confidence.
    pub weak: Vec<Label>,
    pub not_placed: Vec<Label>,
}

#[derive(Debug, thiserror::Error)]
pub enum AutoPointsError {
    #[error(transparent)]
    Place(#[from] PlaceError),
    #[error("{file}: writing automatically placed feature points: {source}")]
    Write {
        file: String,
        source: std::io::Error,
    },
}

impl crate::exit::ExitCode for AutoPointsError {
    fn exit_code(&self) -> i32 {
        match self {
            AutoPointsError::Place(e) => e.exit_code(),
            AutoPointsError::Write { .. } => crate::exit::OUTPUT,
        }
    }
}

/// Places feature points on `head` with `models`.
pub fn auto_feature_points(head: &Head, models: &FaceModels) -> Result<AutoPoints, PlaceError> {
    let placed = place_feature_points(head, models)?;
    Ok(from_placed(head, &placed))
}

/// Placed points → feature points, pupils snapped onto their eyeballs where the head has them.
fn from_placed(head: &Head, placed: &PlacedPoints) -> AutoPoints {
    let mut points = FeaturePoints {
        source: format!("{} (placed automatically)", head.source),
        points: placed.points.iter().map(|(l, p)| (*l, p.surface)).collect(),
        anchors: Vec::new(),
        declared_fapu: None,
        snapped: BTreeMap::new(),
    };
    // Every point is snapped by anatomy, not only the pupils: a ray cast toward a lid margin
    // often meets the eyeball bulging between the lids first (on Song every lid point landed
    // on an eyeball, and cloning with them was 30x worse than with authored points).
    let given: BTreeMap<Label, glam::Vec3> = placed
        .points
        .iter()
        .map(|(l, p)| (*l, p.position))
        .collect();
    let notes = super::snap_to_parts(head, &mut points, &given);
    let sidecar_points: Vec<SidecarPoint> = placed
        .points
        .iter()
        .map(|(l, p)| {
            let sp = points.points[l];
            let moved = points.snapped.get(l).copied().unwrap_or(0.0) > 0.0;
            let part = super::Part::of(*l);
            SidecarPoint {
                label: *l,
                mesh: head.meshes[sp.mesh].name.clone(),
                position: sp.position(head),
                method: Some(if moved {
                    let onto = match part {
                        super::Part::Skin => "skin",
                        super::Part::MouthInside => "mouth",
                        _ => "eyeball",
                    };
                    format!("{}+{onto}", p.method)
                } else {
                    p.method.clone()
                }),
                confidence: Some(p.confidence),
            }
        })
        .collect();
    points.snapped.clear();
    AutoPoints {
        sidecar: feature_points_json(&sidecar_points, &placed.not_placed),
        loaded: LoadedFeaturePoints {
            points,
            warnings: notes,
            given: BTreeMap::new(),
        },
        weak: placed.weak(),
        not_placed: placed.not_placed.clone(),
    }
}

/// FNV-1a (64 bit) of a file's bytes: the cache key. Not cryptographic; a cache miss only costs
/// a placement.
fn content_key(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// Where the points of the head file `head_path` are cached in `cache_dir`: named after the
/// file's content (and the placement version), so an edited head is placed again and two heads
/// of the same name never share points.
pub fn cache_path(cache_dir: &Path, head_path: &Path) -> std::io::Result<PathBuf> {
    let bytes = std::fs::read(head_path)?;
    let stem = head_path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    Ok(cache_dir.join(format!(
        "{:016x}-v{PLACEMENT_VERSION}-{stem}.fp.json",
        content_key(&bytes)
    )))
}

/// What load time got: the points and what to tell the user.
pub struct CachedAutoPoints {
    pub loaded: LoadedFeaturePoints,
    pub messages: Vec<String>,
}

/// The head file's automatic points: read back from `cache_dir` when placed before, else
/// placed now and written there (atomically; the cache is faplay's own, never a user's file).
pub fn cached_auto_points(
    head_path: &Path,
    head: &Head,
    cache_dir: &Path,
) -> Result<CachedAutoPoints, AutoPointsError> {
    let name = head_path.display().to_string();
    let cache = cache_path(cache_dir, head_path).map_err(|source| AutoPointsError::Write {
        file: name.clone(),
        source,
    })?;
    if let Ok(loaded) = head::read_feature_points(&cache, head) {
        let messages = vec![format!(
            "{name}: no feature points given; using those placed automatically before ({})",
            cache.display()
        )];
        return Ok(CachedAutoPoints { loaded, messages });
    }
    let models = FaceModels::load().map_err(|source| PlaceError::Model {
        head: name.clone(),
        source,
    })?;
    let auto = auto_feature_points(head, &models)?;
    let write = |source| AutoPointsError::Write {
        file: cache.display().to_string(),
        source,
    };
    std::fs::create_dir_all(cache_dir).map_err(write)?;
    crate::io_atomic::write_atomic(&cache, auto.sidecar.as_bytes()).map_err(write)?;
    let mut messages = vec![format!(
        "{name}: no feature points given; placed {} automatically (written to {}; copy it to {} to edit them)",
        auto.loaded.points.points.len(),
        cache.display(),
        head::sidecar_path(head_path).display()
    )];
    messages.extend(describe_doubts(&name, &auto));
    Ok(CachedAutoPoints {
        loaded: auto.loaded,
        messages,
    })
}

/// Warnings for the weak points, by name.
pub fn describe_doubts(name: &str, auto: &AutoPoints) -> Vec<String> {
    if auto.weak.is_empty() {
        return Vec::new();
    }
    let labels: Vec<String> = auto.weak.iter().map(|l| l.to_string()).collect();
    vec![format!(
        "{name}: automatically placed points with low confidence (check them): {}",
        labels.join(", ")
    )]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cache_key_follows_the_content() {
        assert_ne!(content_key(b"v 0 0 0"), content_key(b"v 0 0 1"));
        assert_eq!(content_key(b""), 0xcbf2_9ce4_8422_2325);
    }
}
