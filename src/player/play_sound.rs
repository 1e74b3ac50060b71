//! Sound out of the default audio device (cpal: ALSA on Linux), fed from a [`SoundPlayhead`]
//! that also tells the window which stream time is being heard.

use super::sound_playhead::{SoundClip, SoundClock, SoundPlayhead};
use cpal::traits::{DeviceTrait, HostTrait, StreamTrait};
use cpal::{FromSample, OutputCallbackInfo, SampleFormat, SizedSample, StreamConfig};
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// No sound could be played (there may be no device at all: servers, CI).
#[derive(Debug, thiserror::Error)]
#[error("no audio device to play the sound on: {0}")]
pub struct SoundError(pub String);

impl crate::exit::ExitCode for SoundError {
    fn exit_code(&self) -> i32 {
        crate::exit::OUTPUT
    }
}

/// A sound playing (or paused) on the default output device. Dropping it stops the sound.
pub struct SoundOut {
    playhead: Arc<Mutex<SoundPlayhead>>,
    /// Kept alive: the device plays while it exists.
    stream: cpal::Stream,
    /// What plays it, for the user ("default (44100 Hz, 2 channels)").
    pub device: String,
}

impl SoundOut {
    /// `clip` on the default device, `offset` s after stream time 0, looping every `period`
    /// s with the picture (see [`SoundPlayhead::new`]); paused until `set_playing`.
    pub fn open(clip: &SoundClip, offset: f64, period: f64) -> Result<SoundOut, SoundError> {
        let host = cpal::default_host();
        let device = host
            .default_output_device()
            .ok_or_else(|| SoundError("the audio host has no output device".into()))?;
        let supported = device
            .default_output_config()
            .map_err(|e| SoundError(e.to_string()))?;
        let format = supported.sample_format();
        let config: StreamConfig = supported.into();
        let playhead = Arc::new(Mutex::new(SoundPlayhead::new(
            clip,
            offset,
            period,
            config.sample_rate,
            config.channels as usize,
        )));
        let stream = match format {
            SampleFormat::F32 => build::<f32>(&device, &config, &playhead),
            SampleFormat::I16 => build::<i16>(&device, &config, &playhead),
            SampleFormat::I32 => build::<i32>(&device, &config, &playhead),
            SampleFormat::U16 => build::<u16>(&device, &config, &playhead),
            SampleFormat::U8 => build::<u8>(&device, &config, &playhead),
            other => return Err(SoundError(format!("unsupported sample format {other}"))),
        }?;
        stream.play().map_err(|e| SoundError(e.to_string()))?;
        let name = device
            .description()
            .map(|d| d.to_string())
            .unwrap_or_else(|_| "the default device".into());
        Ok(SoundOut {
            playhead,
            stream,
            device: format!(
                "{name} ({} Hz, {} channels)",
                config.sample_rate, config.channels
            ),
        })
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, SoundPlayhead> {
        // A panic in the callback cannot leave the playhead half-written (fill writes a
        // buffer it owns), so a poisoned lock still holds a usable playhead.
        self.playhead.lock().unwrap_or_else(|p| p.into_inner())
    }
}

impl SoundClock for SoundOut {
    fn time(&self, now: Instant) -> f64 {
        self.lock().time(now)
    }

    fn period(&self) -> f64 {
        self.lock().period()
    }

    fn set_playing(&self, playing: bool, now: Instant) {
        self.lock().set_playing(playing, now);
        // The playhead writes silence while paused; pausing the device too saves its work
        // where the backend can (a failure only costs that).
        let _ = if playing {
            self.stream.play()
        } else {
            self.stream.pause()
        };
    }

    fn seek(&self, t: f64) {
        self.lock().seek(t);
    }
}

fn build<T>(
    device: &cpal::Device,
    config: &StreamConfig,
    playhead: &Arc<Mutex<SoundPlayhead>>,
) -> Result<cpal::Stream, SoundError>
where
    T: SizedSample + FromSample<f32>,
{
    let playhead = playhead.clone();
    let mut scratch: Vec<f32> = Vec::new();
    device
        .build_output_stream::<T, _, _>(
            config.clone(),
            move |out: &mut [T], info: &OutputCallbackInfo| {
                let stamp = info.timestamp();
                let latency = stamp.playback.saturating_duration_since(stamp.callback);
                scratch.resize(out.len(), 0.0);
                playhead.lock().unwrap_or_else(|p| p.into_inner()).fill(
                    &mut scratch,
                    Instant::now(),
                    latency,
                );
                for (o, s) in out.iter_mut().zip(&scratch) {
                    *o = T::from_sample(*s);
                }
            },
            // NOTE: an underrun or a device change only glitches the sound; the playhead's
            // clock stops with the device, so the picture waits rather than drifting.
            |e| eprintln!("warning: audio: {e}"),
            None,
        )
        .map_err(|e| SoundError(e.to_string()))
}
