//! Numbered PNG frames in a folder, encoded on worker threads so the GPU keeps rendering.

use crossbeam_channel::{Receiver, Sender, bounded};
use std::path::{Path, PathBuf};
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
    tx: Option<Sender<(usize, image::RgbaImage)>>,
    workers: Vec<JoinHandle<Result<(), String>>>,
}

impl PngSink {
    pub fn new(dir: &Path, workers: usize) -> PngSink {
        let workers = workers.max(1);
        let (tx, rx): (Sender<(usize, image::RgbaImage)>, Receiver<_>) = bounded(2 * workers);
        let handles = (0..workers)
            .map(|_| {
                let rx = rx.clone();
                let dir = dir.to_path_buf();
                std::thread::spawn(move || {
                    for (i, img) in rx {
                        let path = frame_path(&dir, i);
                        crate::io_atomic::write_atomic_with(&path, |w| {
                            img.write_to(w, image::ImageFormat::Png)
                                .map_err(std::io::Error::other)
                        })
                        .map_err(|e| format!("{}: {e}", path.display()))?;
                    }
                    Ok(())
                })
            })
            .collect();
        PngSink {
            tx: Some(tx),
            workers: handles,
        }
    }

    /// Queues frame `index`; blocks while the queue is full.
    pub fn push(&self, index: usize, image: image::RgbaImage) -> Result<(), String> {
        self.tx
            .as_ref()
            .expect("open")
            .send((index, image))
            .map_err(|_| "a PNG writer stopped".to_string())
    }

    /// Waits for every queued frame to be written.
    pub fn finish(mut self) -> Result<(), String> {
        self.tx.take();
        for h in self.workers.drain(..) {
            h.join()
                .map_err(|_| "a PNG writer panicked".to_string())??;
        }
        Ok(())
    }
}
