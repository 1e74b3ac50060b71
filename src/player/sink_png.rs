//! Numbered PNG frames in a folder, encoded on worker threads so the GPU keeps rendering.

use super::frame_sink::{FrameSink, SinkError};
use crossbeam_channel::{Receiver, Sender, bounded};
use image::RgbaImage;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::thread::JoinHandle;

/// Is `name` one of our frame files (`000123.png`)?
pub fn is_frame_name(name: &str) -> bool {
    name.len() == 10 && name.ends_with(".png") && name[..6].bytes().all(|b| b.is_ascii_digit())
}

/// Frames already in `dir` (0 when it does not exist).
pub fn existing_frames(dir: &Path) -> usize {
    std::fs::read_dir(dir)
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .filter(|e| is_frame_name(&e.file_name().to_string_lossy()))
                .count()
        })
        .unwrap_or(0)
}

pub fn frame_path(dir: &Path, index: usize) -> PathBuf {
    dir.join(format!("{index:06}.png"))
}

/// Writes frames `dir/000000.png`, … through a bounded queue (at most `2 × workers` images
/// wait, so memory stays bounded when encoding is slower than rendering).
pub struct PngSink {
    dir: PathBuf,
    tx: Option<Sender<(usize, Arc<RgbaImage>)>>,
    workers: Vec<JoinHandle<Result<(), SinkError>>>,
}

impl PngSink {
    /// Creates `dir` if needed; `workers` encoder threads.
    pub fn create(dir: &Path, workers: usize) -> Result<PngSink, SinkError> {
        std::fs::create_dir_all(dir).map_err(|e| SinkError::Write {
            path: dir.display().to_string(),
            message: e.to_string(),
        })?;
        Ok(Self::new(dir, workers))
    }

    /// Encoder threads: as many as the machine has cores, up to 4.
    pub fn default_workers() -> usize {
        std::thread::available_parallelism()
            .map_or(1, |n| n.get())
            .clamp(1, 4)
    }

    fn new(dir: &Path, workers: usize) -> PngSink {
        let workers = workers.max(1);
        let (tx, rx): (Sender<(usize, Arc<RgbaImage>)>, Receiver<_>) = bounded(2 * workers);
        let handles = (0..workers)
            .map(|_| {
                let rx = rx.clone();
                let dir = dir.to_path_buf();
                std::thread::spawn(move || {
                    for (i, img) in rx {
                        let path = frame_path(&dir, i);
                        crate::io_atomic::write_atomic_with(&path, |w| encode_png(&img, w))
                            .map_err(|e| SinkError::Write {
                                path: path.display().to_string(),
                                message: e.to_string(),
                            })?;
                    }
                    Ok(())
                })
            })
            .collect();
        PngSink {
            dir: dir.to_path_buf(),
            tx: Some(tx),
            workers: handles,
        }
    }

    fn stopped(&self, why: &str) -> SinkError {
        SinkError::Write {
            path: self.dir.display().to_string(),
            message: why.into(),
        }
    }
}

/// `img` as PNG into `w`, as [`PngSink`] writes every frame: fast deflate with the Paeth
/// filter on every row.
// NOTE: measured on a 512² Song frame (release, 2-core EPYC): the `write_to` default (fast,
// adaptive filter) 1.31 ms and 101,299 bytes; fast with Paeth 1.02 ms and 100,907 bytes; the
// default deflate level 29 ms and 93,281 bytes, too slow for 60 frames/s on two cores.
pub fn encode_png(img: &RgbaImage, w: &mut impl std::io::Write) -> std::io::Result<()> {
    use image::ImageEncoder;
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    PngEncoder::new_with_quality(w, CompressionType::Fast, FilterType::Paeth)
        .write_image(
            img.as_raw(),
            img.width(),
            img.height(),
            image::ExtendedColorType::Rgba8,
        )
        .map_err(std::io::Error::other)
}

impl FrameSink for PngSink {
    /// Queues frame `index`; blocks while the queue is full. A writer that failed reports
    /// its own error at `finish`.
    fn push(&mut self, index: usize, image: &Arc<RgbaImage>) -> Result<(), SinkError> {
        let sent = self.tx.as_ref().map(|tx| tx.send((index, image.clone())));
        match sent {
            Some(Ok(())) => Ok(()),
            _ => Err(self.stopped("a PNG writer stopped")),
        }
    }

    /// Waits for every queued frame to be written, whether or not the run completed: frames
    /// already rendered are kept.
    fn finish(mut self: Box<Self>, _complete: bool) -> Result<(), SinkError> {
        self.tx.take();
        let mut first = Ok(());
        let workers = std::mem::take(&mut self.workers);
        for h in workers {
            let r = h
                .join()
                .unwrap_or_else(|_| Err(self.stopped("a PNG writer panicked")));
            if first.is_ok() {
                first = r;
            }
        }
        first
    }
}
