//! Offscreen rendering for the player loop: FAP values → deformed, rendered, read back.

use super::frame_schedule::Schedule;
use super::frame_sink::FrameSink;
use super::frame_source::FrameSource;
use super::run_player::{Player, PlayerError, run_player};
use super::sink_video::{AudioTrack, VideoSink};
use crate::fap::Timeline;
use crate::fat::{FapValues, Fat};
use crate::gpu::{Camera, Gpu, GpuError, HeadPipeline, OffscreenTarget};
use crate::head::Head;

/// What an image looks like, whatever the sink.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderSettings {
    pub width: u32,
    pub height: u32,
    pub camera: Camera,
    /// sRGB components in 0..1.
    pub background: [f32; 3],
}

/// One head on one GPU, drawing offscreen; long-lived, one per run.
pub struct OffscreenRenderer<'a> {
    gpu: &'a Gpu,
    fat: &'a Fat,
    pipeline: HeadPipeline,
    target: OffscreenTarget,
    pub settings: RenderSettings,
}

impl<'a> OffscreenRenderer<'a> {
    pub fn new(
        gpu: &'a Gpu,
        head: &Head,
        fat: &'a Fat,
        settings: RenderSettings,
    ) -> Result<OffscreenRenderer<'a>, GpuError> {
        let pipeline = HeadPipeline::offscreen(gpu, head, fat)?;
        let target = OffscreenTarget::try_new(gpu, settings.width, settings.height)?;
        Ok(OffscreenRenderer {
            gpu,
            fat,
            pipeline,
            target,
            settings,
        })
    }

    /// Renders `values` (each FAP in its FAPU) and waits for the pixels.
    pub fn render(&self, values: &FapValues) -> Result<image::RgbaImage, GpuError> {
        self.pipeline.render_image(
            self.gpu,
            &self.target,
            self.fat,
            values,
            &self.settings.camera,
            self.settings.background,
        )
    }
}

/// Offline, fixed step: the stream times `times` of `timeline` rendered into a video at `fps`,
/// with a sound beside it if given. Returns the frames written.
#[allow(clippy::too_many_arguments)]
pub fn render_video(
    gpu: &Gpu,
    head: &Head,
    fat: &Fat,
    settings: RenderSettings,
    timeline: Timeline,
    times: Vec<f64>,
    video: &std::path::Path,
    fps: f32,
    audio: Option<&AudioTrack>,
    progress: &dyn Fn(crate::progress::Progress),
) -> Result<usize, PlayerError> {
    let renderer = OffscreenRenderer::new(gpu, head, fat, settings).map_err(PlayerError::render)?;
    let sinks: Vec<Box<dyn FrameSink>> = vec![Box::new(VideoSink::start_with_audio(
        video,
        settings.width,
        settings.height,
        fps,
        audio,
    )?)];
    let mut player = Player::new(FrameSource::File(timeline), Schedule::Fixed(times));
    let report = run_player(
        &mut player,
        &mut |v| renderer.render(v).map_err(PlayerError::render),
        sinks,
        &std::sync::atomic::AtomicBool::new(false),
        progress,
    )?;
    Ok(report.frames)
}
