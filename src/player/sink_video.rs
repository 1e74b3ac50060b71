//! Video through ffmpeg: raw RGBA frames piped to its standard input.

use super::frame_sink::{FrameSink, SinkError};
use image::RgbaImage;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::Arc;

pub struct VideoSink {
    child: Child,
    stdin: Option<ChildStdin>,
    partial: PathBuf,
    output: PathBuf,
    finished: bool,
}

/// Is ffmpeg on PATH?
pub fn ffmpeg_available() -> bool {
    Command::new("ffmpeg")
        .arg("-version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

impl VideoSink {
    /// Starts ffmpeg writing H.264 to a temporary name beside `output` (renamed on `finish`).
    pub fn start(output: &Path, width: u32, height: u32, fps: f32) -> Result<VideoSink, SinkError> {
        if !ffmpeg_available() {
            return Err(SinkError::Missing(format!(
                "{}: a video needs ffmpeg on PATH (Debian: sudo apt-get install ffmpeg); no frames were rendered",
                output.display()
            )));
        }
        let ext = output
            .extension()
            .map_or("mp4".into(), |e| e.to_string_lossy().into_owned());
        let partial = output.with_extension(format!("partial.{ext}"));
        let child = Command::new("ffmpeg")
            .args([
                "-loglevel",
                "error",
                "-y",
                "-f",
                "rawvideo",
                "-pix_fmt",
                "rgba",
                "-s",
            ])
            .arg(format!("{width}x{height}"))
            .arg("-r")
            .arg(format!("{fps}"))
            .args([
                "-i",
                "-",
                "-c:v",
                "libx264",
                "-pix_fmt",
                "yuv420p",
                "-vf",
                "pad=ceil(iw/2)*2:ceil(ih/2)*2",
            ])
            .arg(&partial)
            .stdin(Stdio::piped())
            .spawn()
            .map_err(|e| SinkError::Write {
                path: output.display().to_string(),
                message: format!("cannot start ffmpeg: {e}"),
            })?;
        let mut s = VideoSink {
            child,
            stdin: None,
            partial,
            output: output.to_path_buf(),
            finished: false,
        };
        s.stdin = s.child.stdin.take();
        Ok(s)
    }

    fn error(&self, message: String) -> SinkError {
        SinkError::Write {
            path: self.output.display().to_string(),
            message,
        }
    }
}

impl FrameSink for VideoSink {
    /// Frames are consecutive at the video's rate; `index` only orders them.
    fn push(&mut self, _index: usize, image: &Arc<RgbaImage>) -> Result<(), SinkError> {
        let written = match self.stdin.as_mut() {
            Some(stdin) => stdin.write_all(image.as_raw()),
            None => Err(std::io::Error::other("closed")),
        };
        written.map_err(|e| self.error(format!("ffmpeg stopped taking frames: {e}")))
    }

    /// A complete run is encoded and renamed into place; an incomplete one is abandoned
    /// (see `Drop`), so no half video replaces anything.
    fn finish(mut self: Box<Self>, complete: bool) -> Result<(), SinkError> {
        if !complete {
            return Ok(());
        }
        self.finished = true;
        drop(self.stdin.take());
        let status = self.child.wait().map_err(|e| self.error(e.to_string()))?;
        if !status.success() {
            let _ = std::fs::remove_file(&self.partial);
            return Err(self.error(format!("ffmpeg failed ({status})")));
        }
        std::fs::rename(&self.partial, &self.output).map_err(|e| self.error(e.to_string()))
    }
}

/// A sink dropped before `finish` (the render failed): ffmpeg is stopped and its partial file
/// removed, so neither a half video nor a stray temporary is left; `output` is untouched.
impl Drop for VideoSink {
    fn drop(&mut self) {
        if self.finished {
            return;
        }
        drop(self.stdin.take());
        let _ = self.child.kill();
        let _ = self.child.wait();
        let _ = std::fs::remove_file(&self.partial);
    }
}
