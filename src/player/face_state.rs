//! The merged face of live input: several clients' frames folded into one FAP vector.

use crate::fap::{Expression, FapFrame, MaskedPolicy, Viseme};
use crate::fat::FapValues;
use crate::mpeg4::{NUM_CHANNELS, NUM_FAPS};

/// The newest value of every FAP over all frames applied so far, in FAP units.
#[derive(Debug, Clone, PartialEq)]
pub struct FaceState {
    pub values: FapValues,
    pub viseme: Option<Viseme>,
    pub expression: Option<Expression>,
    policy: MaskedPolicy,
}

impl FaceState {
    pub fn new(policy: MaskedPolicy) -> FaceState {
        FaceState {
            values: [0.0; NUM_CHANNELS],
            viseme: None,
            expression: None,
            policy,
        }
    }

    /// Applies one frame: the FAPs it carries win; the others keep their value (`Hold`) or
    /// return to neutral (`Zero`), as for files.
    pub fn apply(&mut self, frame: &FapFrame) {
        for fap in 3..=NUM_FAPS as u8 {
            let i = fap as usize - 1;
            if frame.mask.is_set(fap) {
                self.values[i] = frame.values[i];
            } else if self.policy == MaskedPolicy::Zero {
                self.values[i] = 0.0;
            }
        }
        if frame.mask.is_set(1) || self.policy == MaskedPolicy::Zero {
            self.viseme = frame.viseme;
        }
        if frame.mask.is_set(2) || self.policy == MaskedPolicy::Zero {
            self.expression = frame.expression;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mpeg4::fap_slot;

    #[test]
    fn newest_value_wins_and_unset_faps_follow_the_policy() {
        let frame = |pairs: &[(u8, f32)]| {
            let mut f = FapFrame::new(0);
            for &(fap, v) in pairs {
                f.set_value(fap, v);
            }
            f
        };
        let mut hold = FaceState::new(MaskedPolicy::Hold);
        hold.apply(&frame(&[(3, 100.0), (19, 50.0)]));
        hold.apply(&frame(&[(3, 200.0)]));
        let (jaw, blink) = (
            fap_slot("open_jaw").unwrap(),
            fap_slot("close_t_l_eyelid").unwrap(),
        );
        assert_eq!((hold.values[jaw], hold.values[blink]), (200.0, 50.0));
        let mut zero = FaceState::new(MaskedPolicy::Zero);
        zero.apply(&frame(&[(3, 100.0), (19, 50.0)]));
        zero.apply(&frame(&[(3, 200.0)]));
        assert_eq!((zero.values[jaw], zero.values[blink]), (200.0, 0.0));
    }
}
