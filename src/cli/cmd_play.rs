//! `faplay play`: a window that plays a stream in real time, or live input with `--listen`,
//! optionally recording what it shows to a video: the player loop driven by the window.

use super::cmd_render::{LiveArgs, check_video};
use super::error::CliError;
use super::interrupt::interrupt_flag;
use super::load::load_rig;
use super::parse_value;
use super::shared_args::{HeadArgs, StreamArgs, ViewArgs};
use clap::Args;
use faplay::fap;
use faplay::player::{
    FrameSink, FrameSource, LiveSource, PlayJob, Player, Schedule, SocketServer, VideoSink,
};
use faplay::rig::RigRequest;
use std::net::SocketAddr;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct PlayArgs {
    /// FAP stream to play (loops); none: the neutral face.
    #[arg(value_name = "STREAM.fap")]
    pub stream: Option<PathBuf>,
    #[command(flatten)]
    pub head: HeadArgs,
    #[command(flatten)]
    pub view: ViewArgs,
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
    let source = match (&args.stream, args.listen) {
        (Some(path), _) => {
            let s = fap::read_fap_file(path)?;
            rig.warnings.extend(s.warnings.iter().cloned());
            FrameSource::File(fap::Timeline::new(
                &s,
                args.stream_args.policy(),
                args.stream_args.mirror_lips,
                None,
            ))
        }
        (None, Some(addr)) => {
            let live = args.live.config(addr)?;
            let server = SocketServer::bind_with(addr, live.options, live.token)?;
            eprintln!("listening on {}", server.local_addr());
            FrameSource::Live(LiveSource::new(
                server,
                args.stream_args.policy(),
                args.stream_args.mirror_lips,
            ))
        }
        (None, None) => FrameSource::Neutral,
    };
    rig.warnings.iter().for_each(|w| warn(w));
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
