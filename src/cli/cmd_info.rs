//! `faplay info`: what a `.fap` stream or a head holds.

use super::describe::{describe_head, describe_stream};
use super::error::CliError;
use super::load::load_rig;
use super::shared_args::AssetsArgs;
use clap::Args;
use faplay::rig::{self, RigRequest};
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct InfoArgs {
    /// A .fap stream or a head (.wrl, .obj, .gltf, .glb); none: the bundled head.
    pub file: Option<PathBuf>,
    /// Feature points for a head: .json sidecar form or Xface .fdp/.xml.
    #[arg(long)]
    pub fp: Option<PathBuf>,
    #[command(flatten)]
    pub assets: AssetsArgs,
}

pub fn run(args: InfoArgs, warn: &mut dyn FnMut(&str)) -> Result<(), CliError> {
    match args.file {
        Some(path)
            if path
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("fap")) =>
        {
            let stream = faplay::fap::read_fap_file(&path)?;
            print!("{}", describe_stream(&path, &stream));
        }
        Some(path) if rig::is_head_file(&path) => {
            let request = RigRequest {
                head: Some(path.clone()),
                feature_points: args.fp,
                assets_root: args.assets.assets_root.clone(),
                ..Default::default()
            };
            // A head without feature points or FATs is still worth describing.
            let rig = load_rig(&request);
            let bare = match &rig {
                Ok(r) => {
                    r.warnings.iter().for_each(|w| warn(w));
                    None
                }
                Err(_) => {
                    let h = faplay::head::load_head_in(&path, args.assets.assets_root.as_deref())?;
                    h.warnings.iter().for_each(|w| warn(w));
                    Some(h)
                }
            };
            print!(
                "{}",
                describe_head(Some(&path), &rig, bare.as_ref().map(|h| &h.head))
            );
            let gltf = path
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("gltf") || e.eq_ignore_ascii_case("glb"));
            if gltf {
                let animations = match bare {
                    Some(h) => h.animations,
                    None => {
                        faplay::head::load_head_in(&path, args.assets.assets_root.as_deref())?
                            .animations
                    }
                };
                for a in &animations {
                    let faps = a.stream.frames.first().map_or(0, |f| f.mask.count());
                    let fps = a.stream.header.as_ref().map_or(25.0, |h| h.fps);
                    println!(
                        "  animation   {} ({} frames at {fps} fps, {faps} FAPs; render --animation {})",
                        a.name,
                        a.stream.frames.len(),
                        a.name
                    );
                }
            }
        }
        Some(path) => {
            return Err(CliError::Usage(format!(
                "{}: expected a .fap stream or a head (.wrl, .obj, .gltf, .glb)",
                path.display()
            )));
        }
        None => {
            let rig = load_rig(&RigRequest::default());
            if let Ok(r) = &rig {
                r.warnings.iter().for_each(|w| warn(w));
            }
            print!("{}", describe_head(None, &rig, None));
        }
    }
    Ok(())
}
