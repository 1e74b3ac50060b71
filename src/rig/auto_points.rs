//! Feature points for a head that came with none: placed from landmarks
//! ([`crate::landmarks`]), pupils snapped onto the eyeballs, kept in a cache keyed by the head
//! file's content so the next load reads them back instead of placing them again.

use crate::head::{
    self, FeaturePoints, Head, Label, LoadedFeaturePoints, SidecarPoint, feature_points_json,
};
use crate::landmarks::{
    FaceModels, PlaceError, PlacedPoint, PlacedPoints, WEAK_CONFIDENCE, place_feature_points,
};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Version of the placement written into cache names: bump it when placement changes, so a
/// cache never hands back points an older placement made.
const PLACEMENT_VERSION: u32 = 5;

/// Points taken from the template fit ([`crate::clone::fit_template_points`]) rather than
/// from landmarks: the nostrils and the nose's bottom, which a front view sees from below at a
/// grazing angle; the upper lip's inner contour (middle and midpoints) and outer midpoints,
/// which a front view sees behind or along the lip's front; and the upper lids' middles, where
/// the landmark model's lid contour and the snapping onto the lid disagree most.
/// NOTE: chosen point by point from `faplay bench fp --compare-sources` (landmarks, template
/// with the point's group left out of the anchors, and their midpoint, on every case), judged
/// on the heads that are not ICT's own (Song, Surrey identities, stylised), since ICT's
/// identities share the template's mesh and annotation. The nose: Surrey 8–14 → 1–5 % of
/// ES0. The upper lip: 2.2 8–10 → 0–3 on Song and Surrey; 2.6 / 2.7 and 8.5 / 8.6 better on
/// the Surrey heads and ICT's, 8.5 / 8.6 worse on Song (9 → 13: its FDP reads the outer
/// midpoints higher). The upper lids 3.1 / 3.2: template better on 7 of the 10 judged
/// figures, mean 6.1 / 8.3 → 4.1 / 4.1; bench fp's human median 4.2 → 4.0, eyes 3.8 → 3.5,
/// Song 6.9 → 6.6, no cloning ratio worse. The chin 2.1 (judged 14.0 → 6.7 median) made Song
/// 20 → 28 and its warped clones 24 → 26× and 32 → 37×, the jaw, the brows, the eye corners,
/// the lower lid and lip and the nose tip were better on some heads and worse on others, and
/// the jaw corners 2.13/2.14 landed 40–96 % of ES0 from the Surrey model's contour vertices (a
/// different reading of "corner of the jaw").
pub const FROM_TEMPLATE: [&str; 10] = [
    "2.2", "2.6", "2.7", "3.1", "3.2", "8.5", "8.6", "9.1", "9.2", "9.15",
];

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

/// Places feature points on `head` with `models`: landmarks first, then the points of
/// [`FROM_TEMPLATE`] from the bundled ICT-FaceKit head fitted onto `head`, pinned at the
/// other landmark points. A fit that fails leaves the landmark points and
/// says why in the warnings.
pub fn auto_feature_points(head: &Head, models: &FaceModels) -> Result<AutoPoints, PlaceError> {
    let from_template: Vec<Label> = FROM_TEMPLATE
        .iter()
        .filter_map(|s| Label::parse(s))
        .collect();
    Ok(points_with_template(
        head,
        &landmark_points(head, models)?,
        &from_template,
    ))
}

/// The first stage of [`auto_feature_points`]: every point the landmark model places, snapped
/// onto its part. Kept apart so that one placement can be finished several ways
/// (`faplay bench fp --compare-sources`).
#[derive(Debug, Clone)]
pub struct LandmarkPoints {
    placed: PlacedPoints,
    points: FeaturePoints,
    notes: Vec<String>,
}

/// Places the landmark model's points on `head` and snaps each onto its part.
pub fn landmark_points(head: &Head, models: &FaceModels) -> Result<LandmarkPoints, PlaceError> {
    let placed = place_feature_points(head, models)?;
    let (points, notes) = snap_placed(head, &placed);
    Ok(LandmarkPoints {
        placed,
        points,
        notes,
    })
}

/// The second stage: `from_template`'s points replaced by (or, where no landmark marks them,
/// added from) the bundled ICT head fitted onto `head`, pinned at the landmark points. Empty
/// `from_template`: the landmark points alone.
pub fn points_with_template(
    head: &Head,
    landmarks: &LandmarkPoints,
    from_template: &[Label],
) -> AutoPoints {
    let LandmarkPoints {
        mut placed,
        mut points,
        mut notes,
    } = landmarks.clone();
    if from_template.is_empty() {
        return assemble(head, &placed, points, notes);
    }
    match from_template_fit(head, &placed, &points, from_template) {
        // Already on the skin (the closest points of its face): not snapped again.
        Ok(found) => {
            for (label, point) in found {
                placed.not_placed.retain(|l| *l != label);
                points.points.insert(label, point.surface);
                points.snapped.remove(&label);
                placed.points.insert(label, point);
            }
        }
        Err(why) => notes.push(format!(
            "{}: the points {} stay as the landmarks placed them: fitting the template head failed: {why}",
            head.source,
            from_template
                .iter()
                .map(|l| l.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        )),
    }
    assemble(head, &placed, points, notes)
}

/// `wanted`'s points read off the bundled ICT head fitted onto `head`, anchored at
/// `snapped`'s other points. Confidence: the median of the confident anchors' × how close the
/// fitted template lay to `head`'s surface there (exp(−distance / 0.1 ES0), as the views'
/// agreement).
fn from_template_fit(
    head: &Head,
    placed: &PlacedPoints,
    snapped: &FeaturePoints,
    wanted: &[Label],
) -> Result<BTreeMap<Label, PlacedPoint>, String> {
    let (template, template_points) = super::ict_head_and_points().map_err(|e| e.to_string())?;
    // Every placed point pins the fit, the weak ones too: on a head whose mouth and nose came
    // out weak (ICT identity002: all but one of them), the confident points alone are the eyes
    // and brows, and a face pinned only there swings about them (the nose 38–58 % of ES0 off).
    // NOTE: with every point, bench fp's human median is 4.2 against 4.4 % of ES0 with the
    // confident ones only, and no case's worst point got worse.
    let mut confidences: Vec<f32> = snapped
        .points
        .keys()
        .filter_map(|l| placed.points.get(l).map(|p| p.confidence))
        .filter(|&c| c >= WEAK_CONFIDENCE)
        .collect();
    confidences.sort_by(f32::total_cmp);
    let median = confidences
        .get(confidences.len() / 2)
        .copied()
        .unwrap_or(0.0);
    // The fit is of the face's skin: pupils, teeth and tongue do not pin it.
    let on_skin = FeaturePoints {
        points: snapped
            .points
            .iter()
            .filter(|(l, _)| super::Part::of(**l) == super::Part::Skin)
            .map(|(l, sp)| (*l, *sp))
            .collect(),
        ..snapped.clone()
    };
    let found =
        crate::clone::fit_template_points(&template, &template_points, head, &on_skin, wanted)
            .map_err(|e| e.to_string())?;
    // NOTE: without both pupils, a sixth of the head's diagonal stands in for ES0 (a human
    // head's pupils are ~0.15–0.2 of its bounding box's diagonal).
    let es0 = snapped
        .position("3.5", head)
        .zip(snapped.position("3.6", head))
        .map_or(head.diagonal() / 6.0, |(a, b)| a.distance(b));
    Ok(found
        .into_iter()
        .map(|(label, t)| {
            let point = PlacedPoint {
                position: t.surface.position(head),
                surface: t.surface,
                method: "template:ICT-FaceKit".into(),
                confidence: median * (-t.off_surface / (0.1 * es0)).exp(),
            };
            (label, point)
        })
        .collect())
}

/// Placed points → feature points, each snapped onto its own part (pupils onto the eyeballs
/// where the head has them); `snapped` says how far each moved. With the snapping's notes.
fn snap_placed(head: &Head, placed: &PlacedPoints) -> (FeaturePoints, Vec<String>) {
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
    (points, notes)
}

/// The points as load time takes them and as the sidecar writes them: each point's method
/// says where snapping moved it.
fn assemble(
    head: &Head,
    placed: &PlacedPoints,
    mut points: FeaturePoints,
    notes: Vec<String>,
) -> AutoPoints {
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
            notes: Default::default(),
        },
        weak: placed.weak(),
        not_placed: placed.not_placed.clone(),
    }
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
        super::content_key::content_key([&bytes[..]])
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
