//! `faplay say`: text (spoken by festival) or phone timings → a talking head: a `.fap` of
//! coarticulated visemes, its sound, and a video with the sound in sync.

use super::cmd_play::open_sound;
use super::cmd_render::check_video;
use super::error::CliError;
use super::interrupt::interrupt_flag;
use super::load::{backs_for_view, cull_hidden_backs, load_rig};
use super::parse_value;
use super::progress_bar::ProgressBar;
use super::shared_args::{CullArgs, HeadArgs, ViewArgs};
use clap::{Args, ValueEnum};
use faplay::fap::{EXPRESSION_NAMES, Expression, HighLevel, MaskedPolicy, Timeline};
use faplay::player::{self, FrameSource};
use faplay::rig::Rig;
use faplay::speech::{self, Coarticulation, PhoneFormat, Timing};
use std::path::{Path, PathBuf};

#[derive(Debug, Args)]
pub struct SayArgs {
    /// What to say (spoken by --tts); or give --phones.
    #[arg(
        value_name = "TEXT",
        required_unless_present = "phones",
        conflicts_with = "phones"
    )]
    pub text: Option<String>,
    /// Phone timings instead of TEXT: festival .segs/.lab, Crystal's phone files, MBROLA
    /// (Xface) .pho, a Praat TextGrid's phones tier, Rhubarb's mouth shapes (TSV or JSON), or
    /// a viseme timeline (TIME VISEME lines).
    #[arg(long, value_name = "FILE")]
    pub phones: Option<PathBuf>,
    /// The format of --phones (default: from the extension and the content).
    #[arg(long, value_enum, requires = "phones")]
    pub format: Option<FormatArg>,
    /// The sound that goes with --phones.
    #[arg(long, value_name = "WAV", requires = "phones")]
    pub audio: Option<PathBuf>,
    /// Seconds the sound starts after the face (negative: before).
    #[arg(long, value_name = "SECONDS", default_value_t = 0.0, allow_hyphen_values = true,
          value_parser = parse_value::offset)]
    pub audio_offset: f64,
    /// Write the FAP stream here.
    #[arg(short, long, value_name = "OUT.fap")]
    pub output: Option<PathBuf>,
    /// Write the spoken sound here.
    #[arg(long, value_name = "OUT.wav")]
    pub wav: Option<PathBuf>,
    /// Render a video with the sound.
    #[arg(long, value_name = "OUT.mp4")]
    pub video: Option<PathBuf>,
    /// Play it in a window with its sound (clocked by the audio device; without one, a
    /// warning and the monotonic clock), after writing the other outputs.
    #[arg(long)]
    pub play: bool,
    /// With --play: close after presenting N frames (smoke tests).
    #[arg(long, value_name = "N", requires = "play", hide = true)]
    pub exit_after: Option<u32>,
    /// The speech program: festival (English, phone times exact) or espeak-ng (a hundred
    /// languages, timing approximate). Default: festival, or espeak-ng where festival is
    /// missing.
    #[arg(long, value_enum, conflicts_with = "phones")]
    pub tts: Option<TtsArg>,
    /// A voice: festival's (default kal_diphone, Debian's festvox-kallpc16k) or espeak-ng's
    /// voice or language (de, fr, en-us …; `espeak-ng --voices` lists them).
    #[arg(long, value_name = "V")]
    pub voice: Option<String>,
    /// An expression held while speaking: NAME:INTENSITY (joy, sadness, anger, fear,
    /// disgust, surprise; intensity 0..=63), e.g. joy:40.
    #[arg(long, value_name = "NAME:I", value_parser = expression)]
    pub expression: Option<Expression>,
    /// Write FAP 1 (viseme) frames instead of low-level FAPs.
    #[arg(long)]
    pub visemes: bool,
    /// Frames per second of the stream and the video.
    #[arg(long, value_name = "N", default_value_t = 25.0, value_parser = parse_value::fps)]
    pub fps: f32,
    /// Replace outputs that exist.
    #[arg(long)]
    pub force: bool,
    #[command(flatten)]
    pub head: HeadArgs,
    #[command(flatten)]
    pub view: ViewArgs,
    #[command(flatten)]
    pub cull: CullArgs,
}

#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum TtsArg {
    Festival,
    #[value(name = "espeak-ng")]
    EspeakNg,
}

#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum FormatArg {
    Segs,
    Crystal,
    Textgrid,
    Visemes,
    Pho,
    Rhubarb,
}

pub fn run(args: SayArgs, warn: &mut dyn FnMut(&str)) -> Result<(), CliError> {
    if args
        .text
        .as_deref()
        .is_some_and(|t| !t.chars().any(char::is_alphanumeric))
    {
        // festival crashes on text with nothing to say.
        return Err(CliError::Usage("say: TEXT has no word to speak".into()));
    }
    if args.output.is_none() && args.wav.is_none() && args.video.is_none() && !args.play {
        return Err(CliError::Usage(
            "say needs -o OUT.fap, --wav OUT.wav, --video OUT.mp4 and/or --play".into(),
        ));
    }
    for out in [&args.output, &args.wav].into_iter().flatten() {
        if out.exists() && !args.force {
            return Err(CliError::Usage(format!(
                "{}: the file exists; pass --force to replace it",
                out.display()
            )));
        }
    }
    if let Some(v) = &args.video {
        check_video(v, args.force)?;
    }
    let scratch = Scratch::new()?;
    let (timing, sound): (Timing, Option<PathBuf>) = match (&args.text, &args.phones) {
        (Some(text), _) => {
            let tts = match args.tts {
                Some(t) => t,
                None if !speech::festival_available() && speech::espeak_available() => {
                    warn("festival is not installed: speaking with espeak-ng");
                    TtsArg::EspeakNg
                }
                None => TtsArg::Festival,
            };
            let s = match tts {
                TtsArg::Festival => {
                    speech::say_with_festival(text, args.voice.as_deref(), &scratch.0)?
                }
                TtsArg::EspeakNg => {
                    let s = speech::say_with_espeak(text, args.voice.as_deref(), &scratch.0)?;
                    warn(
                        "espeak-ng gives no phone times: its phonemes are spread over the \
                         sound's voiced stretches, so the lips follow the sound only roughly",
                    );
                    s
                }
            };
            (s.timing, Some(s.wav))
        }
        (None, Some(file)) => {
            let format = args.format.map(|f| match f {
                FormatArg::Segs => PhoneFormat::Segs,
                FormatArg::Crystal => PhoneFormat::Crystal,
                FormatArg::Textgrid => PhoneFormat::TextGrid,
                FormatArg::Visemes => PhoneFormat::Visemes,
                FormatArg::Pho => PhoneFormat::Pho,
                FormatArg::Rhubarb => PhoneFormat::Rhubarb,
            });
            (speech::read_phones_file(file, format)?, args.audio.clone())
        }
        (None, None) => unreachable!("clap requires TEXT or --phones"),
    };
    if args.wav.is_some() && sound.is_none() {
        return Err(CliError::Usage(
            "--wav: there is no sound (give TEXT, or --phones with --audio)".into(),
        ));
    }
    let sound_length = match &sound {
        Some(w) => Some(player::read_wav_info(w)?.duration),
        None => None,
    };
    let (segments, warnings) = timing.visemes();
    warnings.iter().for_each(|w| warn(w));
    let options = Coarticulation {
        fps: args.fps,
        ..Default::default()
    };
    let name = args.text.clone().unwrap_or_else(|| "faplay say".into());
    let rig = match args.video.is_some() || args.play {
        true => {
            let mut rig = load_rig(&args.head.rig_request())?;
            cull_hidden_backs(&mut rig, &args.cull);
            rig.warnings.iter().for_each(|w| warn(w));
            Some(rig)
        }
        false => None,
    };
    let high_level = rig.as_ref().map(Rig::high_level);
    // A head with visemes of its own speaks with them: FAP 1 selects them, where low-level
    // FAPs would play faplay's definitions through its tables.
    let own_visemes = high_level
        .as_ref()
        .is_some_and(|h| h.head_visemes.iter().any(|&d| d));
    if own_visemes && !args.visemes {
        warn("the head defines its own visemes (viseme_* morph targets): speaking with FAP 1");
    }
    let stream = speech::fap_stream_from_visemes(
        &segments,
        &options,
        HighLevel::faplay(),
        args.expression,
        args.visemes || own_visemes,
        &name,
    );
    let high_level = high_level.unwrap_or_else(|| HighLevel::faplay().clone());
    if let Some(out) = &args.output {
        let header = stream.header.as_ref().expect("a made stream has a header");
        faplay::io_atomic::write_atomic_with(out, |w| {
            faplay::fap::write_fap(w, header, &stream.frames)
        })
        .map_err(|e| CliError::write(out, e))?;
        eprintln!(
            "wrote {} ({} frames at {} fps)",
            out.display(),
            stream.frames.len(),
            args.fps
        );
    }
    if let (Some(out), Some(wav)) = (&args.wav, &sound) {
        faplay::io_atomic::write_atomic(
            out,
            &std::fs::read(wav).map_err(|e| CliError::write(out, e))?,
        )
        .map_err(|e| CliError::write(out, e))?;
        eprintln!("wrote {}", out.display());
    }
    if let (Some(video), Some(rig)) = (&args.video, &rig) {
        let timeline = Timeline::new_with(&stream, MaskedPolicy::Hold, false, None, &high_level);
        let sound = sound
            .clone()
            .zip(sound_length)
            .map(|(path, duration)| player::Sound {
                path,
                offset: args.audio_offset,
                duration,
            });
        // The video's camera is fixed: cull what it never sees too (not for the window, whose
        // camera the user turns). The stream is made at the video's rate, so its frames are
        // the values drawn.
        let camera = args.view.camera(rig);
        let (view_backs, warnings) = backs_for_view(rig, &args.cull, &camera, &[timeline.values()]);
        warnings.iter().for_each(|w| warn(w));
        let culling = match &view_backs {
            Some(view) => view.culling(),
            None => rig.culling(),
        };
        let frames = render_video(
            rig,
            culling,
            &args.view,
            timeline,
            video,
            args.fps,
            sound.as_ref(),
        )?;
        eprintln!(
            "wrote {} ({frames} frames at {} fps, with sound: {})",
            video.display(),
            args.fps,
            sound.is_some()
        );
    }
    if let (true, Some(rig)) = (args.play, rig) {
        let timeline = Timeline::new_with(&stream, MaskedPolicy::Hold, false, None, &high_level);
        let sound = match &sound {
            Some(wav) => open_sound(wav, args.audio_offset, timeline.duration(), warn)?,
            None => None,
        };
        let camera = args.view.camera(&rig);
        let (width, height) = (args.view.size.width, args.view.size.height);
        let job = player::PlayJob {
            stop: interrupt_flag(),
            background: args.view.background,
            width,
            height,
            sound,
            exit_after_frames: args.exit_after,
            ..player::PlayJob::new(rig, FrameSource::File(timeline), camera)
        };
        player::play_window(job)?;
    }
    Ok(())
}

/// Renders `timeline` into a video at `fps`, drawing what `culling` says, with the sound if
/// any, and a progress bar.
fn render_video(
    rig: &faplay::rig::Rig,
    culling: faplay::gpu::Culling<'_>,
    view: &ViewArgs,
    timeline: Timeline,
    video: &Path,
    fps: f32,
    sound: Option<&player::Sound>,
) -> Result<usize, CliError> {
    let gpu = faplay::gpu::Gpu::headless()?;
    let bar = ProgressBar::new("render");
    let frames = player::render_video(
        &gpu,
        &rig.head,
        &rig.fat,
        culling,
        view.settings(rig),
        timeline,
        fps,
        video,
        sound,
        &|p| bar.update(p),
    );
    bar.finish();
    Ok(frames?)
}

/// `NAME:INTENSITY` → expression `NAME` at that intensity (0..=63).
fn expression(s: &str) -> Result<Expression, String> {
    let (name, intensity) = s
        .split_once(':')
        .ok_or_else(|| format!("{s:?}: expected NAME:INTENSITY, e.g. joy:40"))?;
    let k = EXPRESSION_NAMES
        .iter()
        .position(|n| n.eq_ignore_ascii_case(name.trim()))
        .ok_or_else(|| format!("{name:?} is none of {}", EXPRESSION_NAMES.join(", ")))?;
    let i: f32 = intensity
        .trim()
        .parse()
        .ok()
        .filter(|i: &f32| (0.0..=63.0).contains(i))
        .ok_or_else(|| format!("{intensity:?}: intensity is 0..=63"))?;
    Ok(Expression {
        select1: k as f32,
        intensity1: i,
        ..Default::default()
    })
}

/// A private folder for the TTS program's files, removed afterwards.
struct Scratch(PathBuf);

impl Scratch {
    fn new() -> Result<Scratch, CliError> {
        let dir = std::env::temp_dir().join(format!(
            "faplay-say-{}-{}",
            std::process::id(),
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_nanos())
        ));
        std::fs::create_dir_all(&dir).map_err(|e| CliError::write(&dir, e))?;
        Ok(Scratch(dir))
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}
