//! IPA phonemes (as `espeak-ng --ipa` writes them, in any of its languages) → the ARPAbet
//! phones the viseme table knows. The mouth is what matters, so sounds English lacks take
//! the English phone whose lips and jaw are nearest: ʁ/ʀ (uvular r) → r, x/χ (German
//! "Bach") → k, ç ("ich") → y, y/ʏ (rounded i) → uw, ø/œ (rounded e) → ow.

/// Marks that do not change the mouth's shape: stress, length, tie bars, syllabicity,
/// nasalisation, espeak-ng's secondary-stress and its word-joining marks.
const IGNORED: &[char] = &[
    'ˈ', 'ˌ', 'ː', 'ˑ', '\u{361}', '\u{35c}', '\u{329}', '\u{32f}', '\u{303}', '-', '‿', 'ʰ', 'ʲ',
    'ʷ', 'ˠ', 'ˤ', '\u{325}', '\u{30a}', '\u{31a}',
];

/// Longest matches first: affricates and diphthongs before their parts.
const TABLE: &[(&str, &str)] = &[
    // Affricates.
    ("tʃ", "ch"),
    ("dʒ", "jh"),
    ("ts", "s"),
    ("dz", "z"),
    ("tɕ", "ch"),
    ("dʑ", "jh"),
    ("pf", "f"),
    // Diphthongs.
    ("aɪ", "ay"),
    ("aʊ", "aw"),
    ("eɪ", "ey"),
    ("oʊ", "ow"),
    ("əʊ", "ow"),
    ("ɔɪ", "oy"),
    ("ɔʏ", "oy"),
    ("ɪə", "iy"),
    ("eə", "eh"),
    ("ʊə", "uw"),
    ("aɛ", "ay"),
    ("aɔ", "aw"),
    // Vowels.
    ("a", "aa"),
    ("ɑ", "aa"),
    ("ɐ", "ah"),
    ("ʌ", "ah"),
    ("ə", "ax"),
    ("ɜ", "ax"),
    ("ɚ", "er"),
    ("ɝ", "er"),
    ("æ", "ae"),
    ("e", "eh"),
    ("ɛ", "eh"),
    ("i", "iy"),
    ("ɪ", "ih"),
    ("ɨ", "ih"),
    ("ɯ", "ih"),
    ("o", "ow"),
    ("ɔ", "ao"),
    ("ɒ", "ao"),
    ("u", "uw"),
    ("ʊ", "uh"),
    ("y", "uw"),
    ("ʏ", "uh"),
    ("ø", "ow"),
    ("œ", "ow"),
    // Consonants.
    ("p", "p"),
    ("b", "b"),
    ("m", "m"),
    ("ɱ", "m"),
    ("f", "f"),
    ("v", "v"),
    ("ʋ", "v"),
    ("β", "v"),
    ("ɸ", "f"),
    ("θ", "th"),
    ("ð", "dh"),
    ("t", "t"),
    ("d", "d"),
    ("ʈ", "t"),
    ("ɖ", "d"),
    // English's flapped t ("better"); in other languages espeak-ng writes a tapped r so, which
    // also shows the tongue at the teeth ridge.
    ("ɾ", "dx"),
    ("k", "k"),
    ("ɡ", "g"),
    ("g", "g"),
    ("ŋ", "ng"),
    ("q", "k"),
    ("ɢ", "g"),
    ("x", "k"),
    ("ɣ", "g"),
    ("χ", "k"),
    ("ʃ", "sh"),
    ("ʒ", "zh"),
    ("ɕ", "sh"),
    ("ʑ", "zh"),
    ("ʂ", "sh"),
    ("ʐ", "zh"),
    ("s", "s"),
    ("z", "z"),
    ("n", "n"),
    ("ɲ", "n"),
    ("ɳ", "n"),
    ("l", "l"),
    ("ɫ", "l"),
    ("ʎ", "l"),
    ("ɭ", "l"),
    ("r", "r"),
    ("ɹ", "r"),
    ("ɻ", "r"),
    ("ʁ", "r"),
    ("ʀ", "r"),
    ("w", "w"),
    ("ɥ", "w"),
    ("j", "y"),
    ("ç", "y"),
    ("ʝ", "y"),
    ("h", "hh"),
    ("ɦ", "hh"),
    ("ʔ", "hh"),
];

/// One espeak-ng phoneme (e.g. `ˈuː`, `tʃ`, `aɪ`) as ARPAbet phones, in order; a symbol the
/// table lacks is kept as it is, so the viseme step warns naming it.
pub fn ipa_to_arpabet(phoneme: &str) -> Vec<String> {
    let clean: String = phoneme.chars().filter(|c| !IGNORED.contains(c)).collect();
    let mut out = Vec::new();
    let mut rest = clean.as_str();
    while !rest.is_empty() {
        match TABLE.iter().find(|(ipa, _)| rest.starts_with(ipa)) {
            Some((ipa, arpabet)) => {
                out.push((*arpabet).to_string());
                rest = &rest[ipa.len()..];
            }
            None => {
                let c = rest.chars().next().expect("rest is not empty");
                out.push(c.to_string());
                rest = &rest[c.len_utf8()..];
            }
        }
    }
    // Doubled vowels of one phoneme (espeak-ng writes some long vowels so) show once.
    out.dedup();
    out
}

/// Is this ARPAbet phone a vowel (it lasts longer than a consonant)?
pub fn is_vowel(arpabet: &str) -> bool {
    matches!(
        arpabet,
        "aa" | "ah"
            | "ax"
            | "er"
            | "ae"
            | "eh"
            | "iy"
            | "ih"
            | "ow"
            | "ao"
            | "uw"
            | "uh"
            | "ay"
            | "aw"
            | "ey"
            | "oy"
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::speech::{PhoneViseme, phone_viseme};

    #[test]
    fn stress_and_length_marks_are_dropped_and_affricates_kept_whole() {
        assert_eq!(ipa_to_arpabet("ˈuː"), ["uw"]);
        assert_eq!(ipa_to_arpabet("tʃ"), ["ch"]);
        assert_eq!(ipa_to_arpabet("ˈaɪ"), ["ay"]);
        assert_eq!(ipa_to_arpabet("ɡ"), ["g"]);
        assert_eq!(ipa_to_arpabet("ts"), ["s"]);
    }

    #[test]
    fn german_and_french_sounds_take_the_nearest_english_mouth() {
        // "ich", "Bach", "über", "schön", uvular r.
        let viseme = |ipa: &str| {
            let p = ipa_to_arpabet(ipa);
            assert_eq!(p.len(), 1, "{ipa} → {p:?}");
            phone_viseme(&p[0])
        };
        assert_eq!(viseme("ç"), PhoneViseme::One(12));
        assert_eq!(viseme("x"), PhoneViseme::One(5));
        assert_eq!(viseme("yː"), PhoneViseme::One(14));
        assert_eq!(viseme("øː"), PhoneViseme::One(13));
        assert_eq!(viseme("ʁ"), PhoneViseme::One(9));
        assert_eq!(viseme("ɑ̃"), PhoneViseme::One(10));
    }

    #[test]
    fn every_table_entry_has_a_viseme() {
        for (ipa, arpabet) in TABLE {
            assert!(
                !matches!(phone_viseme(arpabet), PhoneViseme::Unknown),
                "{ipa} → {arpabet} has no viseme"
            );
        }
    }

    #[test]
    fn an_unknown_symbol_is_kept_so_that_it_can_be_named() {
        assert_eq!(ipa_to_arpabet("ǃ"), ["ǃ"]);
        assert!(matches!(phone_viseme("ǃ"), PhoneViseme::Unknown));
    }
}
