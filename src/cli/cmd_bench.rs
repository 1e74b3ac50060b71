//! `faplay bench`: measurements, each a subcommand. The harnesses live in `testkit/`.

use super::error::CliError;
use super::parse_value;
use crate::testkit::{self, BenchError, BenchOptions, CloneBenchOptions, LoadOptions, SoakOptions};
use clap::{Args, Subcommand};
use std::time::Duration;

#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct BenchArgs {
    #[command(subcommand)]
    pub suite: Option<Suite>,
    #[command(flatten)]
    pub soak: SoakArgs,
}

/// `faplay bench --soak SECONDS`: `render --listen` under the load mix for a long time, its
/// RSS, open file descriptors and threads sampled (testkit/bench_soak.rs).
#[derive(Debug, Args)]
pub struct SoakArgs {
    /// Soak `render --listen` under the socket load mix for SECONDS (1..=86400), sampling its
    /// memory, file descriptors and threads; exits 6 when a bound fails.
    #[arg(long, value_name = "SECONDS", value_parser = soak_seconds)]
    pub soak: Option<Duration>,
    /// With --soak: seconds between samples.
    #[arg(long, value_name = "SECONDS", default_value = "5", requires = "soak",
          value_parser = parse_value::seconds)]
    pub soak_every: Duration,
    /// With --soak: load clients (per 20: 10 senders, 3 slow readers, 4 garbage, 3 vanishers).
    #[arg(long, value_name = "N", default_value_t = 20, requires = "soak",
          value_parser = parse_value::count)]
    pub soak_clients: usize,
    /// With --soak: the recording's image size.
    #[arg(long, value_name = "WxH", default_value = "128x128", requires = "soak",
          value_parser = parse_value::size)]
    pub soak_size: parse_value::Size,
    /// With --soak: images per second of the recording.
    #[arg(long, value_name = "N", default_value_t = 10.0, requires = "soak",
          value_parser = parse_value::fps)]
    pub soak_fps: f32,
    /// With --soak: also write every sample to this CSV file.
    #[arg(long, value_name = "FILE", requires = "soak")]
    pub soak_csv: Option<std::path::PathBuf>,
}

#[derive(Debug, Subcommand)]
pub enum Suite {
    /// Deformation (GPU timestamps and CPU), render + readback and PNG per head, live-input
    /// latency, then the socket under load.
    Player {
        /// A short run (few frames, small images) for smoke tests.
        #[arg(long)]
        quick: bool,
        /// Frames to time per head.
        #[arg(long, value_name = "N", value_parser = parse_value::count)]
        frames: Option<usize>,
        /// The three.js peer's folder (its run.sh): run it right after faplay's table, on
        /// llvmpipe, and print faplay's ICT rate over the peer's (issue 14's goals).
        #[arg(long, value_name = "DIR")]
        peer: Option<std::path::PathBuf>,
    },
    /// Cloning against ground truth (every interpolator × distance) and time per stage.
    Clone {
        /// Fewer cases and combinations, no dense heads.
        #[arg(long)]
        quick: bool,
        /// Support radius of Wu/Wendland (fraction of the feature points' extent).
        #[arg(long, value_name = "R", value_parser = parse_value::positive)]
        support: Option<f32>,
        /// Data folder holding `ict-facekit/` (identities, shapes, `vertex_indices.json`);
        /// without it the cases that need it are left out, with a note.
        #[arg(long, value_name = "DIR")]
        data: Option<std::path::PathBuf>,
        /// Parts to run, by letter: a Song warped, b Surrey, c ICT warped, d ICT identities,
        /// s sensitivity of feature points, t tears, p speed.
        #[arg(long, value_name = "LETTERS", default_value = testkit::ALL_PARTS)]
        parts: String,
    },
    /// Speech to a video with sound: seconds of speech per second of wall time (festival,
    /// visemes, rendering, encoding and muxing).
    Talk {
        /// Image size.
        #[arg(long, value_name = "WxH", default_value = "512x512", value_parser = parse_value::size)]
        size: parse_value::Size,
    },
    /// Automatic feature points against known ones (Song, ICT-FaceKit and its identities,
    /// Surrey identities, stylised warps), and cloning with them against authored points.
    Fp {
        /// Song, the ICT neutral and one stylised head; one cloning case.
        #[arg(long)]
        quick: bool,
        /// Data folder holding `ict-facekit/identities/identity00{1..6}.obj`; without it
        /// those cases are left out.
        #[arg(long, value_name = "DIR")]
        data: Option<std::path::PathBuf>,
        /// Instead: per point, the error of its landmark, of the template fit (its group left
        /// out of the anchors) and of their midpoint, to recheck which points come from the
        /// template.
        #[arg(long)]
        compare_sources: bool,
    },
    /// The feature-point editor's re-clone after an edit (incremental) against a full clone.
    Reclone {
        /// Head to edit (default: the shipped ICT-FaceKit head), with its feature points.
        #[arg(value_name = "HEAD")]
        head: Option<std::path::PathBuf>,
    },
    /// Only the socket under load: 100 clients of mixed manners on loopback; exits 6 when a
    /// requirement fails.
    SocketLoad {
        /// How long, 1..=3600 seconds.
        #[arg(value_name = "SECONDS", default_value = "30", value_parser = load_seconds)]
        seconds: Duration,
    },
}

pub fn run(args: BenchArgs) -> Result<(), CliError> {
    let suite = match (args.suite, args.soak.soak) {
        (_, Some(duration)) => return soak(&args.soak, duration),
        (Some(suite), None) => suite,
        (None, None) => {
            return Err(CliError::Usage(
                "bench needs a suite (player, clone, talk, socket-load) or --soak SECONDS".into(),
            ));
        }
    };
    match suite {
        Suite::Player {
            quick,
            frames,
            peer,
        } => {
            let mut options = if quick {
                BenchOptions::quick()
            } else {
                BenchOptions::default()
            };
            if let Some(n) = frames {
                options.frames = n;
            }
            let gpu = faplay::gpu::Gpu::headless()?;
            let report = testkit::run_bench(&gpu, &options)?;
            println!("{report}");
            if let Some(dir) = peer {
                let peer = testkit::run_peer(&dir)?;
                let report = &report;
                println!("{}", testkit::PeerComparison { report, peer });
            }
            let live = testkit::bench_socket(&gpu, options.frames.max(20), options.size)?;
            println!("{live}");
            socket_load(&LoadOptions {
                duration: options.socket_load,
                ..Default::default()
            })
        }
        Suite::Clone {
            quick,
            support,
            data,
            parts,
        } => {
            let defaults = CloneBenchOptions::default();
            let options = CloneBenchOptions {
                quick,
                support: support.unwrap_or(defaults.support),
                data,
                parts,
                ..defaults
            };
            println!("{}", testkit::run_clone_bench(&options)?);
            Ok(())
        }
        Suite::Talk { size } => {
            let gpu = faplay::gpu::Gpu::headless()?;
            let report = testkit::bench_talk(&gpu, (size.width, size.height))?;
            println!("GPU: {}\n{report}", gpu.adapter_name());
            Ok(())
        }
        Suite::Reclone { head } => {
            println!("{}", testkit::bench_reclone(head.as_deref())?);
            Ok(())
        }
        Suite::SocketLoad { seconds } => socket_load(&LoadOptions {
            duration: seconds,
            ..Default::default()
        }),
        Suite::Fp {
            quick,
            data,
            compare_sources: true,
        } => {
            let cases = testkit::fp_cases(data.as_deref(), quick)
                .and_then(|cases| testkit::compare_sources(&cases))
                .map_err(|e| CliError::failed(BenchError::Options(e)))?;
            println!("{cases}");
            Ok(())
        }
        Suite::Fp { quick, data, .. } => {
            let report = testkit::run_fp_bench(data.as_deref(), quick)
                .map_err(|e| CliError::failed(BenchError::Options(e)))?;
            println!("{report}");
            Ok(())
        }
    }
}

/// Prints the socket load table; a failed requirement is an error after the table.
fn socket_load(options: &LoadOptions) -> Result<(), CliError> {
    let report = testkit::socket_load(options)?;
    println!("{report}");
    let failed = report.failures().len();
    if failed > 0 {
        return Err(BenchError::SocketLoad(failed).into());
    }
    Ok(())
}

fn soak(args: &SoakArgs, duration: Duration) -> Result<(), CliError> {
    let faplay = std::env::current_exe()
        .map_err(|e| CliError::Usage(format!("--soak: cannot find this program: {e}")))?;
    let options = SoakOptions {
        every: args.soak_every.max(Duration::from_millis(100)),
        clients: args.soak_clients,
        size: (args.soak_size.width, args.soak_size.height),
        fps: args.soak_fps,
        csv: args.soak_csv.clone(),
        ..SoakOptions::new(duration, faplay)
    };
    let report = testkit::soak(&options)?;
    println!("{report}");
    let failed = report.failures().len();
    if failed > 0 {
        return Err(BenchError::Soak(failed).into());
    }
    Ok(())
}

fn soak_seconds(s: &str) -> Result<Duration, String> {
    match parse_value::seconds(s) {
        Ok(d) if d >= Duration::from_secs(1) && d <= Duration::from_secs(86_400) => Ok(d),
        _ => Err(format!("{s:?}: seconds must be in [1, 86400]")),
    }
}

fn load_seconds(s: &str) -> Result<Duration, String> {
    match parse_value::seconds(s) {
        Ok(d) if d >= Duration::from_secs(1) && d <= Duration::from_secs(3600) => Ok(d),
        _ => Err(format!("{s:?}: seconds must be in [1, 3600]")),
    }
}
