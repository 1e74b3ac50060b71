//! `faplay render`: stream times → deformed, rendered, read back → PNG frames and/or video.

use super::sink_png::PngSink;
use super::sink_video::VideoSink;
use crate::fap::Timeline;
use crate::fat::FapValues;
use crate::gpu::{Camera, Gpu, GpuError, HeadPipeline, OffscreenTarget};
use crate::mpeg4::NUM_FAPS;
use crate::rig::Rig;
use std::path::PathBuf;

/// Everything `render` needs, already validated.
pub struct RenderJob {
    pub rig: Rig,
    /// `None`: one neutral frame.
    pub timeline: Option<Timeline>,
    /// Stream time of each image.
    pub schedule: Vec<f64>,
    /// Output frame rate (for the video and messages).
    pub fps: f32,
    pub width: u32,
    pub height: u32,
    pub camera: Camera,
    pub background: [f32; 3],
    pub frames_dir: Option<PathBuf>,
    pub video: Option<PathBuf>,
}

#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error(transparent)]
    Gpu(#[from] GpuError),
    #[error("{0}")]
    Output(String),
}

/// Renders every scheduled frame; returns how many were written.
pub fn render_offscreen(gpu: &Gpu, job: &RenderJob) -> Result<usize, RenderError> {
    let pipeline = HeadPipeline::offscreen(gpu, &job.rig.head, &job.rig.fat)?;
    let target = OffscreenTarget::try_new(gpu, job.width, job.height)?;
    if let Some(dir) = &job.frames_dir {
        std::fs::create_dir_all(dir)
            .map_err(|e| RenderError::Output(format!("{}: {e}", dir.display())))?;
    }
    let mut video = match &job.video {
        Some(v) => {
            Some(VideoSink::start(v, job.width, job.height, job.fps).map_err(RenderError::Output)?)
        }
        None => None,
    };
    let workers = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .clamp(1, 4);
    let png = job.frames_dir.as_ref().map(|d| PngSink::new(d, workers));
    let bar = indicatif::ProgressBar::new(job.schedule.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{msg} {bar:40} {pos}/{len} frames, {per_sec}, eta {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_message("render");
    let result = (|| -> Result<(), RenderError> {
        for (k, &t) in job.schedule.iter().enumerate() {
            let values: FapValues = job
                .timeline
                .as_ref()
                .map_or([0.0; NUM_FAPS], |tl| tl.sample(t));
            let image = pipeline.render_image(
                gpu,
                &target,
                &job.rig.fat,
                &values,
                &job.camera,
                job.background,
            )?;
            if let Some(v) = video.as_mut() {
                v.push(&image).map_err(RenderError::Output)?;
            }
            if let Some(p) = &png {
                p.push(k, image).map_err(RenderError::Output)?;
            }
            bar.inc(1);
        }
        Ok(())
    })();
    bar.finish_and_clear();
    // Frames already rendered are written even when a later one failed.
    let png_result = png.map_or(Ok(()), |p| p.finish());
    let video_result = match video {
        Some(v) if result.is_ok() => v.finish(),
        _ => Ok(()),
    };
    result?;
    png_result.map_err(RenderError::Output)?;
    video_result.map_err(RenderError::Output)?;
    Ok(job.schedule.len())
}
