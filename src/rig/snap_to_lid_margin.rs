//! Lid points given as positions onto the lid's margin, as the face's front sees it.
//!
//! MPEG-4 puts 3.1-3.4 at the middle of each lid's contour (ISO/IEC 14496-2 Annex C, feature
//! points 3.1 "middle point of upper eyelid" … ), the edge where the lid meets the eye in a
//! front view: what an image landmark marks. A landmark tool gives positions between its lid
//! landmarks (the midpoint of two, say), which lie below the curved upper lid's contour and
//! above the lower one's, and behind both; the nearest skin is then the lid's inner rim, and
//! the distance between the lids (IRISD0, the unit of every lid FAP) comes out short: 0.83 for
//! 0.99 on ICT-FaceKit's neutral head, which made the cloned blink 17-29× the error of
//! vertex-exact points.
//!
//! So each lid point is moved, in the column through its given position (along the face's up
//! axis), to where a ray from the front stops meeting the eyeball and meets
//! the lid: the contour, bisected to a thousandth of ES0. Pieces that are neither skin nor
//! eyeball (lashes) and triangles drawn fully transparent (an eye's moisture layers) are seen
//! through. A point whose column shows no
//! eyeball near it (closed eyes, a head without eyeballs) keeps its part snap.

use crate::head::{FeaturePoints, Head, Label, RayCaster, SurfacePoint};
use glam::Vec3;
use std::collections::BTreeMap;

/// What a ray from the front meets first.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Seen {
    Skin,
    Eyeball,
    /// Seen through: lashes, moisture layers, anything of neither part.
    Other,
}

/// The lids: label, its eye (0 the face's left, 1 its right), and whether it is an upper lid.
const LIDS: [(&str, usize, bool); 4] = [
    ("3.1", 0, true),
    ("3.2", 1, true),
    ("3.3", 0, false),
    ("3.4", 1, false),
];

/// Moves the lid points of `given` onto their lid's contour; returns how far each moved from
/// its given position (model units), for `points.snapped`. `seen(sp, eye)` classifies a
/// surface point for the eye it is looked at for; `es0` is the eye separation (model units).
pub(super) fn snap_to_lid_margin(
    head: &Head,
    points: &mut FeaturePoints,
    given: &BTreeMap<Label, Vec3>,
    es0: f32,
    seen: &dyn Fn(&SurfacePoint, usize) -> Seen,
) {
    let lids: Vec<(Label, usize, bool)> = LIDS
        .iter()
        .filter_map(|&(l, eye, upper)| Some((Label::parse(l)?, eye, upper)))
        .filter(|(l, _, _)| given.contains_key(l))
        .collect();
    if lids.is_empty() {
        return;
    }
    let Some((up, front)) = face_axes(points, head) else {
        return;
    };
    let caster = RayCaster::new(head);
    // What a renderer leaves out is not seen: ICT-FaceKit's moisture shell, an alpha-0 layer
    // in front of the eye, fits the eyeball's sphere and hid the lid's contour behind it.
    let drawn =
        |sp: &SurfacePoint| head.meshes[sp.mesh].material_of(sp.triangle).base_color[3] > 0.0;
    // NOTE: lashes and moisture layers are a few sheets deep; 8 is ample and bounds the loop.
    let first_seen = |origin: Vec3, eye: usize| -> Option<(Seen, SurfacePoint)> {
        let mut from = origin;
        for _ in 0..8 {
            let (sp, t) = caster.cast(from, -front)?;
            match (drawn(&sp), seen(&sp, eye)) {
                (false, _) | (_, Seen::Other) => from += -front * (t + 1e-4 * es0),
                (true, s) => return Some((s, sp)),
            }
        }
        None
    };
    for (label, eye, upper) in lids {
        let p = given[&label];
        // Towards the skin side of the contour: up for an upper lid, down for a lower one.
        let toward_skin = if upper { up } else { -up };
        let probe = |s: f32| first_seen(p + toward_skin * s + front * es0, eye);
        // NOTE: the contour lies within a few % of ES0 of a landmark-derived position (2.1 %
        // on ICT); a fifth of ES0 either way finds it without reaching the other lid.
        let (step, reach) = (0.005 * es0, 0.2 * es0);
        let Some((start, _)) = probe(0.0) else {
            continue;
        };
        // Bracket the contour between an eyeball hit and a skin hit one step apart.
        let bracket = match start {
            Seen::Eyeball => scan(&probe, step, reach, Seen::Skin).map(|s| (s - step, s)),
            Seen::Skin => scan(&probe, -step, reach, Seen::Eyeball).map(|s| (s, s + step)),
            Seen::Other => None,
        };
        let Some((mut eyeball, mut skin)) = bracket else {
            continue;
        };
        while skin - eyeball > 1e-3 * es0 {
            let mid = 0.5 * (eyeball + skin);
            match probe(mid).map(|h| h.0) {
                Some(Seen::Skin) => skin = mid,
                _ => eyeball = mid,
            }
        }
        let Some((Seen::Skin, sp)) = probe(skin) else {
            continue;
        };
        let at = sp.position(head);
        points.points.insert(label, sp);
        points.snapped.insert(label, at.distance(p));
    }
}

/// The first offset along the scan (0 excluded, `step` apart, up to `reach`) whose probe sees
/// `want`; `None` if the scan leaves the face or sees something else first.
fn scan(
    probe: &dyn Fn(f32) -> Option<(Seen, SurfacePoint)>,
    step: f32,
    reach: f32,
    want: Seen,
) -> Option<f32> {
    let mut s = step;
    while s.abs() <= reach {
        match probe(s)?.0 {
            seen if seen == want => return Some(s),
            Seen::Other => return None,
            _ => s += step,
        }
    }
    None
}

/// The face's up and front directions: the head frame's +y and +z, as MPEG-4 places a face,
/// when its points roughly agree; else from the points (eyes from the pupils or the eye
/// corners, up from the mouth to the eyes, front = left × up), so a turned head works too.
fn face_axes(points: &FeaturePoints, head: &Head) -> Option<(Vec3, Vec3)> {
    let at = |l: &str| points.position(l, head);
    let mean = |ls: &[&str]| -> Option<Vec3> {
        let p: Vec<Vec3> = ls.iter().filter_map(|l| at(l)).collect();
        (!p.is_empty()).then(|| p.iter().sum::<Vec3>() / p.len() as f32)
    };
    let left = at("3.5").or_else(|| mean(&["3.7", "3.11"]))?;
    let right = at("3.6").or_else(|| mean(&["3.8", "3.12"]))?;
    let mouth = mean(&["2.2", "2.3", "8.1", "8.2", "2.4", "2.5"])?;
    let across = (left - right).normalize_or_zero();
    let up = ((left + right) * 0.5 - mouth)
        .reject_from_normalized(across)
        .normalize_or_zero();
    let front = across.cross(up).normalize_or_zero();
    if across == Vec3::ZERO || up == Vec3::ZERO || front == Vec3::ZERO {
        return None;
    }
    // NOTE: the mouth lies ahead of the eyes, so the points' up leans back by 10-20° on human
    // faces; looking at the lids from below that much moves the contour onto the lower lid's
    // rim. Within 35° of the head frame, the head frame is the face's own.
    let aligned = across.dot(Vec3::X) > 0.8 && up.dot(Vec3::Y) > 0.8 && front.dot(Vec3::Z) > 0.8;
    Some(match aligned {
        true => (Vec3::Y, Vec3::Z),
        false => (up, front),
    })
}
