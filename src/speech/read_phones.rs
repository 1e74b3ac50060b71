//! Phone timings from files: festival `.segs`/`.lab`, Crystal's phone files (Xface-era
//! Crystal.TTVS: phone, pause before, duration), MBROLA `.pho` (what Xface feeds MBROLA: SAMPA
//! phone, duration in ms, pitch points), the phones tier of a Praat TextGrid (Montreal Forced
//! Aligner), viseme timelines (a time in seconds and an MPEG-4 viseme number or an Oculus
//! viseme name per line), and Rhubarb Lip Sync's mouth shapes (TSV or JSON).

use super::phone_viseme::{VisemeSegment, visemes_from_phones};
use super::speech_error::SpeechError;
use std::path::Path;

/// One timed phone, seconds from the start of the sound.
#[derive(Debug, Clone, PartialEq)]
pub struct Phone {
    pub start: f64,
    pub end: f64,
    pub label: String,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PhoneFormat {
    /// festival's `utt.save.segs` / xlabel `.lab`: `#` ends a header, then `END_TIME N PHONE`.
    Segs,
    /// Crystal's phone file: `PHONE PAUSE_BEFORE DURATION …`, `#` comments.
    Crystal,
    /// A Praat TextGrid (long text form); the tier named "phones", else the last interval tier.
    TextGrid,
    /// `TIME VISEME` lines: each viseme starts at its time and lasts until the next line's.
    Visemes,
    /// MBROLA `.pho`: `PHONE DURATION_MS [POSITION PITCH]…`, `;` comments, SAMPA phones.
    Pho,
    /// Rhubarb Lip Sync's TSV (`TIME\tSHAPE`, shapes A–H and X) or JSON (`mouthCues`).
    Rhubarb,
}

/// Phones, or visemes when the file names visemes itself.
#[derive(Debug, Clone, PartialEq)]
pub enum Timing {
    Phones(Vec<Phone>),
    Visemes(Vec<VisemeSegment>),
}

impl Timing {
    /// The visemes to show, with warnings naming unknown phones.
    pub fn visemes(&self) -> (Vec<VisemeSegment>, Vec<String>) {
        match self {
            Timing::Phones(p) => visemes_from_phones(p),
            Timing::Visemes(v) => (v.clone(), Vec::new()),
        }
    }

    /// When the last phone or viseme ends, seconds.
    pub fn end(&self) -> f64 {
        match self {
            Timing::Phones(p) => p.last().map_or(0.0, |p| p.end),
            Timing::Visemes(v) => v.last().map_or(0.0, |v| v.end),
        }
    }
}

/// How long the last entry of a viseme timeline lasts (nothing follows to end it).
const LAST_VISEME: f64 = 0.1;

/// Oculus viseme names in MPEG-4 order (their order is the same).
const OCULUS: [&str; 15] = [
    "sil", "pp", "ff", "th", "dd", "kk", "ch", "ss", "nn", "rr", "aa", "e", "i", "o", "u",
];

/// The format from the extension, else from the content.
pub fn detect_format(path: &Path, text: &str) -> PhoneFormat {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    match ext.as_deref() {
        Some("segs" | "lab") => return PhoneFormat::Segs,
        Some("textgrid") => return PhoneFormat::TextGrid,
        Some("pho") => return PhoneFormat::Pho,
        _ => {}
    }
    if text.contains("ooTextFile") {
        return PhoneFormat::TextGrid;
    }
    if text.contains("\"mouthCues\"") {
        return PhoneFormat::Rhubarb;
    }
    // Rhubarb's TSV: every shape one of its letters (its B–D, F–H and X are no Oculus name).
    let labels: Vec<&str> = text
        .lines()
        .filter_map(|l| l.split_whitespace().nth(1))
        .collect();
    if !labels.is_empty() && labels.iter().all(|l| rhubarb_viseme(l).is_some()) {
        return PhoneFormat::Rhubarb;
    }
    let first = text
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with('#'));
    let fields: Vec<&str> = first.map_or(Vec::new(), |l| l.split_whitespace().collect());
    match fields.as_slice() {
        [t, _, _, ..] if t.parse::<f64>().is_ok() => PhoneFormat::Segs,
        [t, _] if t.parse::<f64>().is_ok() => PhoneFormat::Visemes,
        _ => PhoneFormat::Crystal,
    }
}

pub fn read_phones_file(path: &Path, format: Option<PhoneFormat>) -> Result<Timing, SpeechError> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| SpeechError::File {
        file: file.clone(),
        message: e.to_string(),
    })?;
    let text = String::from_utf8_lossy(&bytes);
    let format = format.unwrap_or_else(|| detect_format(path, &text));
    read_phones(&text, &file, format)
}

pub fn read_phones(text: &str, file: &str, format: PhoneFormat) -> Result<Timing, SpeechError> {
    let syntax = |line: usize, message: String| SpeechError::Syntax {
        file: file.into(),
        line,
        message,
    };
    let number = |s: &str, line: usize, what: &str| -> Result<f64, SpeechError> {
        match s.parse::<f64>() {
            Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
            _ => Err(syntax(
                line,
                format!("{what} {s:?} is not a time in seconds"),
            )),
        }
    };
    let timing = match format {
        PhoneFormat::Segs => {
            let mut phones: Vec<Phone> = Vec::new();
            let body = text
                .lines()
                .enumerate()
                .skip_while(|(_, l)| l.trim() != "#");
            let mut seen_header = false;
            for (i, line) in body {
                if !seen_header {
                    seen_header = true;
                    continue;
                }
                let f: Vec<&str> = line.split_whitespace().collect();
                if f.is_empty() {
                    continue;
                }
                if f.len() < 3 {
                    return Err(syntax(i + 1, "expected END_TIME N PHONE".into()));
                }
                let end = number(f[0], i + 1, "end time")?;
                let start = phones.last().map_or(0.0, |p| p.end);
                if end < start {
                    return Err(syntax(i + 1, format!("end time {end} is before {start}")));
                }
                phones.push(Phone {
                    start,
                    end,
                    label: f[2].to_string(),
                });
            }
            if !seen_header {
                return Err(syntax(1, "no `#` line ends the header".into()));
            }
            Timing::Phones(phones)
        }
        PhoneFormat::Crystal => {
            let mut phones = Vec::new();
            let mut t = 0.0;
            for (i, line) in text.lines().enumerate() {
                let line = line.trim();
                if line.is_empty() || line.starts_with('#') {
                    continue;
                }
                let f: Vec<&str> = line.split_whitespace().collect();
                if f.len() < 3 {
                    return Err(syntax(i + 1, "expected PHONE PAUSE_BEFORE DURATION".into()));
                }
                let pause = number(f[1], i + 1, "pause")?;
                let duration = number(f[2], i + 1, "duration")?;
                if pause > 0.0 {
                    phones.push(Phone {
                        start: t,
                        end: t + pause,
                        label: "pau".into(),
                    });
                }
                let start = t + pause;
                t = start + duration;
                phones.push(Phone {
                    start,
                    end: t,
                    label: f[0].to_string(),
                });
            }
            Timing::Phones(phones)
        }
        PhoneFormat::TextGrid => Timing::Phones(read_textgrid(text, file)?),
        PhoneFormat::Pho => {
            let mut phones: Vec<Phone> = Vec::new();
            for (i, line) in text.lines().enumerate() {
                let line = line.split(';').next().unwrap_or("").trim();
                if line.is_empty() {
                    continue;
                }
                let f: Vec<&str> = line.split_whitespace().collect();
                if f.len() < 2 {
                    return Err(syntax(i + 1, "expected PHONE DURATION_MS".into()));
                }
                let ms = number(f[1], i + 1, "duration")?;
                let start = phones.last().map_or(0.0, |p| p.end);
                phones.push(Phone {
                    start,
                    end: start + ms / 1000.0,
                    label: sampa_to_arpabet(f[0]).unwrap_or(f[0]).to_string(),
                });
            }
            Timing::Phones(phones)
        }
        PhoneFormat::Rhubarb => Timing::Visemes(read_rhubarb(text, file)?),
        PhoneFormat::Visemes => {
            let mut starts: Vec<(f64, u8, String, usize)> = Vec::new();
            for (i, line) in text.lines().enumerate() {
                let line = line.trim();
                if line.is_empty() || line.starts_with('#') {
                    continue;
                }
                let f: Vec<&str> = line.split_whitespace().collect();
                if f.len() != 2 {
                    return Err(syntax(i + 1, "expected TIME VISEME".into()));
                }
                let t = number(f[0], i + 1, "time")?;
                let name = f[1].to_ascii_lowercase();
                let name = name.strip_prefix("viseme_").unwrap_or(&name);
                let v = match name.parse::<u8>() {
                    Ok(n) if n < 15 => n,
                    _ => OCULUS.iter().position(|o| *o == name).ok_or_else(|| {
                        syntax(
                            i + 1,
                            format!(
                                "{:?} is no MPEG-4 viseme (0..=14) or Oculus viseme name",
                                f[1]
                            ),
                        )
                    })? as u8,
                };
                if starts.last().is_some_and(|s| t < s.0) {
                    return Err(syntax(i + 1, "times must not decrease".into()));
                }
                starts.push((t, v, f[1].to_string(), i + 1));
            }
            let segs = starts
                .iter()
                .enumerate()
                .map(|(k, (t, v, label, _))| VisemeSegment {
                    start: *t,
                    end: starts.get(k + 1).map_or(t + LAST_VISEME, |n| n.0),
                    viseme: *v,
                    phone: label.clone(),
                })
                .collect();
            Timing::Visemes(segs)
        }
    };
    Ok(timing)
}

/// Rhubarb Lip Sync's mouth shapes as MPEG-4 visemes (its documentation's shapes: A closed
/// for P B M, B slightly open with clenched teeth, C open, D wide open, E slightly rounded,
/// F puckered, G upper teeth on the lower lip, H tongue raised for L, X idle).
fn rhubarb_viseme(shape: &str) -> Option<u8> {
    Some(match shape {
        "A" => 1,
        "B" => 7,
        "C" => 11,
        "D" => 10,
        "E" => 13,
        "F" => 14,
        "G" => 2,
        "H" => 8,
        "X" => 0,
        _ => return None,
    })
}

/// Rhubarb's TSV (`TIME\tSHAPE`, each lasting until the next) or JSON
/// (`{"mouthCues": [{"start": …, "end": …, "value": "A"}, …]}`).
fn read_rhubarb(text: &str, file: &str) -> Result<Vec<VisemeSegment>, SpeechError> {
    let syntax = |line: usize, message: String| SpeechError::Syntax {
        file: file.into(),
        line,
        message,
    };
    let shape = |v: &str, line: usize| {
        rhubarb_viseme(v)
            .ok_or_else(|| syntax(line, format!("{v:?} is no Rhubarb mouth shape (A–H, X)")))
    };
    if text.trim_start().starts_with('{') {
        let json: serde_json::Value =
            serde_json::from_str(text).map_err(|e| SpeechError::Syntax {
                file: file.into(),
                line: e.line(),
                message: e.to_string(),
            })?;
        let cues = json["mouthCues"]
            .as_array()
            .ok_or_else(|| SpeechError::File {
                file: file.into(),
                message: "no \"mouthCues\" array".into(),
            })?;
        return cues
            .iter()
            .enumerate()
            .map(|(k, c)| {
                let field = |name: &str| {
                    c[name]
                        .as_f64()
                        .filter(|v| v.is_finite() && *v >= 0.0)
                        .ok_or_else(|| SpeechError::File {
                            file: file.into(),
                            message: format!("mouthCues[{k}].{name}: expected seconds"),
                        })
                };
                let value = c["value"].as_str().unwrap_or("");
                let (start, end) = (field("start")?, field("end")?);
                if end < start {
                    return Err(SpeechError::File {
                        file: file.into(),
                        message: format!("mouthCues[{k}]: ends ({end}) before it starts ({start})"),
                    });
                }
                Ok(VisemeSegment {
                    start,
                    end,
                    viseme: rhubarb_viseme(value).ok_or_else(|| SpeechError::File {
                        file: file.into(),
                        message: format!(
                            "mouthCues[{k}].value: {value:?} is no Rhubarb mouth shape"
                        ),
                    })?,
                    phone: value.to_string(),
                })
            })
            .collect();
    }
    let mut cues: Vec<(f64, u8, String)> = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let f: Vec<&str> = line.split_whitespace().collect();
        if f.is_empty() {
            continue;
        }
        let [t, v] = f[..] else {
            return Err(syntax(i + 1, "expected TIME SHAPE".into()));
        };
        let t = t
            .parse::<f64>()
            .ok()
            .filter(|t| t.is_finite() && *t >= 0.0)
            .ok_or_else(|| syntax(i + 1, format!("{t:?} is not a time in seconds")))?;
        if cues.last().is_some_and(|c| t < c.0) {
            return Err(syntax(i + 1, "times must not decrease".into()));
        }
        cues.push((t, shape(v, i + 1)?, v.to_string()));
    }
    Ok(cues
        .iter()
        .enumerate()
        .map(|(k, (t, v, label))| VisemeSegment {
            start: *t,
            end: cues.get(k + 1).map_or(t + LAST_VISEME, |n| n.0),
            viseme: *v,
            phone: label.clone(),
        })
        .collect())
}

/// MBROLA's English SAMPA phones as the ARPAbet phones the viseme table knows.
fn sampa_to_arpabet(p: &str) -> Option<&'static str> {
    Some(match p {
        "_" | "#" => "pau",
        "p" => "p",
        "b" => "b",
        "m" => "m",
        "f" => "f",
        "v" => "v",
        "T" => "th",
        "D" => "dh",
        "t" => "t",
        "d" => "d",
        "k" => "k",
        "g" => "g",
        "N" => "ng",
        "tS" => "ch",
        "dZ" => "jh",
        "S" => "sh",
        "Z" => "zh",
        "s" => "s",
        "z" => "z",
        "n" => "n",
        "l" => "l",
        "r" | "r\\" => "r",
        "w" => "w",
        "j" => "y",
        "h" => "hh",
        "A:" | "A" | "a" => "aa",
        "V" => "ah",
        "@" => "ax",
        "{" => "ae",
        "e" | "E" => "eh",
        "eI" | "ei" => "ey",
        "I" => "ih",
        "i:" | "i" => "iy",
        "Q" | "O:" | "O" => "ao",
        "@U" | "oU" | "o" => "ow",
        "OI" => "oy",
        "U" => "uh",
        "u:" | "u" => "uw",
        "aI" | "ai" => "ay",
        "aU" | "au" => "aw",
        "3:" | "3" | "@r" => "er",
        "I@" => "iy",
        "e@" => "eh",
        "U@" => "uw",
        _ => return None,
    })
}

/// The phones tier of a long-form TextGrid: `xmin = …`, `xmax = …`, `text = "…"` per interval.
fn read_textgrid(text: &str, file: &str) -> Result<Vec<Phone>, SpeechError> {
    let mut tiers: Vec<(String, Vec<Phone>)> = Vec::new();
    let (mut xmin, mut xmax) = (None, None);
    for (i, line) in text.lines().enumerate() {
        let l = line.trim();
        let value = |key: &str| {
            l.strip_prefix(key)
                .map(|r| r.trim_start().trim_start_matches('=').trim())
        };
        if let Some(name) = value("name") {
            tiers.push((name.trim_matches('"').to_ascii_lowercase(), Vec::new()));
        } else if let Some(v) = value("xmin") {
            xmin = v.parse::<f64>().ok();
        } else if let Some(v) = value("xmax") {
            xmax = v.parse::<f64>().ok();
        } else if let Some(v) = value("text") {
            let (Some(start), Some(end), Some(tier)) = (xmin, xmax, tiers.last_mut()) else {
                return Err(SpeechError::Syntax {
                    file: file.into(),
                    line: i + 1,
                    message: "an interval's text before its xmin and xmax".into(),
                });
            };
            // Found by the `phones` fuzz target: an interval ending before it starts.
            if !(start.is_finite() && end.is_finite() && start <= end) {
                return Err(SpeechError::Syntax {
                    file: file.into(),
                    line: i + 1,
                    message: format!("an interval from {start} to {end} s"),
                });
            }
            tier.1.push(Phone {
                start,
                end,
                label: v.trim_matches('"').to_string(),
            });
        }
    }
    let pick = tiers
        .iter()
        .position(|(n, _)| n == "phones" || n == "phone")
        .or(tiers.len().checked_sub(1));
    match pick {
        Some(k) => Ok(std::mem::take(&mut tiers[k].1)),
        None => Err(SpeechError::File {
            file: file.into(),
            message: "no interval tier".into(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn phones(t: Timing) -> Vec<(f64, f64, String)> {
        match t {
            Timing::Phones(p) => p.into_iter().map(|p| (p.start, p.end, p.label)).collect(),
            Timing::Visemes(_) => panic!("phones expected"),
        }
    }

    #[test]
    fn festival_segs_chain_end_times() {
        let t = read_phones(
            "EST_File\n#\n0.22 100 pau\n0.3 100 hh\n",
            "a.segs",
            PhoneFormat::Segs,
        )
        .unwrap();
        assert_eq!(
            phones(t),
            [(0.0, 0.22, "pau".into()), (0.22, 0.3, "hh".into())]
        );
    }

    #[test]
    fn crystal_pauses_become_silence() {
        let text = "# Phoneme Bef_Pause Duration\n#\ng   0.22    0.07\neh   0    0.09\n";
        let p = phones(read_phones(text, "c.txt", PhoneFormat::Crystal).unwrap());
        assert_eq!(p.len(), 3);
        assert_eq!(p[0].2, "pau");
        assert!(
            (p[2].0 - 0.29).abs() < 1e-9 && (p[2].1 - 0.38).abs() < 1e-9,
            "{p:?}"
        );
    }

    #[test]
    fn the_phones_tier_of_a_textgrid() {
        let text = r#"File type = "ooTextFile"
Object class = "TextGrid"
item [1]:
    class = "IntervalTier"
    name = "words"
    intervals [1]:
        xmin = 0
        xmax = 0.5
        text = "bob"
item [2]:
    class = "IntervalTier"
    name = "phones"
    intervals [1]:
        xmin = 0
        xmax = 0.1
        text = "B"
    intervals [2]:
        xmin = 0.1
        xmax = 0.3
        text = "AA1"
"#;
        assert_eq!(
            detect_format(Path::new("x.txt"), text),
            PhoneFormat::TextGrid
        );
        let p = phones(read_phones(text, "x", PhoneFormat::TextGrid).unwrap());
        assert_eq!(p, [(0.0, 0.1, "B".into()), (0.1, 0.3, "AA1".into())]);
    }

    #[test]
    fn viseme_timelines_take_numbers_and_oculus_names() {
        let text = "0.0 sil\n0.1 viseme_PP\n0.25 10\n";
        assert_eq!(
            detect_format(Path::new("v.txt"), text),
            PhoneFormat::Visemes
        );
        let Timing::Visemes(v) = read_phones(text, "v.txt", PhoneFormat::Visemes).unwrap() else {
            panic!()
        };
        let got: Vec<(u8, f64)> = v.iter().map(|s| (s.viseme, s.end)).collect();
        assert_eq!(got, [(0, 0.1), (1, 0.25), (10, 0.35)]);
    }

    #[test]
    fn mbrola_pho_durations_chain_and_sampa_becomes_arpabet() {
        let text = "; Xface -> MBROLA\n_ 100\np 50 50 120\nA: 200\n{ 80\n";
        assert_eq!(detect_format(Path::new("x.pho"), text), PhoneFormat::Pho);
        let p = phones(read_phones(text, "x.pho", PhoneFormat::Pho).unwrap());
        let labels: Vec<&str> = p.iter().map(|p| p.2.as_str()).collect();
        assert_eq!(labels, ["pau", "p", "aa", "ae"]);
        assert!((p[3].1 - 0.43).abs() < 1e-9, "{p:?}");
    }

    #[test]
    fn rhubarb_tsv_and_json_give_mouth_shapes_as_visemes() {
        let tsv = "0.00\tX\n0.05\tA\n0.27\tD\n0.40\tG\n";
        assert_eq!(detect_format(Path::new("r.txt"), tsv), PhoneFormat::Rhubarb);
        let Timing::Visemes(v) = read_phones(tsv, "r.txt", PhoneFormat::Rhubarb).unwrap() else {
            panic!()
        };
        assert_eq!(
            v.iter().map(|s| s.viseme).collect::<Vec<_>>(),
            [0, 1, 10, 2]
        );
        let json = r#"{"metadata": {}, "mouthCues": [{"start": 0.0, "end": 0.1, "value": "X"},
            {"start": 0.1, "end": 0.3, "value": "F"}]}"#;
        assert_eq!(
            detect_format(Path::new("r.json"), json),
            PhoneFormat::Rhubarb
        );
        let Timing::Visemes(v) = read_phones(json, "r.json", PhoneFormat::Rhubarb).unwrap() else {
            panic!()
        };
        assert_eq!((v[1].viseme, v[1].end), (14, 0.3));
        let e = read_phones(
            r#"{"mouthCues": [{"start": 0, "end": 1, "value": "Q"}]}"#,
            "q.json",
            PhoneFormat::Rhubarb,
        )
        .unwrap_err();
        assert!(
            e.to_string().starts_with("q.json: mouthCues[0].value"),
            "{e}"
        );
    }

    #[test]
    fn malformed_files_name_file_and_line() {
        let e = read_phones("#\n0.2 100 pau\nzz 1 b\n", "a.segs", PhoneFormat::Segs).unwrap_err();
        assert_eq!(
            e.to_string(),
            "a.segs:3: end time \"zz\" is not a time in seconds"
        );
        let e = read_phones("0.0 sil\n0.1 blah\n", "v.txt", PhoneFormat::Visemes).unwrap_err();
        assert!(e.to_string().starts_with("v.txt:2: \"blah\""), "{e}");
        let e = read_phones("g 0.2\n", "c.txt", PhoneFormat::Crystal).unwrap_err();
        assert!(e.to_string().starts_with("c.txt:1:"), "{e}");
    }

    /// Found by the `phones` fuzz target: a Rhubarb cue out of order made a segment that ends
    /// before it starts (TSV), and a JSON cue could say so itself.
    #[test]
    fn regression_rhubarb_cues_out_of_order_are_errors() {
        let e = read_phones("0.0\tX\n0.5\tA\n0.2\tD\n", "r.tsv", PhoneFormat::Rhubarb);
        assert!(
            e.unwrap_err()
                .to_string()
                .contains("r.tsv:3: times must not decrease")
        );
        let json = r#"{"mouthCues": [{"start": 0.4, "end": 0.3, "value": "F"}]}"#;
        let e = read_phones(json, "r.json", PhoneFormat::Rhubarb).unwrap_err();
        assert!(e.to_string().contains("mouthCues[0]: ends"), "{e}");
    }
}
