//! `faplay render`: offscreen frames of a stream (PNG folder and/or video), or of live input
//! with `--listen`. Both are the player loop: a source on a schedule into sinks.

use super::error::CliError;
use super::interrupt::interrupt_flag;
use super::load::{cull_backs_for_view, cull_hidden_backs, load_rig};
use super::parse_value;
use super::progress_bar::ProgressBar;
use super::shared_args::{CullArgs, HeadArgs, StreamArgs, ViewArgs};
use clap::Args;
use faplay::fap;
use faplay::gpu::Gpu;
use faplay::player::{
    self, AudioTrack, AuthToken, FrameSink, FrameSource, LiveSource, OffscreenRenderer, Player,
    PngSink, RenderSettings, Schedule, ServerOptions, SocketServer, VideoSink,
};
use faplay::rig::{Rig, RigRequest};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::time::Duration;

#[derive(Debug, Args)]
pub struct RenderArgs {
    /// FAP stream to render; none: one neutral frame.
    #[arg(value_name = "STREAM.fap", conflicts_with = "animation")]
    pub stream: Option<PathBuf>,
    /// More streams, rendered in one process with the same head and view: each into its own
    /// folder `DIR/<stream name>/` (a batch; see `--jobs`).
    #[arg(value_name = "MORE.fap", requires = "output",
          conflicts_with_all = ["animation", "video", "listen", "audio"])]
    pub more: Vec<PathBuf>,
    /// A batch's streams rendered at once (default: the machine's cores).
    #[arg(long, value_name = "N", requires = "more", value_parser = parse_value::count)]
    pub jobs: Option<usize>,
    /// Render an animation the glTF head carries (its FAP-named morph weights), by name.
    #[arg(long, value_name = "NAME", requires = "head")]
    pub animation: Option<String>,
    #[command(flatten)]
    pub head: HeadArgs,
    /// Folder for 000000.png, 000001.png, ...
    #[arg(short, long, value_name = "DIR")]
    pub output: Option<PathBuf>,
    /// Also (or only) write a video through ffmpeg.
    #[arg(long, value_name = "OUT.mp4")]
    pub video: Option<PathBuf>,
    #[command(flatten)]
    pub audio: AudioArgs,
    #[command(flatten)]
    pub view: ViewArgs,
    #[command(flatten)]
    pub cull: CullArgs,
    /// Output frame rate; frame k shows stream time k / fps (default: the stream's rate).
    /// With --listen: one image every 1/fps s of wall-clock time from the first frame.
    #[arg(long, value_name = "N", value_parser = parse_value::fps)]
    pub fps: Option<f32>,
    /// Stop after N images.
    #[arg(long, value_name = "N", value_parser = parse_value::count)]
    pub frames: Option<usize>,
    /// Begin at the stream's N-th frame (0-based).
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub start: usize,
    /// Write into a folder that already holds frames (or replace the video).
    #[arg(long)]
    pub force: bool,
    /// Record FAP frames received over TCP instead of a file: PORT or HOST:PORT
    /// (host 127.0.0.1 unless given). One image per frame received, or at --fps
    /// (with --video: at --fps, default 25).
    #[arg(long, value_name = "ADDR", value_parser = parse_value::address,
          conflicts_with_all = ["stream", "start"])]
    pub listen: Option<SocketAddr>,
    /// With --listen: stop after this many seconds with no client connected.
    #[arg(long, value_name = "SECONDS", requires = "listen", value_parser = parse_value::seconds)]
    pub idle: Option<Duration>,
    #[command(flatten)]
    pub live: LiveArgs,
    #[command(flatten)]
    pub stream_args: StreamArgs,
}

/// A sound to mux into `--video`.
#[derive(Debug, Args, Clone)]
pub struct AudioArgs {
    /// A WAV to put beside the video (needs --video).
    #[arg(long, value_name = "WAV", requires = "video")]
    pub audio: Option<PathBuf>,
    /// Seconds the sound starts after the first frame (negative: before; it is then cut).
    #[arg(long, value_name = "SECONDS", requires = "audio", allow_hyphen_values = true,
          default_value_t = 0.0, value_parser = parse_value::offset)]
    pub audio_offset: f64,
    /// What sets the video's length: the stream (the sound is cut or padded with silence), or
    /// the sound (the face holds its last frame, or the stream is cut).
    #[arg(long, value_enum, default_value_t = Length::Stream, requires = "audio")]
    pub length: Length,
}

#[derive(Debug, Clone, Copy, clap::ValueEnum, PartialEq, Eq)]
pub enum Length {
    Stream,
    Audio,
}

/// Options of live input (`--listen`).
#[derive(Debug, Args, Clone)]
pub struct LiveArgs {
    /// With --listen: close a client that has not completed a line or a .fap frame for this
    /// many seconds (default 10; 0: never), so silent connections cannot hold every slot.
    #[arg(long, value_name = "SECONDS", requires = "listen", value_parser = parse_value::seconds)]
    pub client_timeout: Option<Duration>,
    /// With --listen: a client's first line must carry the token on FILE's first line
    /// (`{"auth": "TOKEN"}` or `# auth TOKEN`). Default: $FAPLAY_TOKEN if set, else none.
    #[arg(long, value_name = "FILE", requires = "listen")]
    pub token_file: Option<PathBuf>,
    /// With --listen: accept clients without a token on an address other machines can reach.
    #[arg(long, requires = "listen")]
    pub insecure: bool,
}

/// What `--listen` serves with, checked.
pub struct LiveConfig {
    pub options: ServerOptions,
    pub token: Option<AuthToken>,
}

impl LiveArgs {
    /// The server's options and token for listening on `addr`: the token read, and a
    /// non-loopback `addr` refused without one (unless `--insecure`).
    pub fn config(&self, addr: SocketAddr) -> Result<LiveConfig, CliError> {
        let mut options = ServerOptions::default();
        if let Some(t) = self.client_timeout {
            options.idle_timeout = t;
        }
        let token = AuthToken::from_file_or_env(self.token_file.as_deref())?;
        player::check_listen(addr, token.as_ref(), self.insecure)?;
        Ok(LiveConfig { options, token })
    }
}

/// A validated `render`: the rig, the player and where its frames go.
struct RenderConfig {
    rig: Rig,
    source: Source,
    schedule: Schedule,
    max_frames: Option<usize>,
    idle: Option<Duration>,
    settings: RenderSettings,
    frames_dir: Option<PathBuf>,
    video: Option<(PathBuf, f32)>,
    audio: Option<AudioTrack>,
    /// Images per second of the output (stream time for files, wall clock for live input).
    rate: f32,
}

enum Source {
    Still,
    File(fap::Timeline),
    Listen {
        addr: SocketAddr,
        live: LiveConfig,
        policy: fap::MaskedPolicy,
        mirror_lips: bool,
    },
}

pub fn run(args: RenderArgs, warn: &mut dyn FnMut(&str)) -> Result<(), CliError> {
    if !args.more.is_empty() {
        return run_batch(args, warn);
    }
    let config = configure(args)?;
    config.rig.warnings.iter().for_each(|w| warn(w));
    let gpu = Gpu::headless()?;
    let rig = &config.rig;
    let mut renderer =
        OffscreenRenderer::culling(&gpu, &rig.head, &rig.fat, rig.culling(), config.settings)?;
    // Sinks are made only after the GPU and the head are ready, so nothing is created for a
    // run that cannot draw.
    let mut sinks: Vec<Box<dyn FrameSink>> = Vec::new();
    if let Some(dir) = &config.frames_dir {
        sinks.push(Box::new(PngSink::create(dir, PngSink::default_workers())?));
    }
    if let Some((path, fps)) = &config.video {
        let s = &config.settings;
        sinks.push(Box::new(VideoSink::start_with_audio(
            path,
            s.width,
            s.height,
            *fps,
            config.audio.as_ref(),
        )?));
    }
    let live = matches!(config.source, Source::Listen { .. });
    let source = match config.source {
        Source::Still => FrameSource::Neutral,
        Source::File(timeline) => FrameSource::File(timeline),
        Source::Listen {
            addr,
            live,
            policy,
            mirror_lips,
        } => {
            let server = SocketServer::bind_with(addr, live.options, live.token)?;
            eprintln!(
                "listening on {} (Ctrl-C to stop); recording to {}",
                server.local_addr(),
                destinations(&config.frames_dir, &config.video)
            );
            FrameSource::Live(
                LiveSource::new(server, policy, mirror_lips)
                    .with_high_level(config.rig.high_level()),
            )
        }
    };
    let mut player = Player::new(source, config.schedule);
    player.max_frames = config.max_frames;
    player.idle = config.idle;
    let stop = interrupt_flag();
    let bar = ProgressBar::new("render");
    let report =
        player::run_player_with(&mut player, &mut renderer.in_flight(), sinks, &stop, &|p| {
            if !live {
                bar.update(p)
            }
        });
    bar.finish();
    let report = report?;
    let to = destinations(&config.frames_dir, &config.video);
    if live {
        eprintln!(
            "recorded {} frames ({} received from {} clients) → {to}; stopped by {}",
            report.frames, report.received, report.clients, report.stopped_by
        );
    } else {
        eprintln!(
            "rendered {} frames at {} fps, {}x{}, on {} → {to}",
            report.frames,
            config.rate,
            config.settings.width,
            config.settings.height,
            gpu.adapter_name(),
        );
    }
    Ok(())
}

/// Several streams, one head: `player::render_batch` into `DIR/<stream name>/`.
fn run_batch(args: RenderArgs, warn: &mut dyn FnMut(&str)) -> Result<(), CliError> {
    let out = args.output.clone().unwrap_or_default();
    let streams: Vec<PathBuf> = args.stream.iter().chain(&args.more).cloned().collect();
    let mut rig = load_rig(&RigRequest {
        neutral_without_points: true,
        ..args.head.rig_request()
    })?;
    cull_hidden_backs(&mut rig, &args.cull);
    let settings = args.view.settings(&rig);
    let mut jobs = Vec::new();
    let mut names = std::collections::HashSet::new();
    for path in &streams {
        let name = path
            .file_stem()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        if !names.insert(name.clone()) {
            return Err(CliError::Usage(format!(
                "{}: another stream is also named {name:?}; each goes to {}/<name>/",
                path.display(),
                out.display()
            )));
        }
        let s = fap::read_fap_file(path)?;
        check_start(args.start, path, &s)?;
        rig.warnings.extend(
            s.warnings
                .iter()
                .map(|w| format!("{}: {w}", path.display())),
        );
        let dir = out.join(&name);
        check_frames_dir(&dir, args.force)?;
        let timeline = fap::Timeline::new_with(
            &s,
            args.stream_args.policy(),
            args.stream_args.mirror_lips,
            None,
            &rig.high_level(),
        );
        let times = player::frame_schedule(&timeline, args.fps, args.start, args.frames);
        jobs.push(player::BatchJob {
            timeline,
            times,
            dir,
        });
    }
    let drawn: Vec<Vec<fap::FapValues>> = jobs
        .iter()
        .map(|j| values_drawn(&j.timeline, &j.times))
        .collect();
    let drawn: Vec<&[fap::FapValues]> = drawn.iter().map(|v| &v[..]).collect();
    cull_backs_for_view(&mut rig, &args.cull, &settings.camera, &drawn);
    rig.warnings.iter().for_each(|w| warn(w));
    let gpu = Gpu::headless()?;
    let parallel = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let bar = ProgressBar::new("render");
    let report = player::render_batch(
        &gpu,
        &rig.head,
        &rig.fat,
        rig.culling(),
        settings,
        jobs,
        parallel,
        &interrupt_flag(),
        &|p| bar.update(p),
    );
    bar.finish();
    let report = report?;
    eprintln!(
        "rendered {} frames of {} streams, {}x{}, {} at once, on {} → {}/: {:.1} frames/s",
        report.frames.iter().sum::<usize>(),
        streams.len(),
        settings.width,
        settings.height,
        parallel.min(streams.len()),
        gpu.adapter_name(),
        out.display(),
        report.frames_per_second()
    );
    Ok(())
}

/// The values each frame at `times` is drawn with (between the stream's frames when
/// resampled), so that every head turn drawn is among the eyes culling is tested from. Live
/// input's turns are unknown: it keeps the view-independent answer.
fn values_drawn(timeline: &fap::Timeline, times: &[f64]) -> Vec<fap::FapValues> {
    times.iter().map(|&t| timeline.sample(t)).collect()
}

fn destinations(frames_dir: &Option<PathBuf>, video: &Option<(PathBuf, f32)>) -> String {
    frames_dir
        .iter()
        .map(|d| format!("{}/", d.display()))
        .chain(video.iter().map(|(v, _)| v.display().to_string()))
        .collect::<Vec<_>>()
        .join(" and ")
}

fn configure(args: RenderArgs) -> Result<RenderConfig, CliError> {
    if args.listen.is_some() && args.audio.audio.is_some() {
        return Err(CliError::Usage(
            "--audio lays a sound beside a stream's video; live input has no length".into(),
        ));
    }
    if args.output.is_none() && args.video.is_none() {
        return Err(CliError::Usage(
            "render needs -o DIR (PNG frames) and/or --video OUT.mp4".into(),
        ));
    }
    if let Some(dir) = &args.output {
        check_frames_dir(dir, args.force)?;
    }
    if let Some(v) = &args.video {
        check_video(v, args.force)?;
    }
    let rig = load_rig(&RigRequest {
        // A head without points can still be looked at (neutral, with a warning).
        neutral_without_points: true,
        ..args.head.rig_request()
    })?;
    let settings = args.view.settings(&rig);
    let mut rig = rig;
    cull_hidden_backs(&mut rig, &args.cull);
    let animation = match (&args.animation, &args.head.head) {
        (Some(name), Some(path)) => {
            let loaded = faplay::head::load_head_in(path, args.head.assets.assets_root.as_deref())?;
            let found = loaded.animations.iter().find(|a| &a.name == name).cloned();
            match found {
                Some(a) => Some(a.stream),
                None => {
                    let names: Vec<&str> =
                        loaded.animations.iter().map(|a| a.name.as_str()).collect();
                    return Err(CliError::Usage(format!(
                        "--animation {name:?}: {} has {}",
                        path.display(),
                        if names.is_empty() {
                            "no FAP animation".to_string()
                        } else {
                            format!("animations {}", names.join(", "))
                        }
                    )));
                }
            }
        }
        _ => None,
    };
    // The WAV is read once, before any work: it must be a WAV, and may set the length.
    let sound_duration = match &args.audio.audio {
        Some(path) => Some(player::read_wav_info(path)?.duration),
        None => None,
    };
    let (source, schedule, video_fps) = match (&args.listen, &args.stream) {
        (Some(addr), _) => {
            let addr = *addr;
            // A video needs a constant rate: live input is then taken on the wall clock.
            let schedule = match (args.fps, &args.video) {
                (Some(fps), _) => Schedule::Wall { fps },
                (None, Some(_)) => Schedule::Wall { fps: 25.0 },
                (None, None) => Schedule::EveryInput,
            };
            let fps = match schedule {
                Schedule::Wall { fps } => fps,
                _ => 25.0,
            };
            let source = Source::Listen {
                addr,
                live: args.live.config(addr)?,
                policy: args.stream_args.policy(),
                mirror_lips: args.stream_args.mirror_lips,
            };
            (source, schedule, fps)
        }
        (None, Some(_)) | (None, None) if animation.is_some() || args.stream.is_some() => {
            let (s, path) = match (&animation, &args.stream) {
                (Some(a), _) => (
                    a.clone(),
                    PathBuf::from(args.animation.clone().unwrap_or_default()),
                ),
                (None, Some(p)) => (fap::read_fap_file(p)?, p.clone()),
                (None, None) => unreachable!("guarded"),
            };
            let path = &path;
            check_start(args.start, path, &s)?;
            rig.warnings.extend(s.warnings.iter().cloned());
            let tl = fap::Timeline::new_with(
                &s,
                args.stream_args.policy(),
                args.stream_args.mirror_lips,
                None,
                &rig.high_level(),
            );
            let mut times = player::frame_schedule(&tl, args.fps, args.start, args.frames);
            let fps = args.fps.unwrap_or(tl.fps());
            if let (Some(d), Length::Audio) = (sound_duration, args.audio.length) {
                times = player::follow_sound(times, fps, d + args.audio.audio_offset);
            }
            // One camera draws every frame: cull what it never sees too.
            let drawn = values_drawn(&tl, &times);
            cull_backs_for_view(&mut rig, &args.cull, &settings.camera, &[&drawn]);
            (Source::File(tl), Schedule::Fixed(times), fps)
        }
        (None, _) => {
            let neutral = [[0.0; faplay::mpeg4::NUM_CHANNELS]];
            cull_backs_for_view(&mut rig, &args.cull, &settings.camera, &[&neutral]);
            (
                Source::Still,
                Schedule::Fixed(vec![0.0]),
                args.fps.unwrap_or(25.0),
            )
        }
    };
    let frames = match &schedule {
        Schedule::Fixed(t) => t.len(),
        _ => 0,
    };
    let audio = args
        .audio
        .audio
        .as_deref()
        .map(|path| AudioTrack::beside(path, args.audio.audio_offset, frames, video_fps));
    Ok(RenderConfig {
        rig,
        source,
        schedule,
        audio,
        max_frames: args.frames,
        idle: args.idle,
        settings,
        frames_dir: args.output,
        video: args.video.map(|v| (v, video_fps)),
        rate: video_fps,
    })
}

/// `--start` must name one of the stream's frames.
fn check_start(start: usize, path: &Path, s: &fap::FapStream) -> Result<(), CliError> {
    if start >= s.frames.len().max(1) {
        return Err(CliError::Usage(format!(
            "--start {start}: {} has {} frames (0-based)",
            path.display(),
            s.frames.len()
        )));
    }
    Ok(())
}

/// A frames folder must be a folder, and hold no frames unless `--force`.
pub fn check_frames_dir(dir: &Path, force: bool) -> Result<(), CliError> {
    if dir.exists() && !dir.is_dir() {
        return Err(CliError::Usage(format!(
            "-o {}: not a folder",
            dir.display()
        )));
    }
    let n = player::existing_frames(dir);
    if n > 0 && !force {
        return Err(CliError::Usage(format!(
            "-o {}: the folder already holds {n} frames; pass --force to overwrite them",
            dir.display()
        )));
    }
    Ok(())
}

/// A video is not replaced without `--force`, and needs ffmpeg (said before any work).
pub fn check_video(v: &Path, force: bool) -> Result<(), CliError> {
    if v.exists() && !force {
        return Err(CliError::Usage(format!(
            "--video {}: the file exists; pass --force to replace it",
            v.display()
        )));
    }
    if !player::ffmpeg_available() {
        return Err(CliError::Usage(format!(
            "--video {}: ffmpeg is not on PATH (Debian: sudo apt-get install ffmpeg)",
            v.display()
        )));
    }
    Ok(())
}
