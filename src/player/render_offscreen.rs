//! Offscreen rendering for the player loop: FAP values → deformed, rendered, read back.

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
