//! Loading for every command: the rig, with a progress bar while it clones.

use super::error::CliError;
use super::progress_bar::ProgressBar;
use super::shared_args::{CullArgs, hidden_backs_cache};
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
