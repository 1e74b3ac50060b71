//! Absolute per-frame FAP values and their interpolation over time.
//!
//! Values stay in FAPU (each FAP's unit from [`crate::mpeg4::fap`]`(n).fapu`: a face distance
//! ÷ 1024, or 1e-5 rad); converting to model units is the head's business. Index `fap - 1`;
//! indices 0 and 1 (viseme, expression) are always 0 here: FAP 1 and 2 are expanded into the
//! low-level FAPs or into the head's own viseme and expression channels ([`FapValues`]).

use super::expand_high_level::{FapValues, HighLevel};
use super::frame::{Expression, FapFrame, FapStream, Viseme};
use crate::mpeg4::{NUM_CHANNELS, NUM_FAPS};

/// What a FAP that a frame's mask leaves off is worth in that frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MaskedPolicy {
    /// Keeps its last transmitted value (how MPEG-4 decoders and Xface treat masks).
    #[default]
    Hold,
    /// Returns to neutral (0).
    Zero,
}

/// Lip pairs (inner, outer) that Xface mirrors both ways.
const MIRROR_PAIRS: [(usize, usize); 8] = [
    (5, 52),
    (11, 58),
    (10, 57),
    (4, 51),
    (9, 56),
    (8, 55),
    (6, 53),
    (7, 54),
];
/// Inner-lip FAPs copied to the outer lip only, never back.
const MIRROR_ONE_WAY: [(usize, usize); 2] = [(12, 59), (13, 60)];

/// Xface's `FAPFile::adjustFAPs`: streams often animate only the inner or only the outer lip
/// contour, so a zero partner takes the non-zero value of its twin.
/// `values` holds at least the 68 FAPs' slots.
pub fn mirror_lips(values: &mut [f32]) {
    for (a, b) in MIRROR_PAIRS {
        let (va, vb) = (values[a - 1], values[b - 1]);
        if va != 0.0 && vb == 0.0 {
            values[b - 1] = va;
        } else if vb != 0.0 && va == 0.0 {
            values[a - 1] = vb;
        }
    }
    for (from, to) in MIRROR_ONE_WAY {
        if values[from - 1] != 0.0 && values[to - 1] == 0.0 {
            values[to - 1] = values[from - 1];
        }
    }
}

/// Absolute values of every frame, in file order, starting from the neutral face (all 0),
/// with faplay's own viseme and expression definitions ([`HighLevel::faplay`]).
///
/// With `mirror`, [`mirror_lips`] is applied to each frame's shown low-level values only: a
/// mirrored value is not held into later frames, or a lip FAP that a later frame sets would
/// stay pinned to its twin's stale value. FAP 1 and 2 follow the masked policy like the
/// others and are added after mirroring (their definitions set both lip contours).
pub fn resolve(frames: &[FapFrame], policy: MaskedPolicy, mirror: bool) -> Vec<FapValues> {
    resolve_with(frames, policy, mirror, HighLevel::faplay())
}

/// [`resolve`] with the given viseme and expression definitions.
pub fn resolve_with(
    frames: &[FapFrame],
    policy: MaskedPolicy,
    mirror: bool,
    high_level: &HighLevel,
) -> Vec<FapValues> {
    let mut state = [0.0f32; NUM_CHANNELS];
    let mut viseme: Option<Viseme> = None;
    let mut expression: Option<Expression> = None;
    frames
        .iter()
        .map(|frame| {
            for fap in 3..=NUM_FAPS as u8 {
                let i = fap as usize - 1;
                if frame.mask.is_set(fap) {
                    state[i] = frame.values[i];
                } else if policy == MaskedPolicy::Zero {
                    state[i] = 0.0;
                }
            }
            if frame.mask.is_set(1) || policy == MaskedPolicy::Zero {
                viseme = frame.viseme;
            }
            if frame.mask.is_set(2) || policy == MaskedPolicy::Zero {
                expression = frame.expression;
            }
            let mut shown = state;
            if mirror {
                mirror_lips(&mut shown);
            }
            high_level.add_to(&mut shown, viseme.as_ref(), expression.as_ref());
            shown
        })
        .collect()
}

/// Frame rate used when neither the caller nor the header gives one.
pub const DEFAULT_FPS: f32 = 25.0;

/// Resolved frames on a time axis, sampled with linear interpolation.
#[derive(Debug, Clone, PartialEq)]
pub struct Timeline {
    fps: f32,
    times: Vec<f64>,
    values: Vec<FapValues>,
}

impl Timeline {
    /// Frame time is `(number − first number) / fps` when frame numbers strictly increase
    /// (so skipped numbers leave gaps), else `position / fps`: numbering that repeats or runs
    /// backwards is not a usable clock.
    ///
    /// fps is `fps_override` when it is positive and finite, else the header's, else
    /// [`DEFAULT_FPS`].
    pub fn new(
        stream: &FapStream,
        policy: MaskedPolicy,
        mirror: bool,
        fps_override: Option<f32>,
    ) -> Timeline {
        Timeline::new_with(stream, policy, mirror, fps_override, HighLevel::faplay())
    }

    /// [`Timeline::new`] with the viseme and expression definitions of a head
    /// ([`HighLevel::for_channels`]).
    pub fn new_with(
        stream: &FapStream,
        policy: MaskedPolicy,
        mirror: bool,
        fps_override: Option<f32>,
        high_level: &HighLevel,
    ) -> Timeline {
        let fps = fps_override
            .filter(|f| f.is_finite() && *f > 0.0)
            .or(stream.header.as_ref().map(|h| h.fps))
            .unwrap_or(DEFAULT_FPS);
        let frames = &stream.frames;
        let increasing = frames.windows(2).all(|w| w[0].number < w[1].number);
        let times = match frames.first() {
            Some(first) if increasing => frames
                .iter()
                // i128: numbers may span the whole i64 range.
                .map(|f| (f.number as i128 - first.number as i128) as f64 / fps as f64)
                .collect(),
            _ => (0..frames.len()).map(|i| i as f64 / fps as f64).collect(),
        };
        Timeline {
            fps,
            times,
            values: resolve_with(frames, policy, mirror, high_level),
        }
    }

    pub fn fps(&self) -> f32 {
        self.fps
    }

    /// Time of the last frame in seconds (0 for an empty or one-frame timeline).
    pub fn duration(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }

    pub fn frame_count(&self) -> usize {
        self.values.len()
    }

    /// Frame times in seconds, ascending.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// Resolved values per frame.
    pub fn values(&self) -> &[FapValues] {
        &self.values
    }

    /// Values at `t` seconds, linear between the surrounding frames, clamped to the first and
    /// last frame outside them (and for NaN); neutral for an empty timeline.
    pub fn sample(&self, t: f64) -> FapValues {
        let (Some(first), Some(last)) = (self.values.first(), self.values.last()) else {
            return [0.0; NUM_CHANNELS];
        };
        if t.is_nan() || t <= self.times[0] {
            return *first;
        }
        if t >= self.duration() {
            return *last;
        }
        // times[j - 1] <= t < times[j]; 1 <= j < len by the clamps above.
        let j = self.times.partition_point(|&x| x <= t);
        let (t0, t1) = (self.times[j - 1], self.times[j]);
        let w = ((t - t0) / (t1 - t0)) as f32;
        let (a, b) = (&self.values[j - 1], &self.values[j]);
        std::array::from_fn(|i| a[i] + (b[i] - a[i]) * w)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fap::FapHeader;

    fn frame(number: i64, set: &[(u8, f32)]) -> FapFrame {
        let mut f = FapFrame::new(number);
        for &(fap, v) in set {
            f.set_value(fap, v);
        }
        f
    }

    fn stream(frames: Vec<FapFrame>) -> FapStream {
        let header = FapHeader {
            version: "2.1".into(),
            name: "t".into(),
            fps: 10.0,
            frame_count: 0,
        };
        FapStream {
            header: Some(header),
            frames,
            warnings: vec![],
        }
    }

    #[test]
    fn mirror_copies_pairs_both_ways_and_12_13_one_way() {
        let mut v = [0.0; 68];
        v[5 - 1] = 1.0; // 5 → 52
        v[58 - 1] = 2.0; // 58 → 11
        v[4 - 1] = 3.0; // both set: untouched
        v[51 - 1] = 4.0;
        v[12 - 1] = 5.0; // 12 → 59
        v[60 - 1] = 6.0; // 60 never → 13
        mirror_lips(&mut v);
        assert_eq!((v[52 - 1], v[11 - 1]), (1.0, 2.0));
        assert_eq!((v[4 - 1], v[51 - 1]), (3.0, 4.0));
        assert_eq!((v[59 - 1], v[13 - 1]), (5.0, 0.0));
    }

    #[test]
    fn hold_keeps_and_zero_drops_masked_off_faps() {
        let frames = [frame(0, &[(3, 1.0), (4, 2.0)]), frame(1, &[(3, 5.0)])];
        let hold = resolve(&frames, MaskedPolicy::Hold, false);
        assert_eq!((hold[1][2], hold[1][3]), (5.0, 2.0));
        let zero = resolve(&frames, MaskedPolicy::Zero, false);
        assert_eq!((zero[1][2], zero[1][3]), (5.0, 0.0));
    }

    #[test]
    fn regression_mirrored_value_is_not_held_into_later_frames() {
        // Frame 0 sets FAP 4 (shown mirrored into 51); frame 1 returns FAP 4 to 0. Had the
        // mirrored 51 = 1 entered the held state, frame 1 would show 51 = 1 and mirror it
        // back into 4.
        let frames = [frame(0, &[(4, 1.0)]), frame(1, &[(4, 0.0)])];
        let v = resolve(&frames, MaskedPolicy::Hold, true);
        let slot = |n| crate::mpeg4::fap_slot(n).unwrap();
        let (inner, outer) = (slot("lower_t_midlip"), slot("lower_t_midlip_o"));
        assert_eq!((v[0][inner], v[0][outer]), (1.0, 1.0));
        assert_eq!((v[1][inner], v[1][outer]), (0.0, 0.0));
    }

    #[test]
    fn times_follow_frame_numbers_with_gaps() {
        let t = Timeline::new(
            &stream(vec![
                frame(5, &[(3, 0.0)]),
                frame(6, &[(3, 10.0)]),
                frame(9, &[(3, 40.0)]),
            ]),
            MaskedPolicy::Hold,
            false,
            None,
        );
        assert_eq!(t.times(), &[0.0, 0.1, 0.4]);
        assert!((t.duration() - 0.4).abs() < 1e-12);
        assert!((t.sample(0.05)[2] - 5.0).abs() < 1e-4);
        assert!((t.sample(0.25)[2] - 25.0).abs() < 1e-4);
        assert_eq!(t.sample(-1.0)[2], 0.0);
        assert_eq!(t.sample(99.0)[2], 40.0);
        assert_eq!(t.sample(f64::NAN)[2], 0.0);
        assert_eq!(t.sample(0.1)[2], 10.0);
    }

    #[test]
    fn non_increasing_numbers_fall_back_to_position() {
        let s = stream(vec![frame(0, &[]), frame(0, &[]), frame(3, &[])]);
        let t = Timeline::new(&s, MaskedPolicy::Hold, false, Some(20.0));
        assert_eq!(t.fps(), 20.0);
        assert_eq!(t.times(), &[0.0, 0.05, 0.1]);
        let t = Timeline::new(&s, MaskedPolicy::Hold, false, Some(-1.0));
        assert_eq!(t.fps(), 10.0, "invalid override falls back to the header");
    }

    #[test]
    fn empty_timeline_is_neutral() {
        let t = Timeline::new(
            &FapStream {
                header: None,
                frames: vec![],
                warnings: vec![],
            },
            MaskedPolicy::Hold,
            false,
            None,
        );
        assert_eq!(
            (t.frame_count(), t.duration(), t.fps()),
            (0, 0.0, DEFAULT_FPS)
        );
        assert_eq!(t.sample(1.0), [0.0; NUM_CHANNELS]);
    }
}
