//! `faplay fp HEAD --auto`: places a head's MPEG-4 feature points automatically and writes
//! them as its sidecar. (The window editor, without `--auto`, is not in this build.)

use super::error::CliError;
use clap::Args;
use faplay::landmarks::FaceModels;
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct FpArgs {
    /// The head (.wrl, .obj, .gltf, .glb).
    pub head: PathBuf,
    /// Place the points automatically (landmarks on rendered views of the head).
    #[arg(long)]
    pub auto: bool,
    /// Where to write the points; default: the head's sidecar, HEAD.fp.json.
    #[arg(short = 'o', long, value_name = "OUT.fp.json")]
    pub output: Option<PathBuf>,
    /// Replace OUT if it exists.
    #[arg(long)]
    pub force: bool,
}

pub fn run(args: FpArgs, warn: &mut dyn FnMut(&str)) -> Result<(), CliError> {
    if !args.auto {
        return Err(CliError::Usage(
            "the feature-point editor is not in this build; --auto places the points automatically"
                .into(),
        ));
    }
    let out = args
        .output
        .clone()
        .unwrap_or_else(|| faplay::head::sidecar_path(&args.head));
    if out.exists() && !args.force {
        return Err(CliError::Usage(format!(
            "{}: the file exists (give -o OUT or --force)",
            out.display()
        )));
    }
    let loaded = faplay::head::load_head(&args.head)?;
    for w in &loaded.warnings {
        warn(w.as_str());
    }
    let name = args.head.display().to_string();
    let models = FaceModels::load().map_err(CliError::failed)?;
    let auto = faplay::rig::auto_feature_points(&loaded.head, &models).map_err(CliError::failed)?;
    for w in auto
        .loaded
        .warnings
        .iter()
        .chain(&faplay::rig::describe_doubts(&name, &auto))
    {
        warn(w.as_str());
    }
    faplay::io_atomic::write_atomic(&out, auto.sidecar.as_bytes())
        .map_err(|e| CliError::write(&out, e))?;
    let not_placed: Vec<String> = auto.not_placed.iter().map(|l| l.to_string()).collect();
    println!(
        "{}: {} feature points placed, {} with low confidence; not placed: {}",
        out.display(),
        auto.loaded.points.points.len(),
        auto.weak.len(),
        not_placed.join(" ")
    );
    Ok(())
}
