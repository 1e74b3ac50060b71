//! Many clips in one process, for capture at scale: each job a stream's timeline rendered on
//! a fixed step into its own PNG folder; several jobs at once, sharing the device, the head
//! and its tables, so the cores stay busy while one job waits on the GPU or its readback.

use super::frame_schedule::Schedule;
use super::frame_sink::FrameSink;
use super::frame_source::FrameSource;
use super::render_offscreen::{OffscreenRenderer, RenderSettings};
use super::run_player::{Player, PlayerError, run_player_with};
use super::sink_png::PngSink;
use crate::fap::Timeline;
use crate::fat::Fat;
use crate::gpu::{Culling, Gpu};
use crate::head::Head;
use crate::progress::Progress;
use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// One clip: `timeline` sampled at `times` (seconds of stream time), frames to `dir`
/// (`000000.png`, …, created if needed).
pub struct BatchJob {
    pub timeline: Timeline,
    pub times: Vec<f64>,
    pub dir: PathBuf,
}

/// What a batch wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct BatchReport {
    /// Frames written, per job in the order given.
    pub frames: Vec<usize>,
    /// Wall time of the whole batch, seconds.
    pub seconds: f64,
}

impl BatchReport {
    /// Frames written per second by the whole batch.
    pub fn frames_per_second(&self) -> f64 {
        self.frames.iter().sum::<usize>() as f64 / self.seconds.max(1e-9)
    }
}

/// Renders every job of `jobs` with `head` and `fat`, drawing what `culling` says (see
/// [`OffscreenRenderer::culling`]), `parallel` jobs at a time (at least 1),
/// each worker thread with its own offscreen renderer (deformation buffers, target) on the one
/// `gpu`, reused from job to job. PNG encoder threads are shared out among the workers. The
/// first error stops the other workers at their next frame and is returned; frames written
/// stay. Progress is frames done of all jobs.
#[allow(clippy::too_many_arguments)]
pub fn render_batch(
    gpu: &Gpu,
    head: &Head,
    fat: &Fat,
    culling: Culling<'_>,
    settings: RenderSettings,
    jobs: Vec<BatchJob>,
    parallel: usize,
    stop: &AtomicBool,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<BatchReport, PlayerError> {
    let start = std::time::Instant::now();
    let total: u64 = jobs.iter().map(|j| j.times.len() as u64).sum();
    let count = jobs.len();
    let parallel = parallel.clamp(1, count.max(1));
    let png_workers = (PngSink::default_workers() / parallel).max(1);
    let queue = Mutex::new(jobs.into_iter().enumerate());
    let frames = Mutex::new(vec![0usize; count]);
    let done = AtomicU64::new(0);
    // A failed worker raises `failed`; each worker then stops at its next frame (`halt`, the
    // stop flag its player loop sees, is raised by either).
    let failed = AtomicBool::new(false);
    let halt = AtomicBool::new(false);
    let check = || {
        if stop.load(Ordering::Relaxed) || failed.load(Ordering::Relaxed) {
            halt.store(true, Ordering::Relaxed);
        }
    };
    let worker = || -> Result<(), PlayerError> {
        let mut renderer = OffscreenRenderer::culling(gpu, head, fat, culling, settings)
            .map_err(PlayerError::render)?;
        loop {
            check();
            let next = queue.lock().unwrap_or_else(|e| e.into_inner()).next();
            let Some((index, job)) = next else {
                return Ok(());
            };
            if halt.load(Ordering::Relaxed) {
                return Ok(());
            }
            let sinks: Vec<Box<dyn FrameSink>> =
                vec![Box::new(PngSink::create(&job.dir, png_workers)?)];
            let mut player =
                Player::new(FrameSource::File(job.timeline), Schedule::Fixed(job.times));
            let last = std::cell::Cell::new(0u64);
            let report = run_player_with(
                &mut player,
                &mut renderer.in_flight(),
                sinks,
                &halt,
                // After each frame: a failed worker or a stop raises `halt`, which the loop
                // sees before its next frame.
                &|p| {
                    check();
                    let step = p.done.saturating_sub(last.get());
                    last.set(p.done);
                    let all = done.fetch_add(step, Ordering::Relaxed) + step;
                    progress(Progress {
                        task: "render",
                        stage: "frames",
                        done: all,
                        total,
                    });
                },
            )?;
            frames.lock().unwrap_or_else(|e| e.into_inner())[index] = report.frames;
        }
    };
    let results: Vec<Result<(), PlayerError>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..parallel)
            .map(|_| {
                s.spawn(|| {
                    let r = worker();
                    if r.is_err() {
                        failed.store(true, Ordering::Relaxed);
                    }
                    r
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join().unwrap_or_else(|_| {
                    Err(PlayerError::Render {
                        message: "a render worker panicked".into(),
                        exit_code: crate::exit::GPU,
                    })
                })
            })
            .collect()
    });
    results.into_iter().collect::<Result<(), _>>()?;
    Ok(BatchReport {
        frames: frames.into_inner().unwrap_or_else(|e| e.into_inner()),
        seconds: start.elapsed().as_secs_f64(),
    })
}
