//! One decoded FAP frame, its mask, the stream header, and a whole decoded stream.
//!
//! Units: every low-level FAP value (FAP 3..=68) is a count of that FAP's FAPU, the unit
//! named by [`crate::mpeg4::fap`]`(n).fapu`: a face distance (IRISD, ES, ENS, MNS, MW) ÷ 1024,
//! or AU = 1e-5 rad for rotations. A value is therefore head-independent; multiplying by the
//! head's [`crate::mpeg4::Fapu`] gives model units. FAP 1 (viseme) and FAP 2 (expression) are
//! high-level parameters carried in [`Viseme`] and [`Expression`] instead.

use crate::mpeg4::NUM_FAPS;

/// Which of the 68 FAPs a frame sets. Bit `i` is FAP `i + 1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct FapMask(u128);

impl FapMask {
    pub const EMPTY: FapMask = FapMask(0);
    pub const ALL: FapMask = FapMask((1u128 << NUM_FAPS) - 1);

    /// The mask with these raw bits, or `None` when a bit above FAP 68 is set.
    pub fn from_bits(bits: u128) -> Option<FapMask> {
        (bits & !Self::ALL.0 == 0).then_some(FapMask(bits))
    }

    pub fn bits(self) -> u128 {
        self.0
    }

    /// Whether FAP `fap` (1..=68) is set; `false` for numbers outside that range.
    pub fn is_set(self, fap: u8) -> bool {
        (1..=NUM_FAPS as u8).contains(&fap) && self.0 & (1u128 << (fap - 1)) != 0
    }

    /// Sets or clears FAP `fap`.
    ///
    /// # Panics
    /// When `fap` is not in 1..=68: that is a programming error, not bad input.
    pub fn set(&mut self, fap: u8, on: bool) {
        assert!(
            (1..=NUM_FAPS as u8).contains(&fap),
            "FAP {fap} is not in 1..=68"
        );
        let bit = 1u128 << (fap - 1);
        if on {
            self.0 |= bit;
        } else {
            self.0 &= !bit;
        }
    }

    /// The set FAP numbers, ascending.
    pub fn iter(self) -> impl Iterator<Item = u8> {
        (1..=NUM_FAPS as u8).filter(move |&f| self.is_set(f))
    }

    /// Number of set flags.
    pub fn count(self) -> usize {
        self.0.count_ones() as usize
    }

    /// Number of values a value line carries for this mask: one per flag, except FAP 1 takes
    /// 4 and FAP 2 takes 6.
    pub fn value_count(self) -> usize {
        self.count() + if self.is_set(1) { 3 } else { 0 } + if self.is_set(2) { 5 } else { 0 }
    }
}

/// FAP 1: blend of two visemes (MPEG-4 viseme numbers 0..=14). Decoded and kept, not animated.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Viseme {
    pub select1: f32,
    pub select2: f32,
    /// 0..=63: weight of `select1` is `blend / 63`.
    pub blend: f32,
    /// Non-zero when the frame defines the viseme rather than plays it.
    pub def: f32,
}

impl Viseme {
    /// The four values in `.fap` order.
    pub fn to_array(self) -> [f32; 4] {
        [self.select1, self.select2, self.blend, self.def]
    }
}

/// FAP 2: blend of two expressions (1..=6: joy, sadness, anger, fear, disgust, surprise) with
/// intensities 0..=63. Decoded and kept, not animated.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Expression {
    pub select1: f32,
    pub intensity1: f32,
    pub select2: f32,
    pub intensity2: f32,
    pub init_face: f32,
    pub def: f32,
}

impl Expression {
    /// The six values in `.fap` order.
    pub fn to_array(self) -> [f32; 6] {
        [
            self.select1,
            self.intensity1,
            self.select2,
            self.intensity2,
            self.init_face,
            self.def,
        ]
    }
}

/// One frame as the file states it: only masked-on FAPs carry values (see
/// [`super::timeline::resolve`] for absolute per-frame values).
#[derive(Debug, Clone, PartialEq)]
pub struct FapFrame {
    /// The frame number written in the file (need not start at 0 nor be contiguous).
    pub number: i64,
    pub mask: FapMask,
    /// Index `fap - 1`, in that FAP's FAPU; 0 where the mask is off. `[0]` and `[1]` (FAP 1
    /// and 2) stay 0: their values live in `viseme` and `expression`.
    pub values: [f32; NUM_FAPS],
    /// `Some` exactly when FAP 1 is in the mask.
    pub viseme: Option<Viseme>,
    /// `Some` exactly when FAP 2 is in the mask.
    pub expression: Option<Expression>,
}

impl FapFrame {
    /// A frame that sets nothing.
    pub fn new(number: i64) -> FapFrame {
        FapFrame {
            number,
            mask: FapMask::EMPTY,
            values: [0.0; NUM_FAPS],
            viseme: None,
            expression: None,
        }
    }

    /// The value of low-level FAP `fap` (3..=68) when the mask sets it.
    pub fn value(&self, fap: u8) -> Option<f32> {
        (fap >= 3 && self.mask.is_set(fap)).then(|| self.values[fap as usize - 1])
    }

    /// Sets low-level FAP `fap` (3..=68) and its mask flag.
    ///
    /// # Panics
    /// When `fap` is not in 3..=68 (FAP 1 and 2 go through `viseme` / `expression`).
    pub fn set_value(&mut self, fap: u8, value: f32) {
        assert!(
            (3..=NUM_FAPS as u8).contains(&fap),
            "FAP {fap} is not a low-level FAP"
        );
        self.mask.set(fap, true);
        self.values[fap as usize - 1] = value;
    }
}

/// The `.fap` header line `<version> <name> <fps> <frame count>`.
#[derive(Debug, Clone, PartialEq)]
pub struct FapHeader {
    /// As written, e.g. `2.1`.
    pub version: String,
    /// Free text; may contain spaces or be a Windows path.
    pub name: String,
    /// Positive and finite.
    pub fps: f32,
    /// What the header claims; the frames actually present win (the decoder warns).
    pub frame_count: u64,
}

/// A fully decoded stream.
#[derive(Debug, Clone, PartialEq)]
pub struct FapStream {
    /// `None` for a headerless stream (as a socket client may send).
    pub header: Option<FapHeader>,
    pub frames: Vec<FapFrame>,
    /// Non-fatal findings, each starting with the source name.
    pub warnings: Vec<String>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mask_bits_map_to_fap_numbers() {
        let mut m = FapMask::EMPTY;
        m.set(1, true);
        m.set(68, true);
        assert_eq!(m.bits(), 1 | 1 << 67);
        assert!(m.is_set(1) && m.is_set(68) && !m.is_set(2));
        assert!(!m.is_set(0) && !m.is_set(69));
        assert_eq!(m.iter().collect::<Vec<_>>(), vec![1, 68]);
        m.set(1, false);
        assert_eq!(m.count(), 1);
        assert_eq!(FapMask::ALL.count(), 68);
        assert_eq!(FapMask::ALL.iter().count(), 68);
        assert!(FapMask::from_bits(1 << 68).is_none());
    }

    #[test]
    fn value_count_counts_high_level_faps_wide() {
        let mut m = FapMask::EMPTY;
        m.set(3, true);
        assert_eq!(m.value_count(), 1);
        m.set(1, true);
        assert_eq!(m.value_count(), 5);
        m.set(2, true);
        assert_eq!(m.value_count(), 11);
        assert_eq!(FapMask::ALL.value_count(), 68 + 3 + 5);
    }

    #[test]
    #[should_panic(expected = "not in 1..=68")]
    fn setting_fap_69_is_a_bug() {
        let mut m = FapMask::EMPTY;
        m.set(69, true);
    }

    #[test]
    fn frame_value_reads_only_masked_low_level_faps() {
        let mut f = FapFrame::new(3);
        f.set_value(4, -154.8);
        assert_eq!(f.value(4), Some(-154.8));
        assert_eq!(f.value(5), None);
        assert_eq!(f.value(1), None);
    }
}
