//! Where rendered frames go: a PNG folder, an ffmpeg video, several at once.

use image::RgbaImage;
use std::sync::Arc;

/// A consumer of the player's images, in frame order (`index` counts from 0).
pub trait FrameSink: Send {
    fn push(&mut self, index: usize, image: &Arc<RgbaImage>) -> Result<(), SinkError>;
    /// Ends the output. `complete` is false when the run failed: a sink keeps what can stand
    /// on its own (PNG frames already rendered) and abandons what cannot (a half video).
    fn finish(self: Box<Self>, complete: bool) -> Result<(), SinkError>;
}

#[derive(Debug, thiserror::Error)]
pub enum SinkError {
    /// Writing failed: a full disk, a folder that vanished, ffmpeg stopped.
    #[error("{path}: {message}")]
    Write { path: String, message: String },
    /// A tool the sink needs is not installed.
    #[error("{0}")]
    Missing(String),
}

impl crate::exit::ExitCode for SinkError {
    fn exit_code(&self) -> i32 {
        match self {
            SinkError::Write { .. } => crate::exit::OUTPUT,
            SinkError::Missing(_) => crate::exit::USAGE,
        }
    }
}
