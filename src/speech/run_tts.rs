//! Text to speech run as a program (as ffmpeg is): festival gives a WAV and its phone end
//! times from one batch command; espeak-ng (many more languages, GPL-3, so never linked)
//! gives a WAV and untimed phonemes, spread over the WAV's voiced stretches.

use super::ipa_arpabet::ipa_to_arpabet;
use super::read_phones::{PhoneFormat, Timing, read_phones};
use super::speech_error::SpeechError;
use super::spread_phones::{spread_phones, voiced_stretches};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// What festival said: the sound and when each phone ends.
#[derive(Debug, Clone)]
pub struct Speech {
    pub wav: PathBuf,
    pub timing: Timing,
}

/// Is festival on PATH?
pub fn festival_available() -> bool {
    runs("festival")
}

/// Does `program --version` run and succeed?
fn runs(program: &str) -> bool {
    Command::new(program)
        .arg("--version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// A failed run's status and the first line it wrote to stderr.
fn failure(status: std::process::ExitStatus, stderr: &[u8]) -> String {
    let err = String::from_utf8_lossy(stderr);
    let why = err
        .lines()
        .find(|l| !l.trim().is_empty())
        .unwrap_or("no output");
    format!("{status} ({why})")
}

/// Speaks `text` with festival into `dir/speech.wav` and `dir/speech.segs`. `voice` is a
/// festival voice name (`kal_diphone`, the one Debian's `festvox-kallpc16k` installs).
pub fn say_with_festival(
    text: &str,
    voice: Option<&str>,
    dir: &Path,
) -> Result<Speech, SpeechError> {
    if !festival_available() {
        return Err(SpeechError::Missing(
            "speech needs festival on PATH (Debian: sudo apt-get install festival \
             festvox-kallpc16k; scripts/setup installs it)"
                .into(),
        ));
    }
    let (wav, segs) = (dir.join("speech.wav"), dir.join("speech.segs"));
    // Scheme strings: backslashes and quotes escaped; newlines are fine inside.
    let quote = |s: &str| format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\""));
    let mut script = String::from("(begin ");
    if let Some(v) = voice {
        if !v.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(SpeechError::Missing(format!(
                "--voice {v:?}: a festival voice name is letters, digits and _"
            )));
        }
        script += &format!("(voice_{v}) ");
    }
    script += &format!(
        "(set! u (Utterance Text {})) (utt.synth u) (utt.save.segs u {}) \
         (utt.save.wave u {} 'riff))",
        quote(text),
        quote(&segs.display().to_string()),
        quote(&wav.display().to_string())
    );
    let out = Command::new("festival")
        .arg("--batch")
        .arg(&script)
        .stdin(Stdio::null())
        .output()
        .map_err(|e| SpeechError::Program {
            program: "festival".into(),
            message: e.to_string(),
        })?;
    let failed = |why: String| SpeechError::Program {
        program: "festival".into(),
        message: why,
    };
    if !out.status.success() || !wav.exists() || !segs.exists() {
        return Err(failed(failure(out.status, &out.stderr)));
    }
    let text = std::fs::read_to_string(&segs).map_err(|e| failed(e.to_string()))?;
    let timing = read_phones(&text, &segs.display().to_string(), PhoneFormat::Segs)?;
    Ok(Speech { wav, timing })
}

/// Is espeak-ng on PATH?
pub fn espeak_available() -> bool {
    runs("espeak-ng")
}

/// Speaks `text` with espeak-ng into `dir/speech.wav`. `voice` is an espeak-ng voice or
/// language (`de`, `fr`, `en-us`; `espeak-ng --voices` lists them). Its command line gives
/// phonemes without times (`--ipa`, one clause per line), so the timing is approximate:
/// each clause is spread over a voiced stretch of the WAV ([`spread_phones`]).
pub fn say_with_espeak(text: &str, voice: Option<&str>, dir: &Path) -> Result<Speech, SpeechError> {
    if !espeak_available() {
        return Err(SpeechError::Missing(
            "--tts espeak-ng needs espeak-ng on PATH (Debian: sudo apt-get install espeak-ng; \
             scripts/setup installs it)"
                .into(),
        ));
    }
    let wav = dir.join("speech.wav");
    let mut command = Command::new("espeak-ng");
    if let Some(v) = voice {
        if !v
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '+' | '/'))
        {
            return Err(SpeechError::Missing(format!(
                "--voice {v:?}: an espeak-ng voice is letters, digits, -, _, + and /"
            )));
        }
        command.arg("-v").arg(v);
    }
    // `--` so that text starting with "-" is spoken, not read as an option.
    let out = command
        .args(["--ipa", "--sep=_", "-w"])
        .arg(&wav)
        .arg("--")
        .arg(text)
        .stdin(Stdio::null())
        .output()
        .map_err(|e| SpeechError::Program {
            program: "espeak-ng".into(),
            message: e.to_string(),
        })?;
    let failed = |why: String| SpeechError::Program {
        program: "espeak-ng".into(),
        message: why,
    };
    if !out.status.success() || !wav.exists() {
        let voice = voice.map_or(String::new(), |v| format!("with --voice {v}: "));
        return Err(failed(format!(
            "{voice}{}",
            failure(out.status, &out.stderr)
        )));
    }
    let clauses: Vec<Vec<String>> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|line| {
            line.split(|c: char| c == '_' || c.is_whitespace())
                .filter(|p| !p.is_empty())
                .flat_map(ipa_to_arpabet)
                .collect()
        })
        .collect();
    let clip = crate::player::read_wav_samples(&wav).map_err(|e| SpeechError::File {
        file: e.file,
        message: e.message,
    })?;
    // Channels averaged: the stretches are where any of them sounds.
    let channels = clip.channels.max(1) as usize;
    let mono: Vec<f32> = clip
        .samples
        .chunks(channels)
        .map(|c| c.iter().sum::<f32>() / c.len() as f32)
        .collect();
    let phones = spread_phones(&clauses, &voiced_stretches(&mono, clip.sample_rate));
    if phones.is_empty() {
        return Err(failed("it spoke no sound or no phoneme".into()));
    }
    Ok(Speech {
        wav,
        timing: Timing::Phones(phones),
    })
}
