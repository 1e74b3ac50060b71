//! `faplay fp HEAD`: a head's MPEG-4 feature points. Without `--auto`, the editor in a
//! window (`faplay::editor`): arguments → a validated job → the editor. With `--auto`, placed
//! automatically and written as the head's sidecar, headless.

use super::error::CliError;
use super::interrupt::interrupt_flag;
use super::load::load_rig;
use super::shared_args::{StreamArgs, ViewArgs};
use clap::Args;
use faplay::clone::CloneOptions;
use faplay::editor::{CloneSourceOwned, EditEvent, EditJob, run_editor};
use faplay::fap;
use faplay::head::SidecarNotes;
use faplay::landmarks::FaceModels;
use faplay::player::FrameSource;
use faplay::rig::{self, RigRequest};
use std::path::{Path, PathBuf};

#[derive(Debug, Args)]
pub struct FpArgs {
    /// Head file (.wrl, .obj, .gltf, .glb) whose feature points to place.
    #[arg(value_name = "HEAD")]
    pub head: PathBuf,
    /// Place the points automatically (landmarks on rendered views of the head) and write
    /// them, without a window.
    #[arg(long)]
    pub auto: bool,
    /// Feature points to start from: .json (sidecar form) or Xface .fdp/.xml; default:
    /// HEAD.fp.json when it exists.
    #[arg(long, value_name = "F", conflicts_with = "auto")]
    pub fp: Option<PathBuf>,
    /// Where the points are written (sidecar form); default: --fp when it is .json, else
    /// HEAD.fp.json. An existing file is replaced only after asking in the editor, or with
    /// --force.
    #[arg(short = 'o', long = "output", value_name = "OUT.fp.json")]
    pub output: Option<PathBuf>,
    /// Replace OUT if it exists (the editor then saves without asking).
    #[arg(long)]
    pub force: bool,
    /// A FAP stream the head plays while you edit (loops; Space pauses).
    #[arg(long, value_name = "S.fap", conflicts_with = "auto")]
    pub stream: Option<PathBuf>,
    /// Head to clone the preview's FATs from (default: the bundled Song).
    #[arg(long, value_name = "SOURCE", conflicts_with = "auto")]
    pub source: Option<PathBuf>,
    /// Feature points of --source.
    #[arg(long, value_name = "F", conflicts_with = "auto")]
    pub source_fp: Option<PathBuf>,
    #[command(flatten)]
    pub view: ViewArgs,
    #[command(flatten)]
    pub stream_args: StreamArgs,
}

pub fn run(args: FpArgs, warn: &mut dyn FnMut(&str)) -> Result<(), CliError> {
    match args.auto {
        true => run_auto(args, warn),
        false => run_edit(args, warn),
    }
}

/// `--auto`: places the points and writes them, never over an existing file without --force.
fn run_auto(args: FpArgs, warn: &mut dyn FnMut(&str)) -> Result<(), CliError> {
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

/// Where saving writes: `-o`, else `--fp` when it is a sidecar, else the head's sidecar.
fn output_path(args: &FpArgs) -> PathBuf {
    let json = |p: &&PathBuf| {
        p.extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("json"))
    };
    args.output
        .clone()
        .or_else(|| args.fp.as_ref().filter(json).cloned())
        .unwrap_or_else(|| faplay::head::sidecar_path(&args.head))
}

/// The editor; fails before loading anything when there is no display to open it on.
fn run_edit(args: FpArgs, warn: &mut dyn FnMut(&str)) -> Result<(), CliError> {
    faplay::player::require_display()?;
    let output = output_path(&args);
    let same = |a: &Path, b: &Path| {
        a == b
            || std::fs::canonicalize(a)
                .ok()
                .zip(std::fs::canonicalize(b).ok())
                .is_some_and(|(a, b)| a == b)
    };
    if same(&output, &args.head) {
        return Err(CliError::Usage(format!(
            "-o {}: that is the head file",
            output.display()
        )));
    }
    let dir = output.parent().filter(|d| !d.as_os_str().is_empty());
    if dir.is_some_and(|d| !d.is_dir()) {
        return Err(CliError::Usage(format!(
            "-o {}: no such folder {}",
            output.display(),
            dir.map_or_else(String::new, |d| d.display().to_string())
        )));
    }
    let request = RigRequest {
        head: Some(args.head.clone()),
        feature_points: args.fp.clone(),
        source: args.source.clone(),
        source_fp: args.source_fp.clone(),
        // A head without points opens too: placing them is what the editor is for.
        neutral_without_points: true,
        ..RigRequest::default()
    };
    let rig = load_rig(&request)?;
    rig.warnings.iter().for_each(|w| warn(w));
    let source = rig::load_source(&request, &|_| {})?;
    let stream = match &args.stream {
        Some(path) => {
            let s = fap::read_fap_file(path)?;
            s.warnings.iter().for_each(|w| warn(w));
            Some(FrameSource::File(fap::Timeline::new_with(
                &s,
                args.stream_args.policy(),
                args.stream_args.mirror_lips,
                None,
                &rig.high_level(),
            )))
        }
        None => None,
    };
    // The notes of the sidecar the points came from (an FDP has none).
    let loaded_from = args
        .fp
        .clone()
        .or_else(|| Some(faplay::head::sidecar_path(&args.head)).filter(|p| p.exists()));
    let notes = loaded_from
        .filter(|p| {
            p.extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("json"))
        })
        .and_then(|p| std::fs::read_to_string(p).ok())
        .map(|text| SidecarNotes::of_json(&text))
        .unwrap_or_default();
    // Re-clones as the load cloned: points placed automatically with their smoothing.
    let clone = match notes.placed_automatically(&rig.feature_points) {
        true => rig::placed_points_options(CloneOptions::default()),
        false => CloneOptions::default(),
    };
    let job = EditJob {
        camera: args.view.camera(&rig),
        head: rig.head,
        points: rig.feature_points,
        notes,
        source: CloneSourceOwned {
            head: source.head,
            fat: source.fat,
            feature_points: source.feature_points,
        },
        clone,
        stream,
        output,
        replace: args.force,
        background: args.view.background,
        width: args.view.size.width,
        height: args.view.size.height,
        stop: interrupt_flag(),
    };
    let outcome = run_editor(job, &mut |e| match e {
        EditEvent::Ready => eprintln!("editor ready"),
        EditEvent::Placed { label, at } => eprintln!(
            "placed {label} on mesh {} triangle {} barycentric {:?}",
            at.mesh, at.triangle, at.barycentric
        ),
        EditEvent::Saved { path, points } => {
            eprintln!("saved {points} feature points to {}", path.display())
        }
        EditEvent::AskOverwrite { path } => {
            eprintln!(
                "{} exists: Y in the window replaces it, N keeps it",
                path.display()
            )
        }
        EditEvent::Recloned { ms, first } => eprintln!(
            "re-cloned in {ms:.0} ms{}",
            if *first { " (first clone)" } else { "" }
        ),
        EditEvent::Note(n) => eprintln!("warning: {n}"),
    })?;
    if outcome.unsaved {
        warn("the editor closed with edits not saved");
    }
    Ok(())
}
