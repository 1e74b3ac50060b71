//! What a WAV holds (hound reads the header): enough to lay a sound beside a video.

/// A WAV's length and format.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WavInfo {
    /// Seconds.
    pub duration: f64,
    pub sample_rate: u32,
    pub channels: u16,
}

#[derive(Debug, thiserror::Error)]
#[error("{file}: not a readable WAV: {message}")]
pub struct WavError {
    pub file: String,
    pub message: String,
}

impl crate::exit::ExitCode for WavError {
    fn exit_code(&self) -> i32 {
        crate::exit::INPUT
    }
}

pub fn read_wav_info(path: &std::path::Path) -> Result<WavInfo, WavError> {
    let file = path.display().to_string();
    let f = std::fs::File::open(path).map_err(|e| WavError {
        file: file.clone(),
        message: e.to_string(),
    })?;
    wav_info_from_reader(std::io::BufReader::new(f), &file)
}

/// [`read_wav_info`] of bytes in memory; `file` names them in errors.
pub fn wav_info_from_bytes(bytes: &[u8], file: &str) -> Result<WavInfo, WavError> {
    wav_info_from_reader(std::io::Cursor::new(bytes), file)
}

fn wav_info_from_reader(reader: impl std::io::Read, file: &str) -> Result<WavInfo, WavError> {
    let err = |message: String| WavError {
        file: file.to_string(),
        message,
    };
    let reader = hound::WavReader::new(reader).map_err(|e| err(e.to_string()))?;
    let spec = reader.spec();
    if spec.sample_rate == 0 || spec.channels == 0 {
        return Err(err("zero sample rate or channels".into()));
    }
    Ok(WavInfo {
        // `duration` counts frames (samples per channel).
        duration: reader.duration() as f64 / spec.sample_rate as f64,
        sample_rate: spec.sample_rate,
        channels: spec.channels,
    })
}

/// The whole WAV decoded to samples in −1..=1 (integer PCM of any width, or float), for
/// playing it (`play --audio`).
pub fn read_wav_samples(path: &std::path::Path) -> Result<super::SoundClip, WavError> {
    let err = |message: String| WavError {
        file: path.display().to_string(),
        message,
    };
    let mut reader = hound::WavReader::open(path).map_err(|e| err(e.to_string()))?;
    let spec = reader.spec();
    if spec.sample_rate == 0 || spec.channels == 0 {
        return Err(err("zero sample rate or channels".into()));
    }
    let samples: Result<Vec<f32>, hound::Error> = match spec.sample_format {
        hound::SampleFormat::Float => reader.samples::<f32>().collect(),
        hound::SampleFormat::Int => {
            let full_scale = (1i64 << (spec.bits_per_sample.clamp(1, 32) - 1)) as f32;
            reader
                .samples::<i32>()
                .map(|s| s.map(|s| s as f32 / full_scale))
                .collect()
        }
    };
    Ok(super::SoundClip {
        sample_rate: spec.sample_rate,
        channels: spec.channels,
        samples: samples.map_err(|e| err(e.to_string()))?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_wav_says_its_length_and_a_non_wav_is_an_error_naming_the_file() {
        let dir = std::env::temp_dir().join(format!("faplay-wav-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let wav = dir.join("half.wav");
        let spec = hound::WavSpec {
            channels: 1,
            sample_rate: 8000,
            bits_per_sample: 16,
            sample_format: hound::SampleFormat::Int,
        };
        let mut w = hound::WavWriter::create(&wav, spec).unwrap();
        for _ in 0..4000 {
            w.write_sample(0i16).unwrap();
        }
        w.finalize().unwrap();
        assert_eq!(read_wav_info(&wav).unwrap().duration, 0.5);
        let clip = read_wav_samples(&wav).unwrap();
        assert_eq!(
            (clip.sample_rate, clip.channels, clip.duration()),
            (8000, 1, 0.5)
        );
        let bad = dir.join("bad.wav");
        std::fs::write(&bad, b"not a riff").unwrap();
        let e = read_wav_info(&bad).unwrap_err().to_string();
        assert!(
            e.starts_with(&format!("{}: not a readable WAV", bad.display())),
            "{e}"
        );
        assert!(read_wav_samples(&bad).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
