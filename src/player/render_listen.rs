//! `faplay render --listen`: one image of the merged face state for every frame received from
//! any client, in arrival order (none dropped: TCP back-pressure slows senders instead), or one
//! image every 1/fps seconds of wall-clock time from the first frame with `--fps`.

use super::face_state::FaceState;
use super::sink_png::PngSink;
use super::source_socket::{Event, SocketServer};
use crate::fap::{MaskedPolicy, mirror_lips};
use crate::gpu::{Camera, Gpu, HeadPipeline, OffscreenTarget};
use crate::player::RenderError;
use crate::rig::Rig;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

pub struct ListenJob {
    pub rig: Rig,
    pub width: u32,
    pub height: u32,
    pub camera: Camera,
    pub background: [f32; 3],
    pub frames_dir: PathBuf,
    pub policy: MaskedPolicy,
    pub mirror_lips: bool,
    /// Stop after this many images.
    pub max_frames: Option<usize>,
    /// Stop after this long with no client connected.
    pub idle: Option<Duration>,
    /// Record at this rate instead of once per received frame.
    pub fps: Option<f32>,
}

/// Why recording stopped, and what it did.
#[derive(Debug, Clone, PartialEq)]
pub struct ListenReport {
    pub frames: usize,
    pub received: usize,
    pub clients: u64,
    pub stopped_by: &'static str,
    /// Arrival → image ready, per recorded frame (per-frame mode only).
    pub latencies: Vec<Duration>,
}

/// Ctrl-C / SIGTERM set this (installed once per process).
pub fn interrupt_flag() -> Arc<AtomicBool> {
    static FLAG: std::sync::OnceLock<Arc<AtomicBool>> = std::sync::OnceLock::new();
    FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        let f = flag.clone();
        // If another handler is installed already, Ctrl-C keeps its default meaning.
        let _ = ctrlc::set_handler(move || f.store(true, Ordering::SeqCst));
        flag
    })
    .clone()
}

/// Records until `max_frames`, `idle` with no client, or `stop` (Ctrl-C); every frame already
/// received is written before it returns.
pub fn render_listen(
    gpu: &Gpu,
    job: &ListenJob,
    server: &mut SocketServer,
    stop: &AtomicBool,
) -> Result<ListenReport, RenderError> {
    let pipeline = HeadPipeline::offscreen(gpu, &job.rig.head, &job.rig.fat)?;
    let target = OffscreenTarget::try_new(gpu, job.width, job.height)?;
    std::fs::create_dir_all(&job.frames_dir)
        .map_err(|e| RenderError::Output(format!("{}: {e}", job.frames_dir.display())))?;
    let workers = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .clamp(1, 4);
    let png = PngSink::new(&job.frames_dir, workers);
    let mut state = FaceState::new(job.policy);
    let mut report = ListenReport {
        frames: 0,
        received: 0,
        clients: 0,
        stopped_by: "",
        latencies: Vec::new(),
    };
    let mut connected = 0usize;
    let mut idle_since = Instant::now();
    let mut first_frame: Option<Instant> = None;
    let done = |r: &ListenReport| job.max_frames.is_some_and(|m| r.frames >= m);
    let render = |state: &FaceState, index: usize| -> Result<(), RenderError> {
        let mut values = state.values;
        if job.mirror_lips {
            mirror_lips(&mut values);
        }
        let image = pipeline.render_image(
            gpu,
            &target,
            &job.rig.fat,
            &values,
            &job.camera,
            job.background,
        )?;
        png.push(index, image).map_err(RenderError::Output)
    };
    let result = (|| -> Result<(), RenderError> {
        loop {
            if stop.load(Ordering::SeqCst) {
                report.stopped_by = "interrupt";
                break;
            }
            if done(&report) {
                report.stopped_by = "frames";
                break;
            }
            if let (Some(fps), Some(t0)) = (job.fps, first_frame) {
                let due = t0 + Duration::from_secs_f64(report.frames as f64 / fps as f64);
                if Instant::now() >= due {
                    render(&state, report.frames)?;
                    report.frames += 1;
                    continue;
                }
            }
            match server.events().recv_timeout(Duration::from_millis(20)) {
                Ok(Event::Connected { .. }) => {
                    connected += 1;
                    report.clients += 1;
                }
                Ok(Event::Disconnected { .. }) => {
                    connected = connected.saturating_sub(1);
                    idle_since = Instant::now();
                }
                Ok(Event::Frame { frame, .. }) => {
                    let arrived = Instant::now();
                    report.received += 1;
                    state.apply(&frame);
                    first_frame.get_or_insert(arrived);
                    if job.fps.is_none() {
                        render(&state, report.frames)?;
                        report.latencies.push(arrived.elapsed());
                        report.frames += 1;
                    }
                }
                Err(_) => {
                    if connected == 0 && job.idle.is_some_and(|d| idle_since.elapsed() >= d) {
                        report.stopped_by = "idle";
                        break;
                    }
                }
            }
        }
        Ok(())
    })();
    server.shutdown();
    // Frames that arrived before the stop are still recorded (per-frame mode).
    if result.is_ok() && job.fps.is_none() && report.stopped_by != "frames" {
        while let Ok(ev) = server.events().try_recv() {
            if let Event::Frame { frame, .. } = ev {
                report.received += 1;
                state.apply(&frame);
                render(&state, report.frames)?;
                report.frames += 1;
            }
        }
    }
    png.finish().map_err(RenderError::Output)?;
    result?;
    Ok(report)
}
