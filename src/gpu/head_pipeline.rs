//! One head on the GPU: its deformer, the renderer and its draw data, ready to make frames.

use super::camera::Camera;
use super::context::{Gpu, GpuError};
use super::deformer::{Deformer, DeformerOptions};
use super::offscreen::{OFFSCREEN_FORMAT, OffscreenTarget};
use super::renderer::{HeadDraw, Renderer};
use crate::fat::{FapValues, Fat, FatCsr, mesh_transforms};
use crate::head::Head;

pub struct HeadPipeline {
    pub deformer: Deformer,
    pub renderer: Renderer,
    pub draw: HeadDraw,
    mesh_count: usize,
}

impl HeadPipeline {
    pub fn new(
        gpu: &Gpu,
        head: &Head,
        fat: &Fat,
        format: wgpu::TextureFormat,
        options: DeformerOptions,
    ) -> Result<HeadPipeline, GpuError> {
        let csr = FatCsr::build(head, fat);
        // Sizes are checked against the device's limits before each buffer is made; the
        // scopes catch what only the driver knows (memory) and anything the checks missed.
        let (deformer, renderer, draw) = gpu.scoped("the head's GPU buffers", || {
            let deformer = Deformer::new(gpu, head, &csr, options)?;
            let renderer = Renderer::new(gpu, format);
            let draw = renderer.prepare_head(gpu, head, &deformer)?;
            Ok::<_, GpuError>((deformer, renderer, draw))
        })??;
        Ok(HeadPipeline {
            deformer,
            renderer,
            draw,
            mesh_count: head.meshes.len(),
        })
    }

    /// Offscreen pipeline in the offscreen format.
    pub fn offscreen(gpu: &Gpu, head: &Head, fat: &Fat) -> Result<HeadPipeline, GpuError> {
        Self::new(gpu, head, fat, OFFSCREEN_FORMAT, DeformerOptions::default())
    }

    /// Uploads this frame's FAP values, transforms and camera, and records deformation + draw.
    #[allow(clippy::too_many_arguments)]
    pub fn encode_frame(
        &self,
        gpu: &Gpu,
        encoder: &mut wgpu::CommandEncoder,
        fat: &Fat,
        values: &FapValues,
        camera: &Camera,
        aspect: f32,
        views: (&wgpu::TextureView, &wgpu::TextureView, &wgpu::TextureView),
        background: [f32; 3],
    ) {
        let transforms = mesh_transforms(fat, self.mesh_count, values);
        self.deformer.set_frame(gpu, values, &transforms);
        self.renderer.set_camera(gpu, &self.draw, camera, aspect);
        self.deformer.encode(encoder);
        self.renderer
            .encode(encoder, &self.draw, views.0, views.1, views.2, background);
    }

    /// Renders one image offscreen and reads it back (waits for the GPU).
    pub fn render_image(
        &self,
        gpu: &Gpu,
        target: &OffscreenTarget,
        fat: &Fat,
        values: &FapValues,
        camera: &Camera,
        background: [f32; 3],
    ) -> Result<image::RgbaImage, GpuError> {
        let mut encoder = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("HeadPipeline::frame"),
            });
        self.encode_frame(
            gpu,
            &mut encoder,
            fat,
            values,
            camera,
            target.aspect(),
            target.views(),
            background,
        );
        target.encode_copy(&mut encoder);
        gpu.queue.submit([encoder.finish()]);
        target.read_image(gpu)
    }
}
