//! Video through ffmpeg: raw RGBA frames piped to its standard input.

use super::frame_sink::{FrameSink, SinkError};
use crossbeam_channel::{Sender, bounded};
use image::RgbaImage;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::Arc;
use std::thread::JoinHandle;

pub struct VideoSink {
    child: Child,
    /// Frames to the writer thread; `None` once closed.
    frames: Option<Sender<Arc<RgbaImage>>>,
    /// Writes frames into ffmpeg's pipe, so the player never waits while ffmpeg converts and
    /// encodes (a 512² frame is 1 MiB through a 64 KiB pipe); ends with the first write error.
    writer: Option<JoinHandle<std::io::Result<()>>>,
    partial: PathBuf,
    output: PathBuf,
    finished: bool,
}

/// Frames queued for ffmpeg beyond the one it is reading. NOTE: 2 lets the player run a frame
/// or two ahead while x264 works, at 1 MiB each for 512²; more only buys memory, as the
/// slower of the two sets the pace.
const QUEUED_FRAMES: usize = 2;

fn write_frames(
    mut stdin: ChildStdin,
    frames: crossbeam_channel::Receiver<Arc<RgbaImage>>,
) -> std::io::Result<()> {
    for image in frames {
        stdin.write_all(image.as_raw())?;
    }
    // Dropping stdin closes the pipe: ffmpeg sees the end of the video.
    Ok(())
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

/// A sound laid beside the video: `offset` seconds later than the first frame (earlier when
/// negative), the whole file `length` seconds long (the sound cut or padded with silence to it).
#[derive(Debug, Clone, PartialEq)]
pub struct AudioTrack {
    pub path: PathBuf,
    pub offset: f64,
    pub length: f64,
}

impl AudioTrack {
    /// The sound at `path`, `offset` s after the first frame, beside a video of `frames`
    /// frames at `fps`.
    pub fn beside(path: &Path, offset: f64, frames: usize, fps: f32) -> AudioTrack {
        AudioTrack {
            path: path.to_path_buf(),
            offset,
            length: frames as f64 / fps as f64,
        }
    }
}

impl VideoSink {
    /// Starts ffmpeg writing H.264 to a temporary name beside `output` (renamed on `finish`).
    pub fn start(output: &Path, width: u32, height: u32, fps: f32) -> Result<VideoSink, SinkError> {
        Self::start_with_audio(output, width, height, fps, None)
    }

    /// [`VideoSink::start`] with a sound muxed in as AAC. ffmpeg's `-shortest` does not trim
    /// a piped video, so the length is given (`-t`) and the sound padded (`apad`) to it.
    pub fn start_with_audio(
        output: &Path,
        width: u32,
        height: u32,
        fps: f32,
        audio: Option<&AudioTrack>,
    ) -> Result<VideoSink, SinkError> {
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
        let mut child = Command::new("ffmpeg")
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
            .args(["-i", "-"])
            .args(audio.map_or_else(Vec::new, audio_args))
            .args([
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
        let stdin = child.stdin.take().expect("stdin is piped");
        let (frames, queued) = bounded(QUEUED_FRAMES);
        let writer = std::thread::Builder::new()
            .name("faplay-video".into())
            .spawn(move || write_frames(stdin, queued))
            .map_err(|e| SinkError::Write {
                path: output.display().to_string(),
                message: format!("cannot start the thread feeding ffmpeg: {e}"),
            });
        let mut s = VideoSink {
            child,
            frames: Some(frames),
            writer: None,
            partial,
            output: output.to_path_buf(),
            finished: false,
        };
        s.writer = Some(writer?);
        Ok(s)
    }

    /// Closes the pipe and waits for the writer: its first write error, if any.
    fn close(&mut self) -> Result<(), String> {
        drop(self.frames.take());
        match self.writer.take().map(JoinHandle::join) {
            None | Some(Ok(Ok(()))) => Ok(()),
            Some(Ok(Err(e))) => Err(format!("ffmpeg stopped taking frames: {e}")),
            Some(Err(_)) => Err("the thread feeding ffmpeg panicked".into()),
        }
    }

    fn error(&self, message: String) -> SinkError {
        SinkError::Write {
            path: self.output.display().to_string(),
            message,
        }
    }
}

/// ffmpeg's arguments for the sound: its input, shifted by the offset, mapped beside the
/// piped video, padded and cut to the length.
fn audio_args(a: &AudioTrack) -> Vec<String> {
    let mut v = Vec::new();
    if a.offset > 0.0 {
        v.extend(["-itsoffset".into(), format!("{:.6}", a.offset)]);
    } else if a.offset < 0.0 {
        // An earlier sound starts partway in.
        v.extend(["-ss".into(), format!("{:.6}", -a.offset)]);
    }
    v.extend(["-i".into(), a.path.display().to_string()]);
    v.extend(
        [
            "-map", "0:v:0", "-map", "1:a:0", "-c:a", "aac", "-af", "apad", "-t",
        ]
        .map(String::from),
    );
    v.push(format!("{:.6}", a.length));
    v
}

impl FrameSink for VideoSink {
    /// Frames are consecutive at the video's rate; `index` only orders them.
    fn push(&mut self, _index: usize, image: &Arc<RgbaImage>) -> Result<(), SinkError> {
        let sent = match self.frames.as_ref() {
            Some(frames) => frames.send(Arc::clone(image)).is_ok(),
            None => false,
        };
        if sent {
            return Ok(());
        }
        // The writer has ended: it says why.
        let why = self.close().err();
        Err(self.error(why.unwrap_or_else(|| "ffmpeg stopped taking frames".into())))
    }

    /// A complete run is encoded and renamed into place; an incomplete one is abandoned
    /// (see `Drop`), so no half video replaces anything.
    fn finish(mut self: Box<Self>, complete: bool) -> Result<(), SinkError> {
        if !complete {
            return Ok(());
        }
        self.finished = true;
        let written = self.close();
        let status = self.child.wait().map_err(|e| self.error(e.to_string()))?;
        if let Err(why) = written {
            let _ = std::fs::remove_file(&self.partial);
            return Err(self.error(why));
        }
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
        // Killed first, so a writer blocked on a full pipe sees it break and ends.
        let _ = self.child.kill();
        let _ = self.close();
        let _ = self.child.wait();
        let _ = std::fs::remove_file(&self.partial);
    }
}
