//! `faplay clone` (FATs cloned onto a target head) and `faplay export` (a head's FATs), both
//! written as FAT JSON or glTF morph targets.

use super::cmd_pose::check_output;
use super::error::CliError;
use super::load::load_rig;
use super::shared_args::HeadArgs;
use clap::{Args, ValueEnum};
use faplay::fat::{ExportOptions, WeightAnimation};
use faplay::rig::{FatOrigin, Rig};
use std::path::{Path, PathBuf};

#[derive(Debug, Args)]
pub struct CloneArgs {
    #[command(flatten)]
    pub head: HeadArgs,
    /// Output: OUT.json (faplay FAT JSON; load it back with --head TARGET --fat OUT.json),
    /// OUT.gltf or OUT.glb (morph targets).
    #[arg(short, long, value_name = "OUT.json")]
    pub output: PathBuf,
    /// Replace OUT if it exists.
    #[arg(long)]
    pub force: bool,
}

#[derive(Debug, Args)]
pub struct ExportArgs {
    #[command(flatten)]
    pub head: HeadArgs,
    /// OUT.gltf, OUT.glb (morph targets) or OUT.json (FAT JSON).
    #[arg(short, long, value_name = "OUT")]
    pub output: PathBuf,
    /// The head file's unit (glTF means metres); default: guessed from the head's height.
    #[arg(long, value_enum)]
    pub unit: Option<Unit>,
    /// A FAP stream written as a morph-weight animation (repeat for several, each named
    /// after its file).
    #[arg(long, value_name = "STREAM.fap")]
    pub animation: Vec<PathBuf>,
    /// Sample the animations at this rate (default: each stream's frames).
    #[arg(long, value_name = "N", requires = "animation", value_parser = super::parse_value::fps)]
    pub fps: Option<f32>,
    #[command(flatten)]
    pub stream: super::shared_args::StreamArgs,
    /// Replace OUT if it exists.
    #[arg(long)]
    pub force: bool,
}

#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum Unit {
    M,
    Dm,
    Cm,
    Mm,
    In,
}

impl Unit {
    fn metres(self) -> f32 {
        match self {
            Unit::M => 1.0,
            Unit::Dm => 0.1,
            Unit::Cm => 0.01,
            Unit::Mm => 0.001,
            Unit::In => 0.0254,
        }
    }
}

pub fn run_clone(args: CloneArgs, warn: &mut dyn FnMut(&str)) -> Result<(), CliError> {
    check_fat_output(&args.output, args.force, &args.head)?;
    if args.head.head.is_none() {
        return Err(CliError::Usage("clone needs --head TARGET".into()));
    }
    if args.head.fat.is_some() {
        return Err(CliError::Usage(
            "clone makes FATs; --fat does not apply".into(),
        ));
    }
    let rig = load_rig(&args.head.rig_request())?;
    if !matches!(rig.fat_origin, FatOrigin::Cloned(_)) {
        return Err(CliError::Usage(format!(
            "--head {}: the head already has FATs (from its FDP); nothing to clone",
            rig.head.source
        )));
    }
    write_fats(&rig, &args.output, warn)
}

pub fn run_export(args: ExportArgs, warn: &mut dyn FnMut(&str)) -> Result<(), CliError> {
    check_fat_output(&args.output, args.force, &args.head)?;
    let json = args
        .output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("json"));
    if json && (!args.animation.is_empty() || args.unit.is_some()) {
        return Err(CliError::Usage(
            "--animation and --unit are for glTF output (OUT.gltf, OUT.glb)".into(),
        ));
    }
    let rig = load_rig(&args.head.rig_request())?;
    let mut options = ExportOptions {
        metres_per_unit: args.unit.map(Unit::metres),
        animations: Vec::new(),
    };
    for path in &args.animation {
        let s = faplay::fap::read_fap_file(path)?;
        s.warnings.iter().for_each(|w| warn(w));
        let tl = faplay::fap::Timeline::new_with(
            &s,
            args.stream.policy(),
            args.stream.mirror_lips,
            None,
            &rig.high_level(),
        );
        let times = faplay::player::frame_schedule(&tl, args.fps, 0, None);
        options.animations.push(WeightAnimation {
            name: path
                .file_stem()
                .map_or_else(|| "animation".into(), |n| n.to_string_lossy().into_owned()),
            values: times.iter().map(|&t| tl.sample(t)).collect(),
            times: times.iter().map(|&t| t as f32).collect(),
        });
    }
    if !json {
        let (metres, how) = match args.unit {
            Some(u) => (u.metres(), "as given"),
            None => (
                faplay::fat::guess_unit(&rig.head).0,
                "guessed from the head's height; --unit sets it",
            ),
        };
        eprintln!("unit: {metres} m per file unit ({how})");
    }
    write_fats_with(&rig, &args.output, &options, warn)
}

fn write_fats(rig: &Rig, output: &Path, warn: &mut dyn FnMut(&str)) -> Result<(), CliError> {
    write_fats_with(rig, output, &ExportOptions::default(), warn)
}

fn write_fats_with(
    rig: &Rig,
    output: &Path,
    options: &ExportOptions,
    warn: &mut dyn FnMut(&str),
) -> Result<(), CliError> {
    rig.warnings.iter().for_each(|w| warn(w));
    let gltf = output
        .extension()
        .is_some_and(|e| !e.eq_ignore_ascii_case("json"));
    if gltf {
        faplay::fat::write_gltf_with(output, &rig.fat, &rig.head, &rig.feature_points, options)
    } else {
        faplay::fat::write_fat_json(output, &rig.fat, &rig.head)
    }
    .map_err(|source| CliError::write(output, source))?;
    eprintln!(
        "wrote {}: {} FAPs, {} vertex entries, {} transforms for {}",
        output.display(),
        rig.fat.faps().len(),
        rig.fat.entry_count(),
        rig.fat.transforms.len(),
        rig.head.source
    );
    Ok(())
}

/// A FAT output: not an input, not an existing file without --force, and .json/.gltf/.glb.
fn check_fat_output(output: &Path, force: bool, head: &HeadArgs) -> Result<(), CliError> {
    check_output(output, force, head)?;
    let ext = output
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    if !matches!(ext.as_deref(), Some("json" | "gltf" | "glb")) {
        return Err(CliError::Usage(format!(
            "-o {}: expected OUT.json (faplay FAT JSON), OUT.gltf or OUT.glb (morph targets)",
            output.display()
        )));
    }
    Ok(())
}
