//! Loading for every command: the rig, with a progress bar while it clones.

use super::error::CliError;
use super::progress_bar::ProgressBar;
use super::shared_args::{CullArgs, hidden_backs_cache};
use faplay::fat::FapValues;
use faplay::gpu::Camera;
use faplay::rig::{self, Rig, RigRequest};
use std::path::Path;

/// Loads the rig `request` names; cloning draws a bar on a terminal (none when the head
/// needs no cloning).
pub fn load_rig(request: &RigRequest) -> Result<Rig, CliError> {
    let file = |p: &Path| {
        p.file_name().map_or_else(
            || p.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        )
    };
    let from = request
        .source
        .as_deref()
        .map_or_else(|| request.bundled.name().to_string(), file);
    let onto = request
        .head
        .as_ref()
        .map_or_else(|| rig::SONG_NAME.to_string(), |p| p.display().to_string());
    let bar = ProgressBar::new(&format!("cloning FATs from {from} onto {onto}"));
    let rig = rig::load_rig(request, &|p| bar.update(p));
    bar.finish();
    Ok(rig?)
}

/// Finds which backs the renderer may cull (unless `--two-sided`), adding any warning to the
/// rig's.
pub fn cull_hidden_backs(rig: &mut Rig, cull: &CullArgs) {
    if !cull.two_sided {
        let bar = ProgressBar::new("finding which backs no viewer sees (once per head)");
        let warnings =
            rig::find_hidden_backs(rig, hidden_backs_cache().as_deref(), &|p| bar.update(p));
        bar.finish();
        rig.warnings.extend(warnings);
    }
}

/// After [`cull_hidden_backs`]: when one `camera` draws every frame of `streams` (their
/// resolved values), also culls the backs hidden from it at each head turn of theirs and
/// leaves out the triangles it never sees from either side ([`backs_for_view`]).
pub fn cull_backs_for_view(
    rig: &mut Rig,
    cull: &CullArgs,
    camera: &Camera,
    streams: &[&[FapValues]],
) {
    let (view, warnings) = backs_for_view(rig, cull, camera, streams);
    if let Some(view) = view {
        rig.hidden_backs = Some(view.hidden_backs);
        rig.unseen = Some(view.unseen);
    }
    rig.warnings.extend(warnings);
}

/// What one camera never sees of a rig (see [`backs_for_view`]).
pub struct ViewCulling {
    /// Per mesh, per triangle: its back (`rig::backs_hidden_from_eyes`).
    pub hidden_backs: Vec<Vec<bool>>,
    /// Per mesh, per triangle: neither side (`rig::unseen_from_eyes`).
    pub unseen: Vec<Vec<bool>>,
}

impl ViewCulling {
    pub fn culling(&self) -> faplay::gpu::Culling<'_> {
        faplay::gpu::Culling {
            hidden_backs: Some(&self.hidden_backs),
            unseen: Some(&self.unseen),
        }
    }
}

/// The backs `camera` never sees while drawing every frame of `streams` on `rig`, whose
/// `hidden_backs` are set ([`cull_hidden_backs`]), and the triangles it sees from neither
/// side, with warnings: `rig::backs_hidden_from_eyes` and `rig::unseen_from_eyes` over
/// `rig::camera_eyes` in `rig::stream_poses`. `None` with `--two-sided`, or when the view
/// cannot be culled for (`rig::NoViewCulling`, said in a warning): the view-independent
/// answer stands and every triangle is drawn.
pub fn backs_for_view(
    rig: &Rig,
    cull: &CullArgs,
    camera: &Camera,
    streams: &[&[FapValues]],
) -> (Option<ViewCulling>, Vec<String>) {
    if cull.two_sided {
        return (None, Vec::new());
    }
    let all: Vec<FapValues> = streams.iter().flat_map(|s| s.iter().copied()).collect();
    let eyes = rig::camera_eyes(
        &rig.fat,
        rig.head.meshes.len(),
        camera.eye(),
        camera.target,
        &all,
    );
    let eyes = match eyes {
        Ok(eyes) => eyes,
        Err(why) => {
            let w = format!("{why}: culling only the backs no viewer sees");
            return (None, vec![w]);
        }
    };
    let extra = rig::stream_poses(&all);
    let bar = ProgressBar::new("finding which backs this camera never sees (once per view)");
    let cache = hidden_backs_cache();
    let (backs, mut warnings) =
        rig::backs_hidden_from_eyes(rig, &eyes, &extra, cache.as_deref(), &|p| bar.update(p));
    let (unseen, more) =
        rig::unseen_from_eyes(rig, &eyes, &extra, &backs, cache.as_deref(), &|p| {
            bar.update(p)
        });
    bar.finish();
    for w in more {
        if !warnings.contains(&w) {
            warnings.push(w);
        }
    }
    let view = ViewCulling {
        hidden_backs: backs,
        unseen,
    };
    (Some(view), warnings)
}
