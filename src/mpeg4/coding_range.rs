//! The FAP coding ranges of the MPEG-4 FBA codec, as a plausibility bound for live input.
//!
//! From `assets/mpeg4/fap_table.csv` column `derived_max_abs_value_eq_Irange_x_quantstep`: the
//! default I-frame range (quantised units, visage FBA codec [V-D]) × the quantiser step, i.e.
//! the largest magnitude a default-coded stream carries. Encoders may send wider ranges, so
//! faplay's live input rejects only values beyond [`LIVE_RANGE_FACTOR`] times this.

use super::NUM_FAPS;

/// Largest |value| of FAP n (index n − 1) under the default coding ranges; 0 for FAPs 1 and 2
/// (their parameters are small selectors, checked separately).
pub const CODING_RANGE: [f32; NUM_FAPS] = [
    0.0, 0.0, 4320.0, 1200.0, 3720.0, 1200.0, 1200.0, 1200.0, 1200.0, 3720.0, 3720.0, 1200.0,
    1200.0, 600.0, 1080.0, 1080.0, 1080.0, 420.0, 1080.0, 1080.0, 600.0, 600.0, 153600.0, 153600.0,
    115200.0, 115200.0, 600.0, 600.0, 420.0, 420.0, 1800.0, 1800.0, 1800.0, 1800.0, 1800.0, 1800.0,
    900.0, 900.0, 1800.0, 1800.0, 1200.0, 1200.0, 1080.0, 1080.0, 1080.0, 1080.0, 552960.0,
    316200.0, 316200.0, 316200.0, 1200.0, 3720.0, 1200.0, 1200.0, 1200.0, 1200.0, 3720.0, 3720.0,
    1200.0, 1200.0, 540.0, 540.0, 680.0, 900.0, 900.0, 900.0, 900.0, 900.0,
];

/// NOTE: 4× the default coding range: generous enough for hand-authored streams that exceed
/// the codec's defaults (Xface's gaze values), tight enough to catch garbage such as 1e30.
pub const LIVE_RANGE_FACTOR: f32 = 4.0;

/// The bound a live value of `fap` must stay within (`None` for FAPs 1, 2 and out of range).
pub fn live_bound(fap: u8) -> Option<f32> {
    match fap {
        3..=68 => Some(CODING_RANGE[fap as usize - 1] * LIVE_RANGE_FACTOR),
        _ => None,
    }
}
