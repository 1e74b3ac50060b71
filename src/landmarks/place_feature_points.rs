//! A head → MPEG-4 feature point positions, from landmarks found on rendered views of it.
//!
//! 1. **Orientation.** The head is assumed to face one of ±x, ±y, ±z with its up along another
//!    axis (the head frame's +z facing and +y up first: glTF, OBJ and VRML heads mostly are).
//!    Each of the 24 axis-aligned placements is probed, in that order, until the detector
//!    sees a face; none → "no face found". The head itself is never turned: the camera is,
//!    so every position found is in the head file's own frame.
//! 2. **Views.** A front view framed on the detector's box, then reframed once on the
//!    landmarks (MediaPipe's tracking loop: the box of the landmarks, enlarged 1.5×), and two
//!    views turned ±35° about the face's up axis, framed the same way.
//! 3. **Points.** Each point ([`super::mediapipe_to_mpeg4::TABLE`]) is cast onto the head from
//!    every view; the view whose hit faces its camera most gives the point (rays near the
//!    silhouette meet the surface at a grazing angle, where a pixel's error is many
//!    millimetres). Pupils are cast between the lids; load time snaps them onto the eyeballs.
//! 4. **Confidence** of a point: the landmark model's face presence in its view × how squarely
//!    the hit faces the camera × how well the views agree on it (exp(−spread / 0.1 ES0)).

use super::face_models::{DETECTOR_SIZE, FaceModels, LANDMARK_SIZE, Landmarks, ModelError};
use super::mediapipe_to_mpeg4::{Source, TABLE};
use super::ray_cast_view::{Hit, Scene, View};
use crate::head::{Head, Label, SurfacePoint};
use glam::{Quat, Vec2, Vec3};
use std::collections::BTreeMap;

/// Below this detector score a probe sees no face. NOTE: MediaPipe's own threshold
/// (face_detection_short_range.pbtxt, min_score_thresh 0.5).
pub const MIN_FACE_SCORE: f32 = 0.5;
/// Points under this confidence are reported as weak.
pub const WEAK_CONFIDENCE: f32 = 0.5;
/// The side views' yaw (degrees), as the prototype measured best.
const SIDE_YAW_DEGREES: f32 = 35.0;

/// One point placed.
#[derive(Debug, Clone, PartialEq)]
pub struct PlacedPoint {
    /// Head frame (the head file's own coordinates).
    pub position: Vec3,
    /// The surface the ray met.
    pub surface: SurfacePoint,
    /// How it was found: `landmarks:front`, `landmarks:yaw+35`, `pupil:front`, …
    pub method: String,
    /// 0 (a guess) to 1 (certain).
    pub confidence: f32,
}

/// Every point placed on a head.
#[derive(Debug, Clone)]
pub struct PlacedPoints {
    pub points: BTreeMap<Label, PlacedPoint>,
    /// MPEG-4 points no landmark marks, or whose rays missed the head in every view.
    pub not_placed: Vec<Label>,
    /// The face's direction and up in the head frame (unit).
    pub facing: Vec3,
    pub up: Vec3,
    /// The detector's score on the chosen orientation.
    pub face_score: f32,
}

impl PlacedPoints {
    /// Points placed with confidence under [`WEAK_CONFIDENCE`].
    pub fn weak(&self) -> Vec<Label> {
        self.points
            .iter()
            .filter(|(_, p)| p.confidence < WEAK_CONFIDENCE)
            .map(|(l, _)| *l)
            .collect()
    }
}

#[derive(Debug, thiserror::Error)]
pub enum PlaceError {
    #[error(
        "{head}: no face found (probed 24 orientations; best detector score {best:.2}, a face needs 0.5)"
    )]
    NoFace { head: String, best: f32 },
    #[error("{head}: the head has no triangles to look at")]
    Empty { head: String },
    #[error("{head}: {source}")]
    Model { head: String, source: ModelError },
}

impl crate::exit::ExitCode for PlaceError {
    /// A head with no face is a bad input; a model that fails to run is one too (the bundled
    /// files are checked by tests, so what remains is a head the models cannot digest).
    fn exit_code(&self) -> i32 {
        crate::exit::INPUT
    }
}

/// Places every point of [`TABLE`] on `head`.
pub fn place_feature_points(head: &Head, models: &FaceModels) -> Result<PlacedPoints, PlaceError> {
    let name = head.source.clone();
    let model = |source| PlaceError::Model {
        head: name.clone(),
        source,
    };
    let scene = Scene::new(head).ok_or_else(|| PlaceError::Empty { head: name.clone() })?;
    let (facing, up, front, face_score) = find_face(&scene, models, &name)?;
    let centre = (scene.lo + scene.hi) * 0.5;

    // Front view, reframed on its own landmarks.
    let (front, front_marks) = frame_on_landmarks(&scene, models, front).map_err(model)?;
    let mut views = vec![("front".to_string(), front, front_marks)];
    // Side views turned about the face's up axis through the head's centre, at the front crop's
    // depth, then reframed on their own landmarks.
    for sign in [1.0f32, -1.0] {
        let turn = Quat::from_axis_angle(up, sign * SIDE_YAW_DEGREES.to_radians());
        let pivot = centre + up * (front.center - centre).dot(up);
        let side = View::looking(
            pivot + turn * (front.center - pivot),
            turn * front.forward,
            up,
            front.half,
        );
        let (side, marks) = frame_on_landmarks(&scene, models, side).map_err(model)?;
        views.push((format!("yaw{:+}", sign * SIDE_YAW_DEGREES), side, marks));
    }

    // The eye separation: the yardstick of agreement between views.
    let mut placed = BTreeMap::new();
    let mut not_placed = Vec::new();
    let mut candidates: Vec<(Label, Vec<(usize, Hit, bool)>)> = Vec::new();
    for (label, source) in TABLE {
        let label = Label::parse(label).expect("the table holds MPEG-4 labels (tested)");
        let (indices, pupil) = match source {
            Source::Landmarks(ix) => (*ix, false),
            Source::Pupil(ix) => (*ix, true),
        };
        let hits: Vec<(usize, Hit, bool)> = views
            .iter()
            .enumerate()
            .filter_map(|(v, (_, view, marks))| {
                let px =
                    indices.iter().map(|&i| marks.points[i]).sum::<Vec2>() / indices.len() as f32;
                scene
                    .cast(view, px, LANDMARK_SIZE)
                    .filter(|h| h.facing > 0.0)
                    .map(|h| (v, h, pupil))
            })
            .collect();
        if hits.is_empty() {
            not_placed.push(label);
        } else {
            candidates.push((label, hits));
        }
    }
    let es0 = eye_separation(&candidates).unwrap_or(0.2 * (scene.hi - scene.lo).length());
    for (label, hits) in candidates {
        let (v, best, pupil) = *hits
            .iter()
            .max_by(|a, b| a.1.facing.total_cmp(&b.1.facing))
            .expect("not empty");
        let spread = hits
            .iter()
            .map(|(_, h, _)| h.position.distance(best.position))
            .fold(0.0f32, f32::max);
        let presence = views[v].2.presence;
        // NOTE: 0.1 ES0 is where a landmark benchmark counts a point as failed (300-W); views
        // that disagree by that much cut the trust in the point to 1/e.
        let agreement = (-spread / (0.1 * es0)).exp();
        let confidence = (presence * best.facing.clamp(0.0, 1.0) * agreement).clamp(0.0, 1.0);
        let kind = if pupil { "pupil" } else { "landmarks" };
        placed.insert(
            label,
            PlacedPoint {
                position: best.position,
                surface: best.surface,
                method: format!("{kind}:{}", views[v].0),
                confidence,
            },
        );
    }
    for fp in crate::mpeg4::FEATURE_POINTS.iter() {
        let l = Label {
            group: fp.group,
            index: fp.index,
        };
        if !placed.contains_key(&l) && !not_placed.contains(&l) {
            not_placed.push(l);
        }
    }
    not_placed.sort();
    Ok(PlacedPoints {
        points: placed,
        not_placed,
        facing,
        up,
        face_score,
    })
}

/// The outer eye corners' distance, from the front-most hits (a stand-in for ES0 before the
/// pupils are on the eyeballs).
fn eye_separation(candidates: &[(Label, Vec<(usize, Hit, bool)>)]) -> Option<f32> {
    let at = |s: &str| {
        let l = Label::parse(s)?;
        let (_, hits) = candidates.iter().find(|(c, _)| *c == l)?;
        Some(hits[0].1.position)
    };
    // Pupil distance ≈ 0.5 × (outer + inner corner distance).
    let d = 0.5 * (at("3.7")?.distance(at("3.12")?) + at("3.11")?.distance(at("3.8")?));
    (d > 0.0).then_some(d)
}

/// The 24 axis-aligned (facing, up) pairs, the head frame's (+z, +y) first.
fn orientations() -> Vec<(Vec3, Vec3)> {
    crate::geometry::axis_turns()
        .iter()
        .map(|r| (r.z_axis, r.y_axis))
        .collect()
}

/// Probes orientations until the detector sees a face; returns the face's direction and up,
/// a landmark view framed on the detector's box, and the detector's score.
fn find_face(
    scene: &Scene,
    models: &FaceModels,
    name: &str,
) -> Result<(Vec3, Vec3, View, f32), PlaceError> {
    let centre = (scene.lo + scene.hi) * 0.5;
    let half = 0.5 * (scene.hi - scene.lo).max_element() * 1.05;
    let mut best = 0.0f32;
    for (facing, up) in orientations() {
        let view = View::looking(centre, -facing, up, half);
        let rgb = scene.render(&view, DETECTOR_SIZE);
        let found = models
            .detect(&rgb, 0.0)
            .map_err(|source| PlaceError::Model {
                head: name.to_string(),
                source,
            })?;
        let Some(d) = found else { continue };
        best = best.max(d.score);
        if d.score < MIN_FACE_SCORE || !upright(&d) {
            continue;
        }
        // MediaPipe crops the landmark input at 1.5× the detection box, square.
        let at = view.point_at(d.center, DETECTOR_SIZE);
        let side = d.size.max_element() / DETECTOR_SIZE as f32 * 2.0 * half;
        let crop = View::looking(at, -facing, up, 0.75 * side);
        return Ok((facing, up, crop, d.score));
    }
    Err(PlaceError::NoFace {
        head: name.to_string(),
        best,
    })
}

/// Whether a detection is an upright face: BlazeFace also fires on faces turned a quarter or
/// half turn in the image, which would label the chin as the brows. Upright: the eye line is
/// more horizontal than vertical and lies above the box's centre (image y grows down).
fn upright(d: &super::face_models::Detection) -> bool {
    let [a, b] = d.eyes;
    let line = b - a;
    line.x.abs() > line.y.abs() && 0.5 * (a.y + b.y) < d.center.y
}

/// Landmarks in `view`, then once more in the view reframed on them (their box's centre,
/// 1.5 × its larger side).
fn frame_on_landmarks(
    scene: &Scene,
    models: &FaceModels,
    view: View,
) -> Result<(View, Landmarks), ModelError> {
    let marks = models.landmarks(&scene.render(&view, LANDMARK_SIZE))?;
    let (lo, hi) = marks.points.iter().fold(
        (Vec2::splat(f32::MAX), Vec2::splat(f32::MIN)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let centre = view.point_at((lo + hi) * 0.5, LANDMARK_SIZE);
    let side = (hi - lo).max_element() / LANDMARK_SIZE as f32 * 2.0 * view.half;
    // A degenerate box (no face in the crop) keeps the first framing.
    if !(side.is_finite() && side > 0.0) {
        return Ok((view, marks));
    }
    let reframed = View {
        center: centre,
        half: 0.75 * side,
        ..view
    };
    let marks = models.landmarks(&scene.render(&reframed, LANDMARK_SIZE))?;
    Ok((reframed, marks))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_24_orientations_are_distinct_perpendicular_pairs_front_first() {
        let o = orientations();
        assert_eq!(o.len(), 24);
        assert_eq!(o[0], (Vec3::Z, Vec3::Y));
        for (i, (f, u)) in o.iter().enumerate() {
            assert_eq!(f.dot(*u), 0.0);
            assert!(!o[..i].contains(&(*f, *u)));
        }
    }
}
