//! ARPAbet phones → MPEG-4 visemes (0 none, 1 p b m, 2 f v, 3 T D, 4 t d, 5 k g, 6 tS dZ S,
//! 7 s z, 8 n l, 9 r, 10 A:, 11 e, 12 I, 13 Q, 14 U; visage's `FAP1.h` order). Festival's
//! English phone set and the Montreal Forced Aligner's (stress digits dropped) are ARPAbet.

use super::read_phones::Phone;

/// What one phone shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PhoneViseme {
    One(u8),
    /// A diphthong: the first viseme, then the second, each half of the phone.
    Two(u8, u8),
    /// `hh`: the mouth of the neighbouring vowel.
    Neighbour,
    Silence,
    Unknown,
}

/// The viseme of an ARPAbet phone (case and stress digits ignored).
pub fn phone_viseme(phone: &str) -> PhoneViseme {
    use PhoneViseme::*;
    let p: String = phone
        .trim()
        .chars()
        .filter(|c| !c.is_ascii_digit())
        .collect::<String>()
        .to_ascii_lowercase();
    match p.as_str() {
        "p" | "b" | "m" | "em" => One(1),
        "f" | "v" => One(2),
        "th" | "dh" => One(3),
        "t" | "d" | "dx" => One(4),
        "k" | "g" | "ng" => One(5),
        "sh" | "zh" | "ch" | "jh" => One(6),
        "s" | "z" => One(7),
        "n" | "l" | "el" | "en" => One(8),
        "r" | "er" | "axr" => One(9),
        "aa" | "ah" | "ax" | "ay" | "aw" => One(10),
        "eh" | "ae" | "ey" => One(11),
        "ih" | "iy" | "y" | "ix" => One(12),
        "ao" | "ow" => One(13),
        "oy" => Two(13, 12),
        "uw" | "uh" | "w" => One(14),
        "hh" | "h" => Neighbour,
        "pau" | "sil" | "sp" | "spn" | "h#" | "#" | "" | "_" => Silence,
        _ => Unknown,
    }
}

/// A stretch of time showing one viseme.
#[derive(Debug, Clone, PartialEq)]
pub struct VisemeSegment {
    /// Seconds.
    pub start: f64,
    pub end: f64,
    /// MPEG-4 viseme 0..=14.
    pub viseme: u8,
    /// The phone it came from (for messages).
    pub phone: String,
}

impl VisemeSegment {
    pub fn centre(&self) -> f64 {
        0.5 * (self.start + self.end)
    }
}

/// Visemes of timed phones. An unknown phone is a warning that names it and shows the
/// neighbouring viseme, never a silently closed mouth.
pub fn visemes_from_phones(phones: &[Phone]) -> (Vec<VisemeSegment>, Vec<String>) {
    let mut warnings = Vec::new();
    let kinds: Vec<PhoneViseme> = phones.iter().map(|p| phone_viseme(&p.label)).collect();
    // The viseme a vowel-borrowing phone takes: the next one that has its own, else the previous.
    let own = |k: &PhoneViseme| match k {
        PhoneViseme::One(v) | PhoneViseme::Two(v, _) => Some(*v),
        PhoneViseme::Silence => Some(0),
        _ => None,
    };
    let borrowed = |i: usize| {
        kinds[i + 1..]
            .iter()
            .find_map(own)
            .or_else(|| kinds[..i].iter().rev().find_map(own))
            .unwrap_or(0)
    };
    let mut out = Vec::new();
    for (i, (p, k)) in phones.iter().zip(&kinds).enumerate() {
        let seg = |start: f64, end: f64, viseme: u8| VisemeSegment {
            start,
            end,
            viseme,
            phone: p.label.clone(),
        };
        match *k {
            PhoneViseme::One(v) => out.push(seg(p.start, p.end, v)),
            PhoneViseme::Two(a, b) => {
                let mid = 0.5 * (p.start + p.end);
                out.push(seg(p.start, mid, a));
                out.push(seg(mid, p.end, b));
            }
            PhoneViseme::Silence => out.push(seg(p.start, p.end, 0)),
            PhoneViseme::Neighbour => out.push(seg(p.start, p.end, borrowed(i))),
            PhoneViseme::Unknown => {
                warnings.push(format!(
                    "unknown phone {:?} at {:.3} s: shown as its neighbour's viseme",
                    p.label, p.start
                ));
                out.push(seg(p.start, p.end, borrowed(i)));
            }
        }
    }
    (out, warnings)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn phone(label: &str, start: f64, end: f64) -> Phone {
        Phone {
            start,
            end,
            label: label.into(),
        }
    }

    #[test]
    fn the_arpabet_table_maps_each_class_and_ignores_stress() {
        use PhoneViseme::*;
        for (p, v) in [
            ("p", One(1)),
            ("M", One(1)),
            ("v", One(2)),
            ("dh", One(3)),
            ("d", One(4)),
            ("ng", One(5)),
            ("jh", One(6)),
            ("z", One(7)),
            ("l", One(8)),
            ("er", One(9)),
            ("AH1", One(10)),
            ("ae", One(11)),
            ("iy0", One(12)),
            ("ow", One(13)),
            ("oy", Two(13, 12)),
            ("w", One(14)),
            ("hh", Neighbour),
            ("pau", Silence),
            ("qq", Unknown),
        ] {
            assert_eq!(phone_viseme(p), v, "{p}");
        }
    }

    #[test]
    fn hh_and_unknown_phones_take_a_neighbour_and_unknown_ones_are_named() {
        let phones = [
            phone("pau", 0.0, 0.1),
            phone("hh", 0.1, 0.2),
            phone("aa", 0.2, 0.4),
            phone("qq", 0.4, 0.5),
            phone("oy", 0.5, 0.7),
        ];
        let (segs, warnings) = visemes_from_phones(&phones);
        let v: Vec<u8> = segs.iter().map(|s| s.viseme).collect();
        assert_eq!(v, [0, 10, 10, 13, 13, 12]);
        assert_eq!(warnings.len(), 1);
        assert!(warnings[0].contains("\"qq\""), "{warnings:?}");
    }
}
