//! A sound laid on stream time for live playback: what the audio device's output callback
//! writes next, and which stream time the listener hears now. The window takes its clock from
//! here when a sound plays (`play --audio`), so picture follows sound, never the reverse.
//!
//! GPU- and device-free: `play_sound.rs` feeds it from cpal's callback; tests feed it by hand.

use std::time::{Duration, Instant};

/// A decoded WAV: interleaved samples in −1..=1.
#[derive(Debug, Clone, PartialEq)]
pub struct SoundClip {
    pub sample_rate: u32,
    pub channels: u16,
    /// #frames × channels, interleaved.
    pub samples: Vec<f32>,
}

impl SoundClip {
    pub fn duration(&self) -> f64 {
        let frames = self.samples.len() / self.channels.max(1) as usize;
        frames as f64 / self.sample_rate.max(1) as f64
    }
}

/// A clock taken from a sound being played: the window asks it which stream time is heard
/// and tells it when the user pauses or seeks. Implemented by the device output
/// (`SoundOut`, feature `audio`); the window needs nothing else of it.
pub trait SoundClock {
    /// The stream time (seconds, in the loop) heard at `now`.
    fn time(&self, now: Instant) -> f64;
    /// Loop length in seconds of stream time.
    fn period(&self) -> f64;
    fn set_playing(&self, playing: bool, now: Instant);
    /// Continues from stream time `t` (seconds).
    fn seek(&self, t: f64);
}

/// The last output callback: where it started writing and when that is heard.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Mark {
    /// Frames written since the last seek, at the start of the callback's buffer.
    written: u64,
    /// When the callback ran.
    at: Instant,
    /// From the callback to the buffer's first frame reaching the speaker (cpal's
    /// `playback − callback`).
    latency: Duration,
}

/// The sound resampled to the device and laid on stream time: device frame `k` is stream time
/// `k / rate`, looping every `period` seconds like the picture.
#[derive(Debug, Clone)]
pub struct SoundPlayhead {
    /// #frames × `channels` at `rate`, interleaved; stream time 0 is frame 0.
    frames: Vec<f32>,
    channels: usize,
    rate: u32,
    /// Loop length in device frames (≥ 1).
    period: u64,
    /// Stream frame (in `0..period`) of the last seek.
    seek_base: u64,
    /// Frames written since the last seek.
    written: u64,
    playing: bool,
    mark: Option<Mark>,
}

impl SoundPlayhead {
    /// `clip` starting `offset` seconds after stream time 0 (negative: its first −offset
    /// seconds are cut), resampled to `rate` and mapped to `channels`, looping every `period`
    /// seconds of stream time (0 or less: the sound's own end). Paused at stream time 0.
    pub fn new(
        clip: &SoundClip,
        offset: f64,
        period: f64,
        rate: u32,
        channels: usize,
    ) -> SoundPlayhead {
        let rate = rate.max(1);
        let channels = channels.max(1);
        let frames = lay_on_stream_time(clip, offset, rate, channels);
        let own_end = (frames.len() / channels) as u64;
        let period = if period.is_finite() && period > 0.0 {
            (period * rate as f64).round() as u64
        } else {
            own_end
        };
        SoundPlayhead {
            frames,
            channels,
            rate,
            period: period.max(1),
            seek_base: 0,
            written: 0,
            playing: false,
            mark: None,
        }
    }

    pub fn is_playing(&self) -> bool {
        self.playing
    }

    /// Loop length in seconds.
    pub fn period(&self) -> f64 {
        self.period as f64 / self.rate as f64
    }

    /// Fills one output buffer (#frames × channels, interleaved) at `now`, heard `latency`
    /// later: the next frames of the sound while playing, silence while paused.
    pub fn fill(&mut self, out: &mut [f32], now: Instant, latency: Duration) {
        if !self.playing {
            out.fill(0.0);
            return;
        }
        self.mark = Some(Mark {
            written: self.written,
            at: now,
            latency,
        });
        for frame in out.chunks_mut(self.channels) {
            let k = ((self.seek_base + self.written) % self.period) as usize;
            let src = self.frames.get(k * self.channels..(k + 1) * self.channels);
            match src {
                Some(s) => frame.copy_from_slice(&s[..frame.len()]),
                None => frame.fill(0.0), // past the sound, before the loop ends
            }
            self.written += 1;
        }
    }

    /// The stream time (seconds, in `0..period`) heard at `now`: the frames the device has
    /// taken, less its latency, plus the time since its last callback; never past what was
    /// written, so a stalled device stops the clock rather than letting the picture run ahead.
    pub fn time(&self, now: Instant) -> f64 {
        let rate = self.rate as f64;
        let absolute = match (self.playing, self.mark) {
            (true, Some(m)) => {
                let since = now.saturating_duration_since(m.at).as_secs_f64();
                let heard = m.written as f64 / rate + since - m.latency.as_secs_f64();
                heard.clamp(0.0, self.written as f64 / rate)
            }
            // Paused, or no callback yet: exactly where it will start.
            _ => 0.0,
        };
        let t = self.seek_base as f64 / rate + absolute;
        t % (self.period as f64 / rate)
    }

    /// Plays or pauses at `now`, holding the time heard then.
    pub fn set_playing(&mut self, playing: bool, now: Instant) {
        if playing == self.playing {
            return;
        }
        let t = self.time(now);
        self.seek(t);
        self.playing = playing;
    }

    /// Continues from stream time `t` (seconds, wrapped into the loop).
    pub fn seek(&mut self, t: f64) {
        let k = (t.max(0.0) * self.rate as f64).round() as u64;
        self.seek_base = k % self.period;
        self.written = 0;
        self.mark = None;
    }
}

/// `clip` on the device's stream-time grid: frame `k` at `k / rate` s holds the sound at
/// `k / rate − offset`, linearly interpolated; mono spreads to every channel, more channels
/// than the device has fold into the first ones, fewer repeat the last.
fn lay_on_stream_time(clip: &SoundClip, offset: f64, rate: u32, channels: usize) -> Vec<f32> {
    let src_channels = clip.channels.max(1) as usize;
    let src_frames = clip.samples.len() / src_channels;
    let src_rate = clip.sample_rate.max(1) as f64;
    let end = offset + src_frames as f64 / src_rate;
    let n = (end.max(0.0) * rate as f64).ceil() as usize;
    let sample =
        |frame: usize, c: usize| clip.samples[frame * src_channels + c.min(src_channels - 1)];
    let mut out = vec![0.0f32; n * channels];
    for k in 0..n {
        let s = (k as f64 / rate as f64 - offset) * src_rate;
        if s < 0.0 || src_frames == 0 {
            continue;
        }
        let i = s.floor() as usize;
        if i >= src_frames {
            continue;
        }
        let (j, w) = ((i + 1).min(src_frames - 1), (s - i as f64) as f32);
        for c in 0..channels {
            let source_channel = if src_channels == 1 { 0 } else { c };
            out[k * channels + c] =
                sample(i, source_channel) * (1.0 - w) + sample(j, source_channel) * w;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp(rate: u32, frames: usize) -> SoundClip {
        SoundClip {
            sample_rate: rate,
            channels: 1,
            samples: (0..frames).map(|k| k as f32 / frames as f32).collect(),
        }
    }

    #[test]
    fn an_offset_sound_starts_later_on_stream_time_and_a_negative_one_is_cut() {
        let clip = ramp(100, 100); // 1 s
        let later = lay_on_stream_time(&clip, 0.5, 100, 1);
        assert_eq!(later.len(), 150);
        assert!(later[..50].iter().all(|&s| s == 0.0));
        assert!((later[60] - 0.1).abs() < 1e-6, "{}", later[60]);
        let cut = lay_on_stream_time(&clip, -0.25, 100, 1);
        assert_eq!(cut.len(), 75);
        assert!((cut[0] - 0.25).abs() < 1e-6);
    }

    #[test]
    fn resampling_interpolates_and_mono_spreads_to_every_channel() {
        let clip = ramp(100, 100);
        let out = lay_on_stream_time(&clip, 0.0, 200, 2);
        assert_eq!(out.len(), 400);
        // Device frame 3 = 15 ms = source frame 1.5.
        assert!(
            (out[6] - 0.015).abs() < 1e-6 && out[6] == out[7],
            "{:?}",
            &out[6..8]
        );
    }

    #[test]
    fn the_heard_time_is_the_frames_taken_less_the_latency_plus_the_time_since() {
        let clip = ramp(1000, 1000);
        let mut p = SoundPlayhead::new(&clip, 0.0, 0.0, 1000, 1);
        let t0 = Instant::now();
        assert_eq!(p.time(t0), 0.0);
        p.set_playing(true, t0);
        let mut buf = vec![0.0; 100];
        let latency = Duration::from_millis(40);
        p.fill(&mut buf, t0, latency);
        assert!((buf[10] - 0.01).abs() < 1e-6);
        p.fill(&mut buf, t0 + Duration::from_millis(100), latency);
        // Heard at +120 ms: frame 100 (0.1 s) reaches the speaker at +140 ms, so 0.08 s.
        let t = p.time(t0 + Duration::from_millis(120));
        assert!((t - 0.08).abs() < 1e-9, "{t}");
        // A stalled device: never past the 200 frames written.
        assert!((p.time(t0 + Duration::from_secs(5)) - 0.2).abs() < 1e-9);
    }

    #[test]
    fn pausing_holds_the_heard_time_and_playing_resumes_from_it() {
        let clip = ramp(1000, 1000);
        let mut p = SoundPlayhead::new(&clip, 0.0, 0.0, 1000, 1);
        let t0 = Instant::now();
        p.set_playing(true, t0);
        let mut buf = vec![0.0; 300];
        p.fill(&mut buf, t0, Duration::ZERO);
        p.set_playing(false, t0 + Duration::from_millis(200));
        assert!((p.time(t0 + Duration::from_secs(9)) - 0.2).abs() < 1e-9);
        p.fill(&mut buf, t0, Duration::ZERO);
        assert!(buf.iter().all(|&s| s == 0.0), "paused writes silence");
        p.set_playing(true, t0 + Duration::from_secs(9));
        p.fill(&mut buf, t0 + Duration::from_secs(9), Duration::ZERO);
        assert!((buf[0] - 0.2).abs() < 1e-6, "{}", buf[0]);
    }

    #[test]
    fn the_sound_loops_with_the_stream_and_pads_silence_before_the_loop_ends() {
        let clip = ramp(1000, 100); // 0.1 s of sound in a 0.2 s loop
        let mut p = SoundPlayhead::new(&clip, 0.0, 0.2, 1000, 1);
        let t0 = Instant::now();
        p.set_playing(true, t0);
        let mut buf = vec![0.0; 250];
        p.fill(&mut buf, t0, Duration::ZERO);
        assert!(
            buf[150] == 0.0 && (buf[210] - 0.1).abs() < 1e-6,
            "{}",
            buf[210]
        );
        let t = p.time(t0 + Duration::from_millis(230));
        assert!((t - 0.03).abs() < 1e-9, "{t}");
        p.seek(0.19);
        p.fill(&mut buf[..20], t0, Duration::ZERO);
        assert!(buf[..10].iter().all(|&s| s == 0.0) && buf[10] == 0.0 && buf[11] > 0.0);
    }
}
