//! Raw command-line arguments (clap). Nothing past `Config` reads these.

use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

#[derive(Debug, Parser)]
#[command(
    name = "faplay",
    version,
    about = "MPEG-4 face animation: play FAP streams on any head"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Describe a .fap stream or a head (meshes, feature points, FAPU, FATs). No FILE: the bundled head.
    Info {
        file: Option<PathBuf>,
        /// Feature points for a head: .json sidecar form or Xface .fdp/.xml.
        #[arg(long)]
        fp: Option<PathBuf>,
    },
    /// Write the head posed for one frame (and/or explicit FAP values) as OBJ.
    Pose {
        #[command(flatten)]
        head: HeadArgs,
        /// FAP stream to take the frame from.
        #[arg(long, value_name = "S.fap")]
        fap_file: Option<PathBuf>,
        /// Frame of --fap-file, 0-based, as it appears in the file.
        #[arg(long, value_name = "N", requires = "fap_file")]
        frame: Option<usize>,
        /// FAP values overriding the frame's: `3=500,19=300` or `open_jaw=500`.
        #[arg(long, value_name = "LIST")]
        fap: Option<String>,
        #[command(flatten)]
        stream: StreamArgs,
        /// Output OBJ file.
        #[arg(short, long, value_name = "OUT.obj")]
        output: PathBuf,
        /// Replace OUT.obj if it exists.
        #[arg(long)]
        force: bool,
    },
    /// Render a stream offscreen to numbered PNG frames (and/or a video). No stream: one neutral frame.
    Render {
        /// FAP stream to render.
        #[arg(value_name = "STREAM.fap")]
        stream: Option<PathBuf>,
        #[command(flatten)]
        head: HeadArgs,
        /// Folder for 000000.png, 000001.png, ...
        #[arg(short, long, value_name = "DIR")]
        output: Option<PathBuf>,
        /// Also (or only) write a video through ffmpeg.
        #[arg(long, value_name = "OUT.mp4")]
        video: Option<PathBuf>,
        #[command(flatten)]
        view: ViewArgs,
        /// Output frame rate; frame k shows stream time k / fps (default: the stream's rate).
        #[arg(long, value_name = "N")]
        fps: Option<f32>,
        /// Stop after N images.
        #[arg(long, value_name = "N")]
        frames: Option<usize>,
        /// Begin at the stream's N-th frame (0-based).
        #[arg(long, value_name = "N", default_value_t = 0)]
        start: usize,
        /// Write into a folder that already holds frames (or replace the video).
        #[arg(long)]
        force: bool,
        /// Record FAP frames received over TCP instead of a file: PORT or HOST:PORT
        /// (host 127.0.0.1 unless given). One image per frame received, or at --fps.
        #[arg(long, value_name = "ADDR", conflicts_with_all = ["stream", "start", "video"])]
        listen: Option<String>,
        /// With --listen: stop after this many seconds with no client connected.
        #[arg(long, value_name = "SECONDS", requires = "listen")]
        idle: Option<f64>,
        #[command(flatten)]
        stream_args: StreamArgs,
    },
    /// Play a stream in a window in real time (no stream: the neutral face), or live with --listen.
    Play {
        #[arg(value_name = "STREAM.fap")]
        stream: Option<PathBuf>,
        #[command(flatten)]
        head: HeadArgs,
        #[command(flatten)]
        view: ViewArgs,
        /// Take FAP frames over TCP instead: PORT or HOST:PORT (host 127.0.0.1 unless given).
        #[arg(long, value_name = "ADDR", conflicts_with = "stream")]
        listen: Option<String>,
        /// Close after presenting N frames (smoke tests).
        #[arg(long, value_name = "N", hide = true)]
        exit_after: Option<u32>,
        /// Save the last presented frame as PNG when the window closes.
        #[arg(long, value_name = "OUT.png")]
        screenshot: Option<PathBuf>,
        #[command(flatten)]
        stream_args: StreamArgs,
    },
    /// Measure the player (deformation, render + readback, PNG, live latency) or cloning.
    Bench {
        /// What to measure: the player (default), or cloning fidelity and speed.
        #[arg(value_enum, default_value_t = BenchSuite::Player)]
        suite: BenchSuite,
        /// A short run (few frames, small images) for smoke tests.
        #[arg(long)]
        quick: bool,
        /// Frames to time per head.
        #[arg(long, value_name = "N")]
        frames: Option<usize>,
        /// `bench clone`: support radius of Wu/Wendland (fraction of the feature points' extent).
        #[arg(long, value_name = "R", value_parser = positive_f32)]
        support: Option<f32>,
        /// Only the socket under load: 100 clients of mixed manners on loopback for SECONDS
        /// (default 30); exits non-zero when a requirement fails.
        #[arg(long, value_name = "SECONDS", num_args = 0..=1, default_missing_value = "30",
              conflicts_with_all = ["quick", "frames"])]
        socket_load: Option<f64>,
    },
    /// Clone FATs from a source head (default: the bundled Song) onto --head, written as FAT JSON.
    Clone {
        #[command(flatten)]
        head: HeadArgs,
        /// How the target's motion is read off the back-mapping.
        #[arg(long, value_enum, default_value_t = MotionArg::Difference)]
        motion: MotionArg,
        /// Output: OUT.json (faplay FAT JSON; load it back with --head TARGET --fat OUT.json).
        #[arg(short, long, value_name = "OUT.json")]
        output: PathBuf,
        /// Replace OUT if it exists.
        #[arg(long)]
        force: bool,
    },
    /// Write a head's FATs (bundled, FDP, FAT JSON, morphs or cloned) as OUT.gltf/.glb morph
    /// targets or OUT.json.
    Export {
        #[command(flatten)]
        head: HeadArgs,
        #[arg(short, long, value_name = "OUT")]
        output: PathBuf,
        /// Replace OUT if it exists.
        #[arg(long)]
        force: bool,
    },
    /// Send a .fap stream to a listening faplay, paced at its frame rate.
    Send {
        #[arg(value_name = "STREAM.fap")]
        stream: PathBuf,
        /// PORT or HOST:PORT of `faplay render --listen` / `faplay play --listen`.
        #[arg(long, value_name = "ADDR")]
        to: String,
        /// Start over at the end, until interrupted.
        #[arg(long = "loop")]
        looped: bool,
        /// Pace at this rate instead of the stream's.
        #[arg(long, value_name = "N")]
        fps: Option<f32>,
    },
}

#[derive(Debug, Args, Clone)]
pub struct ViewArgs {
    /// Image size.
    #[arg(long, value_name = "WxH", default_value = "512x512")]
    pub size: String,
    /// Camera view of the face.
    #[arg(long, value_enum, default_value_t = ViewName::Front)]
    pub view: ViewName,
    /// Camera yaw in degrees (positive shows the face's left side); overrides --view.
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub yaw: Option<f32>,
    /// Camera pitch in degrees (positive looks from above).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub pitch: Option<f32>,
    /// Background colour, sRGB hex.
    #[arg(long, value_name = "RRGGBB", default_value = "30343b")]
    pub background: String,
}

#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum ViewName {
    Front,
    ThreeQuarter,
    Profile,
}

#[derive(Debug, Args, Clone)]
pub struct HeadArgs {
    /// Head file (.wrl, .obj, .gltf, .glb); default: the bundled Song head.
    #[arg(long, value_name = "H")]
    pub head: Option<PathBuf>,
    /// Feature points: .json (sidecar form) or Xface .fdp/.xml; default: H.fp.json.
    #[arg(long, value_name = "F")]
    pub fp: Option<PathBuf>,
    /// Face Animation Tables (faplay FAT JSON).
    #[arg(long, value_name = "T")]
    pub fat: Option<PathBuf>,
    /// Which Xface the FDP tables reproduce (FAP 19/20 differ).
    #[arg(long, value_enum, default_value_t = Variant::Crystal)]
    pub xface: Variant,
    /// Head to clone FATs from when --head has none (default: the bundled Song).
    #[arg(long, value_name = "SOURCE")]
    pub source: Option<PathBuf>,
    /// Feature points of --source (.json or Xface .fdp); default: SOURCE.fp.json.
    #[arg(long, value_name = "F")]
    pub source_fp: Option<PathBuf>,
    /// Cloning interpolator.
    #[arg(long, value_enum, default_value_t = Interp::Wendland)]
    pub interp: Interp,
    /// Distance the interpolator measures.
    #[arg(long, value_enum, default_value_t = DistanceArg::Euclidean)]
    pub distance: DistanceArg,
    /// Support radius of Wu/Wendland, as a fraction of the feature points' extent.
    #[arg(long, value_name = "R", default_value_t = 1.0, value_parser = positive_f32)]
    pub support: f32,
}

#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum Interp {
    Wu,
    Wendland,
    Multiquadric,
    Cubic,
    /// Weighted cubic B-spline free-form deformation (Euclidean only).
    Bspline,
}

#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum BenchSuite {
    /// Deformation, render + readback, PNG, live latency.
    Player,
    /// Cloning against ground truth (every interpolator × distance) and time per stage.
    Clone,
}

#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum DistanceArg {
    Euclidean,
    Surface,
}

#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum MotionArg {
    /// G(displaced) − G(undisplaced): unbiased.
    Difference,
    /// G(displaced) − target vertex: the paper's formula.
    Literal,
}

#[derive(Debug, Args, Clone)]
pub struct StreamArgs {
    /// What a FAP masked off in a frame does: keep its previous value, or return to 0.
    #[arg(long, value_enum, default_value_t = Masked::Hold)]
    pub masked: Masked,
    /// Xface's inner/outer lip mirroring (4↔51 … 11↔58, 12→59, 13→60 when one is 0).
    #[arg(long)]
    pub mirror_lips: bool,
}

#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum Masked {
    Hold,
    Zero,
}

#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum Variant {
    /// Crystal.TTVS's Xface, which authored Song.
    Crystal,
    /// Xface 1.0 (FBK-irst).
    Xface10,
}

fn positive_f32(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("{s:?} is not a positive number")),
    }
}
