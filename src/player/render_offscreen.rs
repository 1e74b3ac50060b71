//! Offscreen rendering for the player loop: FAP values → deformed, rendered, read back.

use super::frame_schedule::{Schedule, follow_sound, frame_schedule};
use super::frame_sink::FrameSink;
use super::frame_source::FrameSource;
use super::run_player::{FrameRenderer, Player, PlayerError, run_player_with};
use super::sink_video::{AudioTrack, VideoSink};
use crate::fap::Timeline;
use crate::fat::{FapValues, Fat};
use crate::gpu::{Camera, Culling, FRAMES_IN_FLIGHT, Gpu, GpuError, HeadPipeline, OffscreenTarget};
use crate::head::Head;
use std::collections::VecDeque;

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
    /// `hidden_backs`: see [`crate::rig::Rig::hidden_backs`].
    pub fn new(
        gpu: &'a Gpu,
        head: &Head,
        fat: &'a Fat,
        hidden_backs: Option<&[Vec<bool>]>,
        settings: RenderSettings,
    ) -> Result<OffscreenRenderer<'a>, GpuError> {
        Self::culling(gpu, head, fat, Culling::backs(hidden_backs), settings)
    }

    /// A renderer drawing what `culling` says: `render`, whose camera is fixed for the run,
    /// leaves out what it never sees.
    pub fn culling(
        gpu: &'a Gpu,
        head: &Head,
        fat: &'a Fat,
        culling: Culling<'_>,
        settings: RenderSettings,
    ) -> Result<OffscreenRenderer<'a>, GpuError> {
        let pipeline = HeadPipeline::offscreen_for(gpu, head, fat, culling)?;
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

    /// This renderer keeping [`FRAMES_IN_FLIGHT`] frames in flight, for the player loop
    /// ([`run_player_with`]): frame k + 1 is submitted before frame k is read back. Measured
    /// on lavapipe, release: 1.0–1.2× the frames of one at a time (`faplay bench player`).
    pub fn in_flight(&mut self) -> InFlight<'_, 'a> {
        InFlight {
            renderer: self,
            submitted: VecDeque::new(),
            next_slot: 0,
        }
    }
}

/// An [`OffscreenRenderer`] with frames in flight (see [`OffscreenRenderer::in_flight`]).
pub struct InFlight<'r, 'a> {
    renderer: &'r mut OffscreenRenderer<'a>,
    /// Readback slot and submission of each frame not yet taken, oldest first.
    submitted: VecDeque<(usize, wgpu::SubmissionIndex)>,
    next_slot: usize,
}

impl FrameRenderer for InFlight<'_, '_> {
    fn in_flight(&self) -> usize {
        FRAMES_IN_FLIGHT
    }

    fn submit(&mut self, values: &FapValues) -> Result<(), PlayerError> {
        if self.submitted.len() >= FRAMES_IN_FLIGHT {
            return Err(PlayerError::render(GpuError::Readback(format!(
                "more than {FRAMES_IN_FLIGHT} frames submitted before one was taken"
            ))));
        }
        let r = &self.renderer;
        let slot = self.next_slot;
        self.next_slot = (slot + 1) % FRAMES_IN_FLIGHT;
        let submitted = r.pipeline.submit_image(
            r.gpu,
            &r.target,
            slot,
            r.fat,
            values,
            &r.settings.camera,
            r.settings.background,
        );
        self.submitted.push_back((slot, submitted));
        Ok(())
    }

    fn take(&mut self) -> Result<image::RgbaImage, PlayerError> {
        let (slot, submitted) = self.submitted.pop_front().ok_or_else(|| {
            PlayerError::render(GpuError::Readback("no frame was submitted".into()))
        })?;
        let r = &self.renderer;
        r.target
            .read_image_after(r.gpu, slot, Some(submitted))
            .map_err(PlayerError::render)
    }
}

/// A sound to lay beside a video: its file, its start after the first frame (seconds,
/// negative: before) and its length (seconds).
#[derive(Debug, Clone, PartialEq)]
pub struct Sound {
    pub path: std::path::PathBuf,
    pub offset: f64,
    pub duration: f64,
}

/// Offline, fixed step: `timeline` from its start at `fps` rendered into a video, with
/// `sound` beside it; the video lasts as long as the sound (with its offset) when there is
/// one, the face holding its last frame, else as the stream. Returns the frames written.
#[allow(clippy::too_many_arguments)]
pub fn render_video(
    gpu: &Gpu,
    head: &Head,
    fat: &Fat,
    culling: Culling<'_>,
    settings: RenderSettings,
    timeline: Timeline,
    fps: f32,
    video: &std::path::Path,
    sound: Option<&Sound>,
    progress: &dyn Fn(crate::progress::Progress),
) -> Result<usize, PlayerError> {
    let times = frame_schedule(&timeline, Some(fps), 0, None);
    let times = match sound {
        Some(s) => follow_sound(times, fps, s.duration + s.offset),
        None => times,
    };
    let audio = sound.map(|s| AudioTrack::beside(&s.path, s.offset, times.len(), fps));
    let audio = audio.as_ref();
    let mut renderer = OffscreenRenderer::culling(gpu, head, fat, culling, settings)
        .map_err(PlayerError::render)?;
    let sinks: Vec<Box<dyn FrameSink>> = vec![Box::new(VideoSink::start_with_audio(
        video,
        settings.width,
        settings.height,
        fps,
        audio,
    )?)];
    let mut player = Player::new(FrameSource::File(timeline), Schedule::Fixed(times));
    let report = run_player_with(
        &mut player,
        &mut renderer.in_flight(),
        sinks,
        &std::sync::atomic::AtomicBool::new(false),
        progress,
    )?;
    Ok(report.frames)
}
