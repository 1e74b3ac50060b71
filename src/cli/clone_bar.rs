//! The command line's progress bar over cloning's stages: the library only reports progress.

use crate::progress::Progress;
use crate::rig::{self, Rig, RigError, RigRequest};
use indicatif::{ProgressBar, ProgressStyle};
use std::cell::OnceCell;

/// A bar over the cloning stages on stderr (hidden when stderr is not a terminal), ticking
/// while a stage runs.
pub fn clone_bar(from: &str, onto: &str, stages: u64) -> ProgressBar {
    let bar = ProgressBar::new(stages);
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} cloning FATs {prefix} [{bar:20}] {pos}/{len} {msg} ({elapsed})",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_prefix(format!("from {from} onto {onto}"));
    bar.enable_steady_tick(std::time::Duration::from_millis(120));
    bar
}

/// [`rig::load_rig`] with [`clone_bar`] while it clones; no bar when it does not.
pub fn load_rig(request: &RigRequest) -> Result<Rig, RigError> {
    let file = |p: &std::path::Path| {
        p.file_name().map_or_else(
            || p.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        )
    };
    let from = request
        .source
        .as_deref()
        .map_or_else(|| rig::SONG_NAME.to_string(), file);
    let onto = request
        .head
        .as_ref()
        .map_or_else(|| rig::SONG_NAME.to_string(), |p| p.display().to_string());
    let bar: OnceCell<ProgressBar> = OnceCell::new();
    let rig = rig::load_rig(request, &|p: Progress| {
        let bar = bar.get_or_init(|| clone_bar(&from, &onto, p.total));
        bar.set_position(p.done);
        bar.set_message(p.stage.to_string());
    });
    if let Some(bar) = bar.get() {
        bar.finish_and_clear();
    }
    rig
}
