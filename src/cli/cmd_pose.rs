//! `faplay pose`: the head posed for one frame (and/or explicit FAP values) as OBJ.

use super::error::CliError;
use super::load::load_rig;
use super::shared_args::{HeadArgs, StreamArgs};
use clap::Args;
use faplay::fap;
use faplay::fat::{FapValues, pose_once};
use faplay::mpeg4::{self, NUM_CHANNELS};
use faplay::rig::Rig;
use std::path::{Path, PathBuf};

#[derive(Debug, Args)]
pub struct PoseArgs {
    #[command(flatten)]
    pub head: HeadArgs,
    /// FAP stream to take the frame from.
    #[arg(long, value_name = "S.fap")]
    pub fap_file: Option<PathBuf>,
    /// Frame of --fap-file, 0-based, as it appears in the file.
    #[arg(long, value_name = "N", requires = "fap_file")]
    pub frame: Option<usize>,
    /// FAP values overriding the frame's: `3=500,19=300` or `open_jaw=500`.
    #[arg(long, value_name = "LIST", value_parser = fap_list)]
    pub fap: Option<FapList>,
    #[command(flatten)]
    pub stream: StreamArgs,
    /// Output OBJ file.
    #[arg(short, long, value_name = "OUT.obj")]
    pub output: PathBuf,
    /// Replace OUT.obj if it exists.
    #[arg(long)]
    pub force: bool,
}

/// `--fap` as typed, and the (FAP number, value in its FAPU) pairs it names.
#[derive(Debug, Clone)]
pub struct FapList {
    pub text: String,
    pub values: Vec<(u8, f32)>,
}

struct PoseConfig {
    rig: Rig,
    values: FapValues,
    label: String,
    output: PathBuf,
}

pub fn run(args: PoseArgs, warn: &mut dyn FnMut(&str)) -> Result<(), CliError> {
    let config = configure(args)?;
    config.rig.warnings.iter().for_each(|w| warn(w));
    let posed = pose_once(&config.rig.head, &config.rig.fat, &config.values);
    faplay::io_atomic::write_atomic_with(&config.output, |w| {
        faplay::head::write_obj(w, &config.rig.head, &posed)
    })
    .map_err(|source| CliError::write(&config.output, source))?;
    eprintln!("wrote {} ({})", config.output.display(), config.label);
    Ok(())
}

fn configure(args: PoseArgs) -> Result<PoseConfig, CliError> {
    check_output(&args.output, args.force, &args.head)?;
    let rig = load_rig(&args.head.rig_request())?;
    let mut values = [0.0; NUM_CHANNELS];
    let mut label = String::from("neutral");
    if let Some(path) = &args.fap_file {
        let s = fap::read_fap_file(path)?;
        let n = args.frame.unwrap_or(0);
        if n >= s.frames.len() {
            return Err(CliError::Usage(format!(
                "--frame {n}: {} has {} frames (0-based)",
                path.display(),
                s.frames.len()
            )));
        }
        // Resolve up to N so masked FAPs carry forward; mirroring comes after overrides.
        values = fap::resolve_with(
            &s.frames[..=n],
            args.stream.policy(),
            false,
            &rig.high_level(),
        )[n];
        label = format!("{} frame {n}", path.display());
    }
    if let Some(list) = &args.fap {
        for &(f, v) in &list.values {
            values[f as usize - 1] = v;
        }
        label = format!("{label} + {}", list.text);
    }
    if args.stream.mirror_lips {
        fap::mirror_lips(&mut values);
    }
    Ok(PoseConfig {
        rig,
        values,
        label,
        output: args.output,
    })
}

/// Never overwrite the input head, nor an existing file without `--force`.
pub fn check_output(output: &Path, force: bool, head: &HeadArgs) -> Result<(), CliError> {
    if head.is_input(output) {
        return Err(CliError::Usage(format!(
            "-o {}: refusing to overwrite an input file",
            output.display()
        )));
    }
    if output.exists() && !force {
        return Err(CliError::Usage(format!(
            "-o {}: the file exists; pass --force to replace it",
            output.display()
        )));
    }
    Ok(())
}

/// `3=500,open_jaw=200, 19 = -30` → (FAP number, value in its FAPU).
pub fn fap_list(list: &str) -> Result<FapList, String> {
    let mut values = Vec::new();
    for item in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let bad = |why: String| format!("{item:?}: {why}");
        let (k, v) = item
            .split_once('=')
            .ok_or_else(|| bad("expected FAP=VALUE".into()))?;
        let info = mpeg4::fap_by_name(k).ok_or_else(|| {
            bad(format!(
                "{:?} is no MPEG-4 FAP name or number 1..=68",
                k.trim()
            ))
        })?;
        if info.number <= 2 {
            return Err(bad(
                "FAPs 1 (viseme) and 2 (expression) take several values; use a .fap stream".into(),
            ));
        }
        let value: f32 = v
            .trim()
            .parse()
            .map_err(|_| bad(format!("{:?} is not a number", v.trim())))?;
        if !value.is_finite() {
            return Err(bad("the value must be finite".into()));
        }
        values.push((info.number, value));
    }
    Ok(FapList {
        text: list.to_string(),
        values,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fap_lists_take_numbers_and_names() {
        assert_eq!(
            fap_list("3=500, open_jaw=200,19=-30").unwrap().values,
            vec![(3, 500.0), (3, 200.0), (19, -30.0)]
        );
        for bad in ["3", "99=1", "smile=1", "3=x", "1=4", "3=inf"] {
            assert!(fap_list(bad).is_err(), "{bad}");
        }
    }
}
