//! Table channels: the 68 FAPs, then one channel per viseme and per expression a head may
//! define itself.
//!
//! MPEG-4 lets a face define its own visemes and expressions: a FaceDefTable for `fapID` 1 or 2
//! with a `highLevelSelect` (ISO/IEC 14496-1 §7.12.3, BIFS `FaceDefTables`) holds the
//! displacement of that one viseme or expression at full strength. faplay gives each such table
//! a channel of its own after the FAPs, numbered like FAPs (1-based) so a table entry names
//! either: FAP n is channel n (3..=68), viseme v is channel 69 + v, expression e is 84 + e. A
//! channel's value is a weight (1 = the table's full displacement), not a FAP value, and its
//! unit ([`super::Fapu::for_fap`]) is 1.
//!
//! In glTF the tables are morph targets named as Oculus names its visemes (`viseme_sil`,
//! `viseme_PP` … `viseme_U`, in MPEG-4's order) and `expression_joy` … `expression_surprise`.

use super::lookup::{NUM_FAPS, fap_by_name};

/// MPEG-4 visemes 0..=14 (ISO/IEC 14496-2 Table C-1).
pub const VISEMES: usize = 15;
/// MPEG-4 expressions 0..=6 (ISO/IEC 14496-2 Table C-2).
pub const EXPRESSIONS: usize = 7;
/// Channels in a shown-values vector: the FAPs' slots, then the visemes', then the expressions'.
pub const NUM_CHANNELS: usize = NUM_FAPS + VISEMES + EXPRESSIONS;

/// Oculus's viseme names, in MPEG-4's viseme order (0 none … 14 U); a morph target named
/// `viseme_<name>` (any case) is that viseme's table.
pub const OCULUS_VISEMES: [&str; VISEMES] = [
    "sil", "PP", "FF", "TH", "DD", "kk", "CH", "SS", "nn", "RR", "aa", "E", "I", "O", "U",
];
/// MPEG-4's expression names, in their order; a morph target named `expression_<name>` is that
/// expression's table.
pub const EXPRESSION_KEYS: [&str; EXPRESSIONS] = [
    "neutral", "joy", "sadness", "anger", "fear", "disgust", "surprise",
];

/// What a channel number stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channel {
    /// A FAP, 1..=68.
    Fap(u8),
    /// A head-defined viseme, 0..=14.
    Viseme(u8),
    /// A head-defined expression, 0..=6.
    Expression(u8),
}

impl Channel {
    /// The channel numbered `n` (1-based, as FAP numbers); `None` past the last.
    pub fn of(n: u8) -> Option<Channel> {
        let n = n as usize;
        match n {
            1..=NUM_FAPS => Some(Channel::Fap(n as u8)),
            _ if n > NUM_FAPS && n <= NUM_FAPS + VISEMES => {
                Some(Channel::Viseme((n - NUM_FAPS - 1) as u8))
            }
            _ if n > NUM_FAPS + VISEMES && n <= NUM_CHANNELS => {
                Some(Channel::Expression((n - NUM_FAPS - VISEMES - 1) as u8))
            }
            _ => None,
        }
    }

    /// Its number, 1-based (a FAP's own number).
    pub fn number(self) -> u8 {
        match self {
            Channel::Fap(n) => n,
            Channel::Viseme(v) => (NUM_FAPS + 1) as u8 + v,
            Channel::Expression(e) => (NUM_FAPS + VISEMES + 1) as u8 + e,
        }
    }

    /// Its slot in a shown-values vector (`number − 1`).
    pub fn slot(self) -> usize {
        self.number() as usize - 1
    }

    /// A FAP's MPEG-4 name, else `viseme_PP` / `expression_joy` as morph targets are named.
    pub fn name(self) -> String {
        match self {
            Channel::Fap(n) => super::fap(n).map_or(format!("fap{n}"), |f| f.name.to_string()),
            Channel::Viseme(v) => format!("viseme_{}", OCULUS_VISEMES[v as usize]),
            Channel::Expression(e) => format!("expression_{}", EXPRESSION_KEYS[e as usize]),
        }
    }

    /// The channel a morph target or table entry is named for: a FAP by any name
    /// [`fap_by_name`] takes, or `viseme_<Oculus name>` / `expression_<name>` (any case).
    pub fn by_name(name: &str) -> Option<Channel> {
        let lower = name.trim().to_ascii_lowercase();
        if let Some(rest) = lower.strip_prefix("viseme_") {
            return OCULUS_VISEMES
                .iter()
                .position(|v| v.eq_ignore_ascii_case(rest))
                .map(|v| Channel::Viseme(v as u8));
        }
        if let Some(rest) = lower.strip_prefix("expression_") {
            return EXPRESSION_KEYS
                .iter()
                .position(|e| *e == rest)
                .map(|e| Channel::Expression(e as u8));
        }
        fap_by_name(&lower).map(|f| Channel::Fap(f.number))
    }

    /// A viseme or an expression: its value is a weight, its unit 1.
    pub fn is_weight(self) -> bool {
        !matches!(self, Channel::Fap(_))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_follow_the_faps_then_visemes_then_expressions() {
        assert_eq!(Channel::of(68), Some(Channel::Fap(68)));
        assert_eq!(Channel::of(69), Some(Channel::Viseme(0)));
        assert_eq!(Channel::of(83), Some(Channel::Viseme(14)));
        assert_eq!(Channel::of(84), Some(Channel::Expression(0)));
        assert_eq!(Channel::of(90), Some(Channel::Expression(6)));
        assert_eq!((Channel::of(0), Channel::of(91)), (None, None));
        for n in 1..=NUM_CHANNELS as u8 {
            let c = Channel::of(n).unwrap();
            assert_eq!(c.number(), n);
            assert_eq!(Channel::by_name(&c.name()), Some(c), "{n} {}", c.name());
        }
    }

    #[test]
    fn morph_names_read_as_oculus_and_mpeg4_name_them() {
        assert_eq!(Channel::by_name("viseme_PP"), Some(Channel::Viseme(1)));
        assert_eq!(Channel::by_name("VISEME_kk"), Some(Channel::Viseme(5)));
        assert_eq!(Channel::by_name("viseme_U"), Some(Channel::Viseme(14)));
        assert_eq!(
            Channel::by_name("expression_joy"),
            Some(Channel::Expression(1))
        );
        assert_eq!(
            Channel::by_name("Expression_Surprise"),
            Some(Channel::Expression(6))
        );
        assert_eq!(Channel::by_name("open_jaw"), Some(Channel::Fap(3)));
        assert_eq!(Channel::by_name("viseme_XX"), None);
        assert_eq!(Channel::by_name("expression_boredom"), None);
        assert_eq!(Channel::by_name("jawOpen"), None);
    }
}
