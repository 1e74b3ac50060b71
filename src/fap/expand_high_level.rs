//! FAP 1 (viseme) and FAP 2 (expression) as low-level FAP vectors, so they play on any head
//! through its tables, cloned or not.
//!
//! Semantics (ISO/IEC 14496-2 §C.2, as visage's `FAP1.h` states them): a viseme frame shows
//! `v1 · b/63 + v2 · (1 − b/63)` for `viseme_blend` b; an expression frame shows
//! `e1 · i1/63 + e2 · i2/63` for intensities i1, i2. Xface 1.0 halves the viseme blend (blend 0
//! gives a 50/50 mix); that is not copied.
//!
//! **High-level and low-level together add up** (as Crystal's Xface does): a frame's shown
//! value of FAP n is its low-level value plus the viseme's and the expression's. Xface 1.0
//! drops low-level FAPs while FAP 1 or 2 is present and visage averages them; adding is the
//! reading that lets a stream correct a viseme (a wider jaw) without restating it.
//!
//! faplay's own definitions come from the bundled head's authored tables: the 26 Mandarin
//! visemes of `assets/song/fap.fdb` (each a 12-byte name and 68 little-endian f32 in FAPU;
//! phonemes in `assets/song/VisemeList.txt`) and the expressions of
//! `assets/song/7_basic_emotion.fap` (frames named in comment lines, in the order anger,
//! disgust, fear, sadness, surprise, joy, neutral; mapped by name).

use super::decode_text::decode_all;
use super::frame::{Expression, Viseme};
use crate::mpeg4::{Channel, NUM_CHANNELS, NUM_FAPS};
pub use crate::mpeg4::{EXPRESSIONS, VISEMES};
use std::sync::OnceLock;

/// The values a head shows, one per table channel ([`crate::mpeg4::Channel`]): FAP n at
/// `n − 1` in its FAPU (slots 0 and 1, FAPs 1 and 2, stay 0), then a weight in 0..=1 per viseme
/// and per expression the head defines itself.
pub type FapValues = [f32; NUM_CHANNELS];

/// Names of the MPEG-4 visemes, in their order (Oculus uses the same order:
/// `viseme_sil`, `viseme_PP`, … `viseme_U`).
pub const VISEME_NAMES: [&str; VISEMES] = [
    "none", "p b m", "f v", "T D", "t d", "k g", "tS dZ S", "s z", "n l", "r", "A:", "e", "I", "Q",
    "U",
];

/// Names of the MPEG-4 expressions, in their order.
pub const EXPRESSION_NAMES: [&str; EXPRESSIONS] = [
    "neutral", "joy", "sadness", "anger", "fear", "disgust", "surprise",
];

/// Which record of Song's `fap.fdb` stands for each MPEG-4 viseme, and why. Records 1–12 come
/// in pairs that differ in lip-corner stretch (FAP 6/7): the first of a pair is spread, the
/// second rounded.
pub const VISEME_RECORDS: [(usize, &str); VISEMES] = [
    (0, "NA: the neutral mouth"),
    (13, "b1,p1,m1: lips closed"),
    (14, "f: lower lip to the upper teeth"),
    // Mandarin has no dental fricative: the tongue-tip stop with spread lips is nearest.
    (
        1,
        "d1,t1,n1 (Mandarin lacks th/dh: the nearest tongue-tip consonant)",
    ),
    (1, "d1,t1,n1"),
    (5, "g1,k1,h1"),
    // English sh/ch/j protrude the lips: the rounded retroflex record.
    (10, "zh,ch,sh,r2 (rounded)"),
    (11, "z,c,s1"),
    (3, "l1"),
    // English r is rounded; Mandarin's r shares the retroflex records.
    (10, "zh,ch,sh,r2 (rounded)"),
    (15, "a,ang: the open jaw"),
    (20, "e"),
    (23, "i"),
    (18, "o: open and rounded"),
    (24, "u"),
];

/// Definitions of every viseme and expression as low-level FAP vectors (index `fap − 1`, in
/// each FAP's FAPU; slots 0 and 1 stay 0), and which of them the head defines itself.
#[derive(Debug, Clone, PartialEq)]
pub struct HighLevel {
    pub visemes: [[f32; NUM_FAPS]; VISEMES],
    pub expressions: [[f32; NUM_FAPS]; EXPRESSIONS],
    /// Where the definitions came from, for `info`.
    pub source: String,
    /// Visemes the head has a table of its own for (played on their channel, not as FAPs).
    pub head_visemes: [bool; VISEMES],
    /// Expressions the head has a table of its own for.
    pub head_expressions: [bool; EXPRESSIONS],
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum HighLevelError {
    #[error("{file}: {len} bytes is not a whole number of 284-byte viseme records")]
    FdbSize { file: String, len: usize },
    #[error("{file}: record {record} is missing (the file has {count})")]
    FdbRecord {
        file: String,
        record: usize,
        count: usize,
    },
    #[error("{file}: {message}")]
    Expressions { file: String, message: String },
}

impl crate::exit::ExitCode for HighLevelError {
    fn exit_code(&self) -> i32 {
        crate::exit::INPUT
    }
}

const FDB_RECORD: usize = 12 + 4 * NUM_FAPS;
const SONG_FDB: &[u8] = include_bytes!("../../assets/song/fap.fdb");
const SONG_EXPRESSIONS: &str = include_str!("../../assets/song/7_basic_emotion.fap");

impl HighLevel {
    /// faplay's own definitions (see the module's documentation), parsed once.
    pub fn faplay() -> &'static HighLevel {
        static BUILT_IN: OnceLock<HighLevel> = OnceLock::new();
        BUILT_IN.get_or_init(|| {
            let visemes = visemes_from_fdb(SONG_FDB, "assets/song/fap.fdb", &VISEME_RECORDS)
                .expect("the bundled fap.fdb is checked by a test");
            let expressions =
                expressions_from_fap(SONG_EXPRESSIONS, "assets/song/7_basic_emotion.fap")
                    .expect("the bundled 7_basic_emotion.fap is checked by a test");
            HighLevel {
                visemes,
                expressions,
                source: "faplay's (Song's authored fap.fdb visemes and 7_basic_emotion.fap \
                         expressions)"
                    .into(),
                head_visemes: [false; VISEMES],
                head_expressions: [false; EXPRESSIONS],
            }
        })
    }

    /// faplay's definitions, except where a head's tables define a viseme or expression of
    /// their own: `channels` are the channel numbers its tables have entries for
    /// ([`crate::fat::Fat::faps`]). A head's own viseme plays its table (MPEG-4's
    /// FaceDefTable with `highLevelSelect`); the others still play faplay's FAP vectors.
    pub fn for_channels(channels: &[u8]) -> HighLevel {
        let mut h = HighLevel::faplay().clone();
        for c in channels.iter().filter_map(|&n| Channel::of(n)) {
            match c {
                Channel::Viseme(v) => h.head_visemes[v as usize] = true,
                Channel::Expression(e) => h.head_expressions[e as usize] = true,
                Channel::Fap(_) => {}
            }
        }
        h
    }

    /// Whether the head defines any viseme or expression of its own.
    pub fn has_head_definitions(&self) -> bool {
        self.head_visemes
            .iter()
            .chain(&self.head_expressions)
            .any(|&d| d)
    }

    /// The viseme a frame shows: `v1 · b/63 + v2 · (1 − b/63)`, b clamped to 0..=63. A select
    /// outside 0..=14 counts as viseme 0 (none).
    pub fn viseme(&self, v: &Viseme) -> [f32; NUM_FAPS] {
        let [(a, wa), (b, wb)] = viseme_weights(v);
        let (a, b) = (&self.visemes[a], &self.visemes[b]);
        std::array::from_fn(|i| a[i] * wa + b[i] * wb)
    }

    /// The expression a frame shows: `e1 · i1/63 + e2 · i2/63`, intensities clamped to 0..=63.
    pub fn expression(&self, e: &Expression) -> [f32; NUM_FAPS] {
        let [(a, wa), (b, wb)] = expression_weights(e);
        let (a, b) = (&self.expressions[a], &self.expressions[b]);
        std::array::from_fn(|i| a[i] * wa + b[i] * wb)
    }

    /// Adds the viseme's and the expression's values to `values`: a viseme or expression the
    /// head defines adds its weight to its channel, any other its FAP vector to the FAPs.
    pub fn add_to(
        &self,
        values: &mut FapValues,
        viseme: Option<&Viseme>,
        expression: Option<&Expression>,
    ) {
        let mut add = |own: bool, channel: Channel, faps: &[f32; NUM_FAPS], weight: f32| {
            if own {
                values[channel.slot()] += weight;
            } else {
                for i in 2..NUM_FAPS {
                    values[i] += faps[i] * weight;
                }
            }
        };
        for (i, weight) in viseme.map(viseme_weights).into_iter().flatten() {
            let channel = Channel::Viseme(i as u8);
            add(self.head_visemes[i], channel, &self.visemes[i], weight);
        }
        for (i, weight) in expression.map(expression_weights).into_iter().flatten() {
            let channel = Channel::Expression(i as u8);
            add(
                self.head_expressions[i],
                channel,
                &self.expressions[i],
                weight,
            );
        }
    }
}

/// The two visemes a frame shows and their weights: `b/63` and `1 − b/63`, b clamped to 0..=63;
/// a select outside 0..=14 counts as viseme 0 (none).
fn viseme_weights(v: &Viseme) -> [(usize, f32); 2] {
    let w = (v.blend / 63.0).clamp(0.0, 1.0);
    [
        (index(v.select1, VISEMES), w),
        (index(v.select2, VISEMES), 1.0 - w),
    ]
}

/// The two expressions a frame shows and their weights `i/63`, intensities clamped to 0..=63.
fn expression_weights(e: &Expression) -> [(usize, f32); 2] {
    let w = |i: f32| (i / 63.0).clamp(0.0, 1.0);
    [
        (index(e.select1, EXPRESSIONS), w(e.intensity1)),
        (index(e.select2, EXPRESSIONS), w(e.intensity2)),
    ]
}

/// A select value as a table index; 0 when it is not a whole number in range.
fn index(select: f32, len: usize) -> usize {
    let r = select.round();
    if r.is_finite() && r >= 0.0 && (r as usize) < len && (select - r).abs() < 1e-3 {
        r as usize
    } else {
        0
    }
}

/// Reads the chosen records of an Xface/Crystal viseme database (`fap.fdb`: records of a
/// 12-byte name and 68 little-endian f32 in FAPU).
pub fn visemes_from_fdb(
    bytes: &[u8],
    file: &str,
    records: &[(usize, &str); VISEMES],
) -> Result<[[f32; NUM_FAPS]; VISEMES], HighLevelError> {
    if bytes.len() % FDB_RECORD != 0 {
        return Err(HighLevelError::FdbSize {
            file: file.into(),
            len: bytes.len(),
        });
    }
    let count = bytes.len() / FDB_RECORD;
    let mut out = [[0.0; NUM_FAPS]; VISEMES];
    for (slot, &(record, _)) in out.iter_mut().zip(records) {
        let rec = bytes
            .get(record * FDB_RECORD..(record + 1) * FDB_RECORD)
            .ok_or(HighLevelError::FdbRecord {
                file: file.into(),
                record,
                count,
            })?;
        for (i, v) in rec[12..].chunks_exact(4).enumerate() {
            let x = f32::from_le_bytes([v[0], v[1], v[2], v[3]]);
            // FAPs 1 and 2 are high-level themselves; a record never nests them.
            slot[i] = if i < 2 || !x.is_finite() { 0.0 } else { x };
        }
    }
    Ok(out)
}

/// Expressions from a `.fap` whose frames are named by a comment line before each
/// (`# joy`), mapped to MPEG-4's order by name; an expression the file does not name stays
/// all 0. Expression 0 (neutral) is all 0 whatever the file says: it is added to the stream's
/// own values, so "neutral" must change nothing (Song's file gives its lips 10 FAPU there).
pub fn expressions_from_fap(
    text: &str,
    file: &str,
) -> Result<[[f32; NUM_FAPS]; EXPRESSIONS], HighLevelError> {
    let err = |message: String| HighLevelError::Expressions {
        file: file.into(),
        message,
    };
    let names: Vec<String> = text
        .lines()
        .filter_map(|l| l.trim().strip_prefix('#'))
        .map(|n| n.trim().to_ascii_lowercase())
        .collect();
    let stream = decode_all(text.as_bytes(), file).map_err(|e| err(e.to_string()))?;
    if names.len() != stream.frames.len() {
        return Err(err(format!(
            "{} frames but {} names in comment lines",
            stream.frames.len(),
            names.len()
        )));
    }
    let mut out = [[0.0; NUM_FAPS]; EXPRESSIONS];
    for (name, frame) in names.iter().zip(&stream.frames) {
        let Some(k) = EXPRESSION_NAMES.iter().position(|n| n == name) else {
            return Err(err(format!("{name:?} is no MPEG-4 expression")));
        };
        if k == 0 {
            continue;
        }
        let mut v = frame.values;
        v[0] = 0.0;
        v[1] = 0.0;
        out[k] = v;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mpeg4::fap_slot;

    fn viseme(select1: f32, select2: f32, blend: f32) -> Viseme {
        Viseme {
            select1,
            select2,
            blend,
            def: 0.0,
        }
    }

    #[test]
    fn the_bundled_definitions_parse_and_match_their_records() {
        let h = HighLevel::faplay();
        let jaw = fap_slot("open_jaw").unwrap();
        // Viseme 10 (A:) is Song's record 15 "a": jaw 450 FAPU.
        assert_eq!(h.visemes[10][jaw], 450.0);
        assert!(h.visemes[0].iter().all(|&v| v == 0.0), "none is neutral");
        // p b m close the jaw; every vowel opens it.
        assert_eq!(h.visemes[1][jaw], 0.0);
        assert!(
            [10, 11, 12, 13, 14]
                .iter()
                .all(|&v| h.visemes[v][jaw] > 50.0)
        );
        // Joy raises the lip corners (FAP 12 raise_l_cornerlip); neutral is all 0.
        assert!(h.expressions[1][fap_slot("raise_l_cornerlip").unwrap()] > 0.0);
        assert!(h.expressions[0].iter().all(|&v| v == 0.0));
        assert!((1..EXPRESSIONS).all(|k| h.expressions[k].iter().any(|&v| v != 0.0)));
    }

    #[test]
    fn blend_weighs_the_first_viseme_by_b_over_63() {
        let h = HighLevel::faplay();
        let jaw = fap_slot("open_jaw").unwrap();
        let (a, i) = (h.visemes[10][jaw], h.visemes[12][jaw]);
        for b in [0.0f32, 21.0, 63.0] {
            let w = b / 63.0;
            let got = h.viseme(&viseme(10.0, 12.0, b))[jaw];
            assert!((got - (a * w + i * (1.0 - w))).abs() < 1e-3, "b {b}: {got}");
        }
        // Blend 0 is all of the second viseme, not Xface 1.0's 50/50.
        assert_eq!(h.viseme(&viseme(10.0, 12.0, 0.0))[jaw], i);
        assert_eq!(h.viseme(&viseme(10.0, 12.0, 99.0))[jaw], a, "clamped to 63");
        assert_eq!(
            h.viseme(&viseme(99.0, 2.5, 63.0)),
            [0.0; NUM_FAPS],
            "out of range"
        );
    }

    #[test]
    fn intensities_scale_each_expression_by_i_over_63() {
        let h = HighLevel::faplay();
        let corner = fap_slot("raise_l_cornerlip").unwrap();
        let joy = h.expressions[1][corner];
        let sad = h.expressions[2][corner];
        let e = Expression {
            select1: 1.0,
            intensity1: 42.0,
            select2: 2.0,
            intensity2: 21.0,
            init_face: 0.0,
            def: 0.0,
        };
        let got = h.expression(&e)[corner];
        assert!((got - (joy * 42.0 / 63.0 + sad * 21.0 / 63.0)).abs() < 1e-3);
    }

    #[test]
    fn high_and_low_level_add_up() {
        let h = HighLevel::faplay();
        let jaw = fap_slot("open_jaw").unwrap();
        let mut v = [0.0; NUM_CHANNELS];
        v[jaw] = 100.0;
        h.add_to(&mut v, Some(&viseme(10.0, 0.0, 63.0)), None);
        assert_eq!(v[jaw], 100.0 + 450.0);
        assert_eq!((v[0], v[1]), (0.0, 0.0));
        assert!(v[NUM_FAPS..].iter().all(|&w| w == 0.0), "no head channels");
    }

    #[test]
    fn a_head_defined_viseme_weighs_in_on_its_channel_and_the_others_as_faps() {
        // The head defines viseme 10 (A:) and joy, not viseme 12 (I) nor sadness.
        let h = HighLevel::for_channels(&[3, Channel::Viseme(10).number(), 85]);
        assert!(h.head_visemes[10] && !h.head_visemes[12] && h.head_expressions[1]);
        let jaw = fap_slot("open_jaw").unwrap();
        let mut v = [0.0; NUM_CHANNELS];
        h.add_to(&mut v, Some(&viseme(10.0, 12.0, 21.0)), None);
        let a = Channel::Viseme(10).slot();
        assert!((v[a] - 21.0 / 63.0).abs() < 1e-6, "{}", v[a]);
        // Viseme 12 comes in as faplay's FAP vector, weighted 1 − b/63.
        let i = HighLevel::faplay().visemes[12][jaw];
        assert!((v[jaw] - i * 42.0 / 63.0).abs() < 1e-3, "{}", v[jaw]);
        let e = Expression {
            select1: 1.0,
            intensity1: 63.0,
            select2: 2.0,
            intensity2: 31.5,
            init_face: 0.0,
            def: 0.0,
        };
        let mut w = [0.0; NUM_CHANNELS];
        h.add_to(&mut w, None, Some(&e));
        assert_eq!(w[Channel::Expression(1).slot()], 1.0);
        assert_eq!(w[Channel::Expression(2).slot()], 0.0, "sadness is faplay's");
        let corner = fap_slot("raise_l_cornerlip").unwrap();
        let sad = HighLevel::faplay().expressions[2][corner];
        assert!((w[corner] - sad * 0.5).abs() < 1e-3);
    }

    #[test]
    fn malformed_definitions_name_the_file() {
        let e = visemes_from_fdb(&[0; 100], "x.fdb", &VISEME_RECORDS).unwrap_err();
        assert!(e.to_string().starts_with("x.fdb: 100 bytes"), "{e}");
        let e = visemes_from_fdb(&[0; 284], "x.fdb", &VISEME_RECORDS).unwrap_err();
        assert!(e.to_string().contains("record 13 is missing"), "{e}");
        let e = expressions_from_fap("2.1 x 25 1\n# glee\n0 0 1\n0 5\n", "e.fap").unwrap_err();
        assert!(e.to_string().starts_with("e.fap:"), "{e}");
    }
}
