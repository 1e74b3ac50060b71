//! `faplay bench`: measurements, each a subcommand. The harnesses live in `testkit/`.

use super::error::CliError;
use super::parse_value;
use crate::testkit::{self, BenchError, BenchOptions, CloneBenchOptions, LoadOptions};
use clap::{Args, Subcommand};
use std::time::Duration;

#[derive(Debug, Args)]
pub struct BenchArgs {
    #[command(subcommand)]
    pub suite: Suite,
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
    },
    /// Cloning against ground truth (every interpolator × distance) and time per stage.
    Clone {
        /// Fewer cases and combinations, no dense heads.
        #[arg(long)]
        quick: bool,
        /// Support radius of Wu/Wendland (fraction of the feature points' extent).
        #[arg(long, value_name = "R", value_parser = parse_value::positive)]
        support: Option<f32>,
    },
    /// Speech to a video with sound: seconds of speech per second of wall time (festival,
    /// visemes, rendering, encoding and muxing).
    Talk {
        /// Image size.
        #[arg(long, value_name = "WxH", default_value = "512x512", value_parser = parse_value::size)]
        size: parse_value::Size,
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
    match args.suite {
        Suite::Player { quick, frames } => {
            let mut options = if quick {
                BenchOptions::quick()
            } else {
                BenchOptions::default()
            };
            if let Some(n) = frames {
                options.frames = n;
            }
            let gpu = faplay::gpu::Gpu::headless()?;
            println!("{}", testkit::run_bench(&gpu, &options)?);
            let live = testkit::bench_socket(&gpu, options.frames.max(20), options.size)?;
            println!("{live}");
            socket_load(&LoadOptions {
                duration: options.socket_load,
                ..Default::default()
            })
        }
        Suite::Clone { quick, support } => {
            let defaults = CloneBenchOptions::default();
            let options = CloneBenchOptions {
                quick,
                support: support.unwrap_or(defaults.support),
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

fn load_seconds(s: &str) -> Result<Duration, String> {
    match parse_value::seconds(s) {
        Ok(d) if d >= Duration::from_secs(1) && d <= Duration::from_secs(3600) => Ok(d),
        _ => Err(format!("{s:?}: seconds must be in [1, 3600]")),
    }
}
