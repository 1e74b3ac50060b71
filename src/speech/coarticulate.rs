//! Visemes over time → low-level FAP frames, by Cohen and Massaro's dominance functions
//! ("Modeling coarticulation in synthetic visual speech", 1993): each segment's target T_s
//! weighs in with `D_s(t) = α · exp(−θ · |t − c_s|^c)` and each FAP is `Σ D_s T_s / Σ D_s`.

use super::phone_viseme::VisemeSegment;
use crate::fap::{Expression, FapFrame, FapHeader, FapStream, HighLevel, Viseme};
use crate::mpeg4::NUM_FAPS;

/// The dominance functions' shape.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coarticulation {
    /// Frames per second of the stream made.
    pub fps: f32,
    /// Segments shorter than this spread as if they lasted this long, so a viseme that
    /// changes faster than about every 120 ms blends into its neighbours instead of
    /// flickering (the jitter users of web players report below that).
    pub min_duration: f64,
    /// The exponent c: 1 gives Cohen and Massaro's peaked (Laplacian) dominance.
    pub exponent: f64,
}

impl Default for Coarticulation {
    fn default() -> Self {
        Coarticulation {
            fps: 25.0,
            min_duration: 0.12,
            exponent: 1.0,
        }
    }
}

/// Visemes 1 (p b m) and 2 (f v) must reach their target: lips closed, lower lip to the teeth.
fn must_reach(viseme: u8) -> bool {
    viseme == 1 || viseme == 2
}

impl Coarticulation {
    /// Dominance of `s` at `t`: α = 1 and θ such that it halves half a (padded) segment
    /// away from the centre, before and after alike.
    fn dominance(&self, s: &VisemeSegment, t: f64) -> f64 {
        let half = 0.5 * (s.end - s.start).max(self.min_duration);
        let theta = std::f64::consts::LN_2 / half.powf(self.exponent);
        (-theta * (t - s.centre()).abs().powf(self.exponent)).exp()
    }

    /// Each segment's weight at `t`; segments more than a second away do not count.
    fn weights(&self, segments: &[VisemeSegment], t: f64) -> Vec<(usize, f64)> {
        segments
            .iter()
            .enumerate()
            .filter(|(_, s)| (s.centre() - t).abs() < 1.0)
            .map(|(i, s)| (i, self.dominance(s, t)))
            .collect()
    }

    /// The blended low-level values at `t` (each FAP in its FAPU).
    pub fn values_at(
        &self,
        segments: &[VisemeSegment],
        high_level: &HighLevel,
        t: f64,
    ) -> [f32; NUM_FAPS] {
        let weights = self.weights(segments, t);
        let total: f64 = weights.iter().map(|w| w.1).sum();
        let mut v = [0.0f32; NUM_FAPS];
        if total <= 0.0 {
            return v;
        }
        for (i, w) in weights {
            let target = &high_level.visemes[segments[i].viseme as usize];
            for k in 2..NUM_FAPS {
                v[k] += (w / total) as f32 * target[k];
            }
        }
        v
    }
}

/// A stream of frames at `options.fps` from 0 to the last segment's end: low-level FAPs
/// (plus `expression`, added as FAP 2 would be), or with `as_visemes` FAP 1 frames naming the
/// two most dominant visemes and their blend. The frame nearest the centre of every p b m and
/// f v segment shows its target exactly, however short the segment.
pub fn fap_stream_from_visemes(
    segments: &[VisemeSegment],
    options: &Coarticulation,
    high_level: &HighLevel,
    expression: Option<Expression>,
    as_visemes: bool,
    name: &str,
) -> FapStream {
    let fps = options.fps as f64;
    let end = segments.last().map_or(0.0, |s| s.end);
    let n = (end * fps).ceil() as usize + 1;
    // The frame that must show each closure.
    let mut reach: Vec<Option<usize>> = vec![None; n];
    for (i, s) in segments.iter().enumerate() {
        if must_reach(s.viseme) {
            let k = ((s.centre() * fps).round() as usize).min(n - 1);
            reach[k] = Some(i);
        }
    }
    let expression_values = expression.map(|e| high_level.expression(&e));
    let mut frames: Vec<FapFrame> = (0..n)
        .map(|k| {
            let t = k as f64 / fps;
            let mut f = FapFrame::new(k as i64);
            if as_visemes {
                f.mask.set(1, true);
                f.viseme = Some(match reach[k] {
                    Some(i) => Viseme {
                        select1: segments[i].viseme as f32,
                        select2: 0.0,
                        blend: 63.0,
                        def: 0.0,
                    },
                    None => two_most_dominant(options, segments, t),
                });
                if let Some(e) = expression {
                    f.mask.set(2, true);
                    f.expression = Some(e);
                }
            } else {
                let mut v = match reach[k] {
                    Some(i) => high_level.visemes[segments[i].viseme as usize],
                    None => options.values_at(segments, high_level, t),
                };
                if let Some(e) = &expression_values {
                    for i in 2..NUM_FAPS {
                        v[i] += e[i];
                    }
                }
                f.values = v;
                f.values[0] = 0.0;
                f.values[1] = 0.0;
            }
            f
        })
        .collect();
    if !as_visemes {
        // Every frame sets every FAP any frame moves, so each frame stands on its own.
        let used: Vec<u8> = (3..=NUM_FAPS as u8)
            .filter(|&fap| frames.iter().any(|f| f.values[fap as usize - 1] != 0.0))
            .collect();
        for f in &mut frames {
            for &fap in &used {
                f.mask.set(fap, true);
            }
        }
    }
    FapStream {
        header: Some(FapHeader {
            version: "2.1".into(),
            name: name.into(),
            fps: options.fps,
            frame_count: frames.len() as u64,
        }),
        frames,
        warnings: Vec::new(),
    }
}

fn two_most_dominant(options: &Coarticulation, segments: &[VisemeSegment], t: f64) -> Viseme {
    let mut w = options.weights(segments, t);
    w.sort_by(|a, b| b.1.total_cmp(&a.1));
    let (first, second) = (w.first().copied(), w.get(1).copied());
    match (first, second) {
        (Some((a, da)), Some((b, db))) => Viseme {
            select1: segments[a].viseme as f32,
            select2: segments[b].viseme as f32,
            blend: (63.0 * da / (da + db)).round() as f32,
            def: 0.0,
        },
        (Some((a, _)), None) => Viseme {
            select1: segments[a].viseme as f32,
            select2: 0.0,
            blend: 63.0,
            def: 0.0,
        },
        _ => Viseme::default(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mpeg4::fap_slot;

    fn seg(viseme: u8, start: f64, end: f64) -> VisemeSegment {
        VisemeSegment {
            start,
            end,
            viseme,
            phone: String::new(),
        }
    }

    #[test]
    fn a_long_vowel_reaches_its_target_and_neighbours_blend_in_between() {
        let h = HighLevel::faplay();
        let jaw = fap_slot("open_jaw").unwrap();
        let segs = [seg(0, 0.0, 0.3), seg(10, 0.3, 1.3), seg(0, 1.3, 1.6)];
        let c = Coarticulation::default();
        let mid = c.values_at(&segs, h, 0.8)[jaw];
        // Neighbours still weigh in a little (Cohen and Massaro's undershoot).
        assert!(mid > 0.85 * h.visemes[10][jaw], "{mid}");
        let edge = c.values_at(&segs, h, 0.3)[jaw];
        assert!(edge > 0.1 * mid && edge < 0.9 * mid, "{edge} of {mid}");
    }

    #[test]
    fn a_short_p_closes_the_lips_in_its_nearest_frame_however_short() {
        let h = HighLevel::faplay();
        let segs = [seg(10, 0.0, 0.3), seg(1, 0.3, 0.33), seg(10, 0.33, 0.6)];
        let s = fap_stream_from_visemes(&segs, &Coarticulation::default(), h, None, false, "t");
        let k = (0.315f64 * 25.0).round() as usize;
        assert_eq!(s.frames[k].values[2..], h.visemes[1][2..]);
        assert_eq!(
            s.header.as_ref().unwrap().frame_count,
            s.frames.len() as u64
        );
        // Viseme frames name the closure too.
        let v = fap_stream_from_visemes(&segs, &Coarticulation::default(), h, None, true, "t");
        assert_eq!(v.frames[k].viseme.unwrap().select1, 1.0);
        let b = v.frames[2].viseme.unwrap();
        assert!(b.select1 == 10.0 && b.blend <= 63.0, "{b:?}");
    }
}
