//! Which MediaPipe Face Mesh landmarks make each MPEG-4 feature point.
//!
//! Indices are the MediaPipe canonical face mesh's (google-ai-edge/mediapipe
//! `mediapipe/modules/face_geometry/data/canonical_face_model_uv_visualization.png` and
//! `mediapipe/python/solutions/face_mesh_connections.py`: FACEMESH_LIPS, FACEMESH_LEFT_EYE,
//! FACEMESH_RIGHT_EYE, FACEMESH_LEFT_EYEBROW, FACEMESH_RIGHT_EYEBROW, FACEMESH_FACE_OVAL).
//! MediaPipe's "left" is the subject's left, as MPEG-4's is (ISO/IEC 14496-2 Annex C,
//! `assets/mpeg4/feature_points.csv`). A point made of several landmarks is their mean in the
//! picture, cast onto the head as one ray.

/// How a point is found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// The mean of these landmarks, cast onto the head.
    Landmarks(&'static [usize]),
    /// A pupil: the mean of one eye's contour, cast between the lids onto the eyeball.
    Pupil(&'static [usize]),
}

/// The right eye's 16-landmark contour (subject's right; FACEMESH_RIGHT_EYE).
const RIGHT_EYE: &[usize] = &[
    33, 7, 163, 144, 145, 153, 154, 155, 133, 173, 157, 158, 159, 160, 161, 246,
];
/// The left eye's contour (FACEMESH_LEFT_EYE).
const LEFT_EYE: &[usize] = &[
    263, 249, 390, 373, 374, 380, 381, 382, 362, 398, 384, 385, 386, 387, 388, 466,
];

/// MPEG-4 label → landmarks. Points not listed (cheeks 5.x, ears 10.x, hair line and skull
/// 11.x, tongue 6.x, teeth 9.8-9.11, nose bone 9.4-9.7 and 9.12-9.14, spine 7.1, outer lids
/// 3.9/3.10/3.13/3.14) have no landmark that marks them and are reported as not placed.
pub const TABLE: &[(&str, Source)] = {
    use Source::*;
    &[
        // Chin and jaw (FACEMESH_FACE_OVAL). 152 is the lowest point of the oval; the chin
        // corners and jaw corners sit 4 and 7 of the oval's 10 steps from the chin to the
        // ear (152 → 234 on the right, 152 → 454 on the left), where the 17-point iBUG jaw
        // puts its 11 / 5 and 14 / 2.
        ("2.1", Landmarks(&[152])),
        ("2.10", Landmarks(&[199])),
        ("2.11", Landmarks(&[379])),
        ("2.12", Landmarks(&[150])),
        // NOTE: the jaw corners 2.13 / 2.14 (MediaPipe 288 / 58) are left unplaced: their rays
        // graze the silhouette and landed 49–55 % of ES0 off on ICT, worse than no point
        // (cloning works without them). They come back with a template fit of the jaw.
        // Inner lip contour (FACEMESH_LIPS, inner rings 78 … 308).
        ("2.2", Landmarks(&[13])),
        ("2.3", Landmarks(&[14])),
        ("2.4", Landmarks(&[308])),
        ("2.5", Landmarks(&[78])),
        ("2.6", Landmarks(&[311])),
        ("2.7", Landmarks(&[81])),
        ("2.8", Landmarks(&[402])),
        ("2.9", Landmarks(&[178])),
        // Eyelids and corners: upper lid centres 386 / 159, lower 374 / 145; corners
        // 263 / 362 (left outer / inner), 133 / 33 (right inner / outer).
        ("3.1", Landmarks(&[386])),
        ("3.2", Landmarks(&[159])),
        ("3.3", Landmarks(&[374])),
        ("3.4", Landmarks(&[145])),
        ("3.5", Pupil(LEFT_EYE)),
        ("3.6", Pupil(RIGHT_EYE)),
        ("3.7", Landmarks(&[263])),
        ("3.8", Landmarks(&[133])),
        ("3.11", Landmarks(&[362])),
        ("3.12", Landmarks(&[33])),
        // Brows (FACEMESH_*_EYEBROW: right upper 70 63 105 66 107 from the outer end, lower
        // 46 53 52 65 55; left upper 300 293 334 296 336, lower 276 283 282 295 285). The
        // inner ends and the tops on the upper line, the tops halfway between its middle two
        // landmarks, the outer ends on the mean of both lines.
        // NOTE: from `faplay bench fp` on all three annotations it has (Song's FDP, ICT's
        // hand-placed points, the Surrey model's iBUG points): the mean of both lines sat
        // 5–13 % of ES0 low at the inner ends and tops, and the tops 7–11 % too far out,
        // on every head; brows median 10.4 → 6.6 % of ES0. The outer ends were better on
        // the mean (ICT 6–9 against 7–12 % on the upper line).
        ("4.1", Landmarks(&[336])),
        ("4.2", Landmarks(&[107])),
        ("4.3", Landmarks(&[334, 296])),
        ("4.4", Landmarks(&[105, 66])),
        ("4.5", Landmarks(&[300, 276])),
        ("4.6", Landmarks(&[70, 46])),
        // Outer lip contour: 0 top, 17 bottom, corners 291 / 61, Cupid's bow peaks 267 / 37;
        // the upper midpoints halfway between the peaks and 269 / 39, the lower halfway
        // between 405 / 181 and 321 / 91 (outer rings: upper 0 267 269 270 409 291, lower
        // 17 314 405 321 375 291, the right side alike).
        // NOTE: from `faplay bench fp`: 269 / 39 sat 8–16 % of ES0 too far out and 405 / 181
        // 4–9 % too far in on the ICT and Surrey heads (3–11 % and 1–5 % now); Song's own
        // annotation agrees less (upper 5–7 → 7–9 %, lower 8–9 → 12–14 %).
        ("8.1", Landmarks(&[0])),
        ("8.2", Landmarks(&[17])),
        ("8.3", Landmarks(&[291])),
        ("8.4", Landmarks(&[61])),
        ("8.5", Landmarks(&[267, 269])),
        ("8.6", Landmarks(&[37, 39])),
        ("8.7", Landmarks(&[405, 321])),
        ("8.8", Landmarks(&[181, 91])),
        ("8.9", Landmarks(&[37])),
        ("8.10", Landmarks(&[267])),
        // Nose: tip 4 (the pronasale), subnasale 2, nostril borders at the alar base 327 / 98.
        // NOTE: landmark 1, just below 4, sat 8–12 % of ES0 low on the ICT heads and two of
        // three Surrey identities (`faplay bench fp`); 4 is within 1–4 % on all of them.
        // Song's annotation puts its tip lower (4 → 13 %, 1 → 4 %).
        ("9.1", Landmarks(&[327])),
        ("9.2", Landmarks(&[98])),
        ("9.3", Landmarks(&[4])),
        ("9.15", Landmarks(&[2])),
    ]
};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::head::Label;

    #[test]
    fn every_row_is_an_mpeg4_point_once_with_landmarks_in_range() {
        let mut seen = std::collections::BTreeSet::new();
        for (label, source) in TABLE {
            let l = Label::parse(label).unwrap_or_else(|| panic!("{label}"));
            assert!(seen.insert(l), "{label} twice");
            let (Source::Landmarks(ix) | Source::Pupil(ix)) = source;
            assert!(!ix.is_empty() && ix.iter().all(|&i| i < 468), "{label}");
        }
    }
}
