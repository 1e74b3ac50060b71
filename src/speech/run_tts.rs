//! Text to speech by festival, run as a program (as ffmpeg is): a WAV and its phone end
//! times, from one batch command.

use super::read_phones::{PhoneFormat, Timing, read_phones};
use super::speech_error::SpeechError;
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
    Command::new("festival")
        .arg("--version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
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
        let err = String::from_utf8_lossy(&out.stderr);
        let why = err
            .lines()
            .find(|l| !l.trim().is_empty())
            .unwrap_or("no output");
        return Err(failed(format!("{} ({why})", out.status)));
    }
    let text = std::fs::read_to_string(&segs).map_err(|e| failed(e.to_string()))?;
    let timing = read_phones(&text, &segs.display().to_string(), PhoneFormat::Segs)?;
    Ok(Speech { wav, timing })
}
