//! Progress of long steps (cloning, rendering), reported to a caller's callback. The library
//! never draws or prints: the command line turns these into a progress bar.

/// One report: `done` of `total` units of `task` are finished; `stage` names what runs next.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Progress<'a> {
    pub task: &'a str,
    pub stage: &'a str,
    pub done: u64,
    pub total: u64,
}

/// A callback that ignores every report.
pub fn no_progress(_: Progress) {}
