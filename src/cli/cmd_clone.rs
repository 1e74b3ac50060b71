//! `faplay clone` (FATs cloned onto a target head) and `faplay export` (a head's FATs), both
//! written as FAT JSON or glTF morph targets.

use super::cmd_pose::check_output;
use super::error::CliError;
use super::load::load_rig;
use super::shared_args::HeadArgs;
use clap::{Args, ValueEnum};
use faplay::rig::{FatOrigin, Rig};
use std::path::{Path, PathBuf};

#[derive(Debug, Args)]
pub struct CloneArgs {
    #[command(flatten)]
    pub head: HeadArgs,
    /// How the target's motion is read off the back-mapping.
    #[arg(long, value_enum, default_value_t = MotionArg::Difference)]
    pub motion: MotionArg,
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
    /// Replace OUT if it exists.
    #[arg(long)]
    pub force: bool,
}

#[derive(Debug, Clone, Copy, ValueEnum, PartialEq, Eq)]
pub enum MotionArg {
    /// G(displaced) − G(undisplaced): unbiased.
    Difference,
    /// G(displaced) − target vertex: the paper's formula.
    Literal,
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
    let mut request = args.head.rig_request();
    request.clone.motion = match args.motion {
        MotionArg::Difference => faplay::clone::Motion::Difference,
        MotionArg::Literal => faplay::clone::Motion::Literal,
    };
    let rig = load_rig(&request)?;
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
    let rig = load_rig(&args.head.rig_request())?;
    write_fats(&rig, &args.output, warn)
}

fn write_fats(rig: &Rig, output: &Path, warn: &mut dyn FnMut(&str)) -> Result<(), CliError> {
    rig.warnings.iter().for_each(|w| warn(w));
    let gltf = output
        .extension()
        .is_some_and(|e| !e.eq_ignore_ascii_case("json"));
    if gltf {
        faplay::fat::write_gltf(output, &rig.fat, &rig.head, &rig.feature_points)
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
