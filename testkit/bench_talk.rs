//! `faplay bench talk`: seconds of speech turned into a 512² video with sound per second of
//! wall time, festival included, on the bundled head.

use super::BenchError;
use faplay::fap::{HighLevel, MaskedPolicy, Timeline};
use faplay::gpu::{Camera, Gpu};
use faplay::player::{self, RenderSettings};
use faplay::speech::{self, Coarticulation};
use std::fmt;
use std::time::{Duration, Instant};

/// A sentence of a few seconds with every viseme class in it.
pub const TALK_TEXT: &str = "The quick brown fox jumps over the lazy dog, while five \
     children sing about a shiny red bicycle.";

#[derive(Debug, Clone)]
pub struct TalkBench {
    pub size: (u32, u32),
    pub frames: usize,
    /// Seconds of speech festival made.
    pub speech: f64,
    pub tts: Duration,
    /// Visemes, coarticulation, rendering, encoding and muxing.
    pub video: Duration,
    /// Of `video`: loading the head (Song's tables built from its FDP).
    pub load: Duration,
    /// Of `video`: from the head loaded to the first frame in ffmpeg's pipe (the renderer
    /// built, shaders compiled, ffmpeg started).
    pub first_frame: Duration,
    /// Of `video`: after the last frame is in the pipe, until the muxed file is in place
    /// (x264's look-ahead drained, the sound encoded, the file renamed).
    pub tail: Duration,
}

impl TalkBench {
    /// Seconds of speech per second of wall time (> 1: faster than real time).
    pub fn speed(&self) -> f64 {
        self.speech / (self.tts + self.video).as_secs_f64()
    }
}

impl fmt::Display for TalkBench {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "talking head (faplay say → video with sound, {}×{} MSAA 4×, 25 fps, {} frames):",
            self.size.0, self.size.1, self.frames
        )?;
        writeln!(
            f,
            "  speech {:.2} s; festival {:.2} s, visemes + render + encode + mux {:.2} s",
            self.speech,
            self.tts.as_secs_f64(),
            self.video.as_secs_f64()
        )?;
        let frames = self
            .video
            .saturating_sub(self.load + self.first_frame + self.tail);
        writeln!(
            f,
            "    of it: head {:.2} s, to the first frame {:.2} s, the other {} frames {:.2} s ({:.1} ms each), encoder tail {:.2} s",
            self.load.as_secs_f64(),
            self.first_frame.as_secs_f64(),
            self.frames.saturating_sub(1),
            frames.as_secs_f64(),
            1e3 * frames.as_secs_f64() / self.frames.saturating_sub(1).max(1) as f64,
            self.tail.as_secs_f64()
        )?;
        let verdict = if self.speed() > 1.0 { "PASS" } else { "FAIL" };
        writeln!(
            f,
            "  {:.2} s of speech per second of wall time (goal: faster than real time): {verdict}",
            self.speed()
        )
    }
}

pub fn bench_talk(gpu: &Gpu, size: (u32, u32)) -> Result<TalkBench, BenchError> {
    let dir = std::env::temp_dir().join(format!("faplay-bench-talk-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).map_err(|e| BenchError::Options(e.to_string()))?;
    let start = Instant::now();
    let spoken = speech::say_with_festival(TALK_TEXT, None, &dir)
        .map_err(|e| BenchError::Options(e.to_string()))?;
    let tts = start.elapsed();
    let start = Instant::now();
    let rig = faplay::rig::song(Default::default())?;
    let load = start.elapsed();
    let (segments, _) = spoken.timing.visemes();
    let options = Coarticulation::default();
    let stream = speech::fap_stream_from_visemes(
        &segments,
        &options,
        HighLevel::faplay(),
        None,
        false,
        "bench",
    );
    let timeline = Timeline::new(&stream, MaskedPolicy::Hold, false, None);
    let length = player::read_wav_info(&spoken.wav)
        .map_err(|e| BenchError::Options(e.to_string()))?
        .duration;
    let sound = player::Sound {
        path: spoken.wav.clone(),
        offset: 0.0,
        duration: length,
    };
    let settings = RenderSettings {
        width: size.0,
        height: size.1,
        camera: Camera::framing(&rig.head, Some(&rig.feature_points)),
        background: [0.19, 0.2, 0.23],
    };
    // Frame times as the player reports them: the first and the last pushed into the sink.
    let pushed = std::cell::Cell::new((None::<Instant>, None::<Instant>));
    let progress = |_: faplay::progress::Progress| {
        let now = Instant::now();
        pushed.set((pushed.get().0.or(Some(now)), Some(now)));
    };
    let frames = player::render_video(
        gpu,
        &rig.head,
        &rig.fat,
        rig.culling(),
        settings,
        timeline,
        options.fps,
        &dir.join("talk.mp4"),
        Some(&sound),
        &progress,
    )?;
    let end = Instant::now();
    let video = end - start;
    let (first, last) = pushed.get();
    let first = first.unwrap_or(end);
    let last = last.unwrap_or(end);
    let _ = std::fs::remove_dir_all(&dir);
    Ok(TalkBench {
        size,
        frames,
        speech: length,
        tts,
        video,
        load,
        first_frame: first.saturating_duration_since(start + load),
        tail: end - last,
    })
}
