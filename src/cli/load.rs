//! Loading for every command: the rig (with a progress bar while cloning) and streams.

use super::error::CliError;
use super::progress_bar::ProgressBar;
use faplay::rig::{Rig, RigRequest};

/// Loads the rig `request` names; cloning draws a bar on a terminal.
pub fn load_rig(request: &RigRequest) -> Result<Rig, CliError> {
    let bar = ProgressBar::new("cloning FATs");
    let rig = faplay::rig::load_rig(request, &|p| bar.update(p));
    bar.finish();
    Ok(rig?)
}
