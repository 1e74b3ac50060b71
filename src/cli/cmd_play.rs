//! `faplay play`: a window that plays a stream in real time, or live input with `--listen`,
//! optionally recording what it shows to a video: the player loop driven by the window.

use super::cmd_render::{LiveArgs, check_video};
use super::error::CliError;
use super::interrupt::interrupt_flag;
use super::load::{cull_hidden_backs, load_rig};
use super::parse_value;
use super::shared_args::{CullArgs, HeadArgs, StreamArgs, ViewArgs};
use clap::Args;
use faplay::fap;
use faplay::player::{
    self, FrameSink, FrameSource, LiveSource, PlayJob, Player, Schedule, SocketServer, VideoSink,
};
use faplay::rig::RigRequest;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};

#[derive(Debug, Args)]
pub struct PlayArgs {
    /// FAP stream to play (loops); none: the neutral face.
    #[arg(value_name = "STREAM.fap")]
    pub stream: Option<PathBuf>,
    #[command(flatten)]
    pub head: HeadArgs,
    #[command(flatten)]
    pub view: ViewArgs,
    #[command(flatten)]
    pub cull: CullArgs,
    /// Take FAP frames over TCP instead: PORT or HOST:PORT (host 127.0.0.1 unless given).
    #[arg(long, value_name = "ADDR", conflicts_with = "stream", value_parser = parse_value::address)]
    pub listen: Option<SocketAddr>,
    #[command(flatten)]
    pub live: LiveArgs,
    /// Record what the window shows to a video (through ffmpeg) while it plays.
    #[arg(long, value_name = "OUT.mp4")]
    pub video: Option<PathBuf>,
    /// Frames per second of wall-clock time recorded by --video (default: the stream's
    /// rate, else 25).
    #[arg(long, value_name = "N", requires = "video", value_parser = parse_value::fps)]
    pub fps: Option<f32>,
    /// Replace the --video file if it exists.
    #[arg(long, requires = "video")]
    pub force: bool,
    /// Close after presenting N frames (smoke tests).
    #[arg(long, value_name = "N", hide = true)]
    pub exit_after: Option<u32>,
    /// A WAV to play with the stream, clocked by the audio device: the face shows the time
    /// being heard. Without a device (servers, CI) a warning, and the monotonic clock.
    #[arg(long, value_name = "WAV", requires = "stream")]
    pub audio: Option<PathBuf>,
    /// Seconds the sound starts after the stream (negative: before; it is then cut).
    #[arg(long, value_name = "SECONDS", requires = "audio", allow_hyphen_values = true,
          default_value_t = 0.0, value_parser = parse_value::offset)]
    pub audio_offset: f64,
    /// Save the last presented frame as PNG when the window closes.
    #[arg(long, value_name = "OUT.png")]
    pub screenshot: Option<PathBuf>,
    #[command(flatten)]
    pub stream_args: StreamArgs,
}

pub fn run(args: PlayArgs, warn: &mut dyn FnMut(&str)) -> Result<(), CliError> {
    if let Some(p) = &args.screenshot {
        if p.exists() {
            return Err(CliError::Usage(format!(
                "--screenshot {}: the file exists",
                p.display()
            )));
        }
    }
    if let Some(v) = &args.video {
        check_video(v, args.force)?;
    }
    let mut rig = load_rig(&RigRequest {
        // A head without points can still be looked at (neutral, with a warning).
        neutral_without_points: true,
        ..args.head.rig_request()
    })?;
    cull_hidden_backs(&mut rig, &args.cull);
    let source = match (&args.stream, args.listen) {
        (Some(path), _) => {
            let s = fap::read_fap_file(path)?;
            rig.warnings.extend(s.warnings.iter().cloned());
            FrameSource::File(fap::Timeline::new_with(
                &s,
                args.stream_args.policy(),
                args.stream_args.mirror_lips,
                None,
                &rig.high_level(),
            ))
        }
        (None, Some(addr)) => {
            let live = args.live.config(addr)?;
            let server = SocketServer::bind_with(addr, live.options, live.token)?;
            eprintln!("listening on {}", server.local_addr());
            FrameSource::Live(
                LiveSource::new(
                    server,
                    args.stream_args.policy(),
                    args.stream_args.mirror_lips,
                )
                .with_high_level(rig.high_level()),
            )
        }
        (None, None) => FrameSource::Neutral,
    };
    rig.warnings.iter().for_each(|w| warn(w));
    let sound = match &args.audio {
        Some(wav) => open_sound(wav, args.audio_offset, source.duration(), warn)?,
        None => None,
    };
    let fps = args.fps.or(source.fps()).unwrap_or(25.0);
    let (width, height) = (args.view.size.width, args.view.size.height);
    let mut sinks: Vec<Box<dyn FrameSink>> = Vec::new();
    if let Some(v) = &args.video {
        sinks.push(Box::new(VideoSink::start(v, width, height, fps)?));
    }
    let camera = args.view.camera(&rig);
    let job = PlayJob {
        player: Player::new(source, Schedule::Wall { fps }),
        sinks,
        stop: interrupt_flag(),
        background: args.view.background,
        width,
        height,
        exit_after_frames: args.exit_after,
        screenshot: args.screenshot,
        sound,
        ..PlayJob::new(rig, FrameSource::Neutral, camera)
    };
    let stats = faplay::player::play_window_stats(job)?;
    if let Some(v) = &args.video {
        eprintln!(
            "recorded {} frames at {fps} fps → {}",
            stats.recorded,
            v.display()
        );
    }
    Ok(())
}

/// The sound of `wav` on the audio device, `offset` s after the stream starts, looping with
/// a stream of `stream_duration` s over the longer of the two; `None` with a warning when no
/// device can play it, so the face runs on the monotonic clock instead.
pub fn open_sound(
    wav: &Path,
    offset: f64,
    stream_duration: f64,
    warn: &mut dyn FnMut(&str),
) -> Result<Option<Box<dyn player::SoundClock>>, CliError> {
    let clip = player::read_wav_samples(wav)?;
    let period = stream_duration.max(offset + clip.duration());
    match player::SoundOut::open(&clip, offset, period) {
        Ok(out) => {
            eprintln!("sound: {} on {}", wav.display(), out.device);
            Ok(Some(Box::new(out)))
        }
        Err(e) => {
            warn(&format!(
                "{e}; {} is not played, and the face keeps the monotonic clock",
                wav.display()
            ));
            Ok(None)
        }
    }
}
