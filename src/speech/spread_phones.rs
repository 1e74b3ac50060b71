//! Untimed phones (espeak-ng's, one clause per line) + the sound they were spoken into →
//! approximate timings: each clause over one voiced stretch of the WAV, its phones in
//! proportion to how long such phones last. For languages festival lacks; the timing is
//! approximate and `say` says so.

use super::ipa_arpabet::is_vowel;
use super::read_phones::Phone;

/// A frame of the energy envelope, seconds.
const FRAME: f64 = 0.010;
/// Quieter than this below the loudest frame is silence (dB).
const SILENCE_DB: f64 = -35.0;
/// Gaps shorter than this are inside a word (stops, the closure of p/b/m), not pauses.
const MIN_PAUSE: f64 = 0.12;
/// Vowels last longer than consonants; NOTE: 1.8 is the ratio of mean vowel to mean
/// consonant duration in festival's English output for `faplay bench talk`'s sentence,
/// rounded; espeak-ng's own durations are not available from its command line.
const VOWEL_WEIGHT: f64 = 1.8;

/// The stretches of `samples` (mono, any scale, `rate` per second) that are not silence,
/// as (start, end) seconds; gaps shorter than a pause are bridged.
pub fn voiced_stretches(samples: &[f32], rate: u32) -> Vec<(f64, f64)> {
    let per_frame = ((FRAME * rate as f64).round() as usize).max(1);
    let rms: Vec<f64> = samples
        .chunks(per_frame)
        .map(|c| (c.iter().map(|&s| (s as f64).powi(2)).sum::<f64>() / c.len() as f64).sqrt())
        .collect();
    let loudest = rms.iter().copied().fold(0.0, f64::max);
    if loudest <= 0.0 {
        return Vec::new();
    }
    let threshold = loudest * 10f64.powf(SILENCE_DB / 20.0);
    let frame_secs = per_frame as f64 / rate as f64;
    let mut stretches: Vec<(f64, f64)> = Vec::new();
    let mut open: Option<usize> = None;
    for (i, &r) in rms.iter().chain(std::iter::once(&0.0)).enumerate() {
        match (r > threshold, open) {
            (true, None) => open = Some(i),
            (false, Some(s)) => {
                let (start, end) = (s as f64 * frame_secs, i as f64 * frame_secs);
                match stretches.last_mut() {
                    Some(last) if start - last.1 < MIN_PAUSE => last.1 = end,
                    _ => stretches.push((start, end)),
                }
                open = None;
            }
            _ => {}
        }
    }
    let end = samples.len() as f64 / rate as f64;
    for s in &mut stretches {
        s.1 = s.1.min(end);
    }
    stretches
}

/// Phones (ARPAbet labels, one list per clause) spread over `stretches` (seconds): with as
/// many stretches as clauses, clause k fills stretch k; otherwise all phones fill all voiced
/// time in order, each stretch taking the phones whose share of the weight falls in it.
/// Silence between stretches is `pau`.
pub fn spread_phones(clauses: &[Vec<String>], stretches: &[(f64, f64)]) -> Vec<Phone> {
    let weight = |p: &String| if is_vowel(p) { VOWEL_WEIGHT } else { 1.0 };
    let clauses: Vec<&Vec<String>> = clauses.iter().filter(|c| !c.is_empty()).collect();
    if stretches.is_empty() || clauses.is_empty() {
        return Vec::new();
    }
    // Which phones go into which stretch.
    let groups: Vec<Vec<&String>> = if clauses.len() == stretches.len() {
        clauses.iter().map(|c| c.iter().collect()).collect()
    } else {
        let all: Vec<&String> = clauses.iter().flat_map(|c| c.iter()).collect();
        let total_weight: f64 = all.iter().map(|p| weight(p)).sum();
        let total_time: f64 = stretches.iter().map(|s| s.1 - s.0).sum();
        // Cumulative voiced time at the end of each stretch, as a share of the total.
        let mut bounds = Vec::new();
        let mut t = 0.0;
        for s in stretches {
            t += s.1 - s.0;
            bounds.push(t / total_time);
        }
        let mut groups = vec![Vec::new(); stretches.len()];
        let mut w = 0.0;
        for p in all {
            let centre = (w + 0.5 * weight(p)) / total_weight;
            w += weight(p);
            let k = bounds
                .iter()
                .position(|&b| centre <= b)
                .unwrap_or(stretches.len() - 1);
            groups[k].push(p);
        }
        groups
    };
    let mut phones = Vec::new();
    let mut last_end = 0.0;
    for (&(start, end), group) in stretches.iter().zip(&groups) {
        if group.is_empty() {
            continue;
        }
        if start > last_end {
            phones.push(Phone {
                start: last_end,
                end: start,
                label: "pau".into(),
            });
        }
        let total: f64 = group.iter().map(|p| weight(p)).sum();
        let mut t = start;
        for p in group {
            let d = (end - start) * weight(p) / total;
            phones.push(Phone {
                start: t,
                end: t + d,
                label: (*p).clone(),
            });
            t += d;
        }
        last_end = end;
    }
    phones
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tone(secs: f64, rate: u32) -> Vec<f32> {
        (0..(secs * rate as f64) as usize)
            .map(|i| (i as f32 * 0.05).sin() * 0.5)
            .collect()
    }

    fn silence(secs: f64, rate: u32) -> Vec<f32> {
        vec![0.0; (secs * rate as f64) as usize]
    }

    #[test]
    fn voiced_stretches_find_the_sound_and_bridge_short_gaps() {
        let rate = 16_000;
        let mut s = silence(0.3, rate);
        s.extend(tone(0.5, rate));
        s.extend(silence(0.05, rate)); // a stop's closure: bridged
        s.extend(tone(0.3, rate));
        s.extend(silence(0.4, rate)); // a pause
        s.extend(tone(0.6, rate));
        s.extend(silence(0.2, rate));
        let v = voiced_stretches(&s, rate);
        assert_eq!(v.len(), 2, "{v:?}");
        assert!(
            (v[0].0 - 0.3).abs() < 0.011 && (v[0].1 - 1.15).abs() < 0.011,
            "{v:?}"
        );
        assert!(
            (v[1].0 - 1.55).abs() < 0.011 && (v[1].1 - 2.15).abs() < 0.011,
            "{v:?}"
        );
    }

    #[test]
    fn silence_alone_has_no_voiced_stretch() {
        assert!(voiced_stretches(&silence(1.0, 8000), 8000).is_empty());
    }

    fn words(s: &str) -> Vec<String> {
        s.split(' ').map(String::from).collect()
    }

    #[test]
    fn one_clause_per_stretch_and_pauses_between() {
        let clauses = vec![words("m aa m aa"), words("b iy")];
        let phones = spread_phones(&clauses, &[(0.2, 1.0), (1.5, 1.9)]);
        let labels: Vec<&str> = phones.iter().map(|p| p.label.as_str()).collect();
        assert_eq!(labels, ["pau", "m", "aa", "m", "aa", "pau", "b", "iy"]);
        // Contiguous, and each clause exactly fills its stretch.
        for w in phones.windows(2) {
            assert!((w[0].end - w[1].start).abs() < 1e-12);
        }
        assert!((phones[4].end - 1.0).abs() < 1e-12 && (phones[7].end - 1.9).abs() < 1e-12);
        // A vowel lasts VOWEL_WEIGHT times a consonant.
        let d = |p: &Phone| p.end - p.start;
        assert!((d(&phones[2]) / d(&phones[1]) - VOWEL_WEIGHT).abs() < 1e-9);
    }

    #[test]
    fn with_fewer_stretches_than_clauses_phones_fill_the_voiced_time_in_order() {
        let clauses = vec![words("m aa"), words("b iy"), words("s uw")];
        let phones = spread_phones(&clauses, &[(0.0, 1.0), (2.0, 3.0)]);
        let labels: Vec<&str> = phones.iter().map(|p| p.label.as_str()).collect();
        assert_eq!(labels, ["m", "aa", "b", "pau", "iy", "s", "uw"]);
        assert!(phones.iter().all(|p| p.end > p.start));
        assert!((phones.last().unwrap().end - 3.0).abs() < 1e-12);
    }
}
