//! One head on the GPU: its deformer, the renderer and its draw data, ready to make frames.

use super::camera::Camera;
use super::context::{Gpu, GpuError};
use super::deform_cpu::CpuDeformer;
use super::deformer::{Deformer, DeformerOptions};
use super::offscreen::{OFFSCREEN_FORMAT, OffscreenTarget};
use super::renderer::{Culling, HeadDraw, Renderer};
use crate::fat::{FapValues, Fat, FatCsr, mesh_transforms};
use crate::head::Head;

pub struct HeadPipeline {
    pub deformer: Deformer,
    pub renderer: Renderer,
    pub draw: HeadDraw,
    mesh_count: usize,
    /// Set when deformation runs on the CPU (see [`DeformOn`]); the deformer's buffers are
    /// then written, not computed.
    cpu: Option<CpuDeformer>,
}

/// Where a head's deformation (positions and normals) runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DeformOn {
    /// On the CPU when the adapter is one (`wgpu::DeviceType::Cpu`: lavapipe, llvmpipe,
    /// SwiftShader), where the compute shaders would run on the same cores 7–10× slower than
    /// plain Rust (issue 14); on the GPU otherwise.
    #[default]
    Auto,
    Gpu,
    Cpu,
}

impl DeformOn {
    fn on_cpu(self, gpu: &Gpu) -> bool {
        match self {
            DeformOn::Auto => gpu.adapter.get_info().device_type == wgpu::DeviceType::Cpu,
            DeformOn::Gpu => false,
            DeformOn::Cpu => true,
        }
    }
}

impl HeadPipeline {
    /// A pipeline that deforms where [`DeformOn::Auto`] says. `hidden_backs`: see
    /// [`Renderer::prepare_head`].
    pub fn new(
        gpu: &Gpu,
        head: &Head,
        fat: &Fat,
        format: wgpu::TextureFormat,
        options: DeformerOptions,
        hidden_backs: Option<&[Vec<bool>]>,
    ) -> Result<HeadPipeline, GpuError> {
        Self::deforming_on(
            gpu,
            head,
            fat,
            format,
            options,
            DeformOn::Auto,
            hidden_backs,
        )
    }

    /// A pipeline that deforms where `on` says.
    pub fn deforming_on(
        gpu: &Gpu,
        head: &Head,
        fat: &Fat,
        format: wgpu::TextureFormat,
        options: DeformerOptions,
        on: DeformOn,
        hidden_backs: Option<&[Vec<bool>]>,
    ) -> Result<HeadPipeline, GpuError> {
        let culling = Culling::backs(hidden_backs);
        Self::culling(gpu, head, fat, format, options, on, culling)
    }

    /// A pipeline that deforms where `on` says and draws what `culling` says.
    pub fn culling(
        gpu: &Gpu,
        head: &Head,
        fat: &Fat,
        format: wgpu::TextureFormat,
        options: DeformerOptions,
        on: DeformOn,
        culling: Culling<'_>,
    ) -> Result<HeadPipeline, GpuError> {
        let csr = FatCsr::build(head, fat);
        // Sizes are checked against the device's limits before each buffer is made; the
        // scopes catch what only the driver knows (memory) and anything the checks missed.
        let (deformer, renderer, draw) = gpu.scoped("the head's GPU buffers", || {
            let deformer = Deformer::new(gpu, head, &csr, options)?;
            let renderer = Renderer::new(gpu, format);
            let draw = renderer.prepare_head(gpu, head, &deformer, culling)?;
            Ok::<_, GpuError>((deformer, renderer, draw))
        })??;
        Ok(HeadPipeline {
            deformer,
            renderer,
            draw,
            mesh_count: head.meshes.len(),
            cpu: on.on_cpu(gpu).then(|| CpuDeformer::new(head, csr)),
        })
    }

    /// New tables for the same head (the feature-point editor re-clones after an edit): the
    /// deformer, the draw's bindings and the CPU deformer are made again, the renderer kept.
    /// Open meshes draw two-sided again: which backs are hidden was found for the old tables'
    /// poses.
    pub fn set_tables(
        &mut self,
        gpu: &Gpu,
        head: &Head,
        fat: &Fat,
        options: DeformerOptions,
    ) -> Result<(), GpuError> {
        let csr = FatCsr::build(head, fat);
        let renderer = &self.renderer;
        let (deformer, draw) = gpu.scoped("the head's GPU buffers", || {
            let deformer = Deformer::new(gpu, head, &csr, options)?;
            let draw = renderer.prepare_head(gpu, head, &deformer, Culling::default())?;
            Ok::<_, GpuError>((deformer, draw))
        })??;
        self.deformer = deformer;
        self.draw = draw;
        if self.cpu.is_some() {
            self.cpu = Some(CpuDeformer::new(head, csr));
        }
        Ok(())
    }

    /// Offscreen pipeline in the offscreen format; open meshes two-sided.
    pub fn offscreen(gpu: &Gpu, head: &Head, fat: &Fat) -> Result<HeadPipeline, GpuError> {
        Self::offscreen_culling(gpu, head, fat, None)
    }

    /// Offscreen pipeline culling the backs `hidden_backs` clears (see
    /// [`Renderer::prepare_head`]).
    pub fn offscreen_culling(
        gpu: &Gpu,
        head: &Head,
        fat: &Fat,
        hidden_backs: Option<&[Vec<bool>]>,
    ) -> Result<HeadPipeline, GpuError> {
        let options = DeformerOptions::default();
        Self::new(gpu, head, fat, OFFSCREEN_FORMAT, options, hidden_backs)
    }

    /// Offscreen pipeline drawing what `culling` says.
    pub fn offscreen_for(
        gpu: &Gpu,
        head: &Head,
        fat: &Fat,
        culling: Culling<'_>,
    ) -> Result<HeadPipeline, GpuError> {
        let options = DeformerOptions::default();
        let (format, on) = (OFFSCREEN_FORMAT, DeformOn::Auto);
        Self::culling(gpu, head, fat, format, options, on, culling)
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
        self.encode_deformation(gpu, encoder, fat, values);
        self.renderer.set_camera(gpu, &self.draw, camera, aspect);
        self.renderer
            .encode(encoder, &self.draw, views.0, views.1, views.2, background);
    }

    /// Whether deformation runs on the CPU (see [`DeformOn`]).
    pub fn deforms_on_cpu(&self) -> bool {
        self.cpu.is_some()
    }

    /// This frame's deformation: posed on the CPU and uploaded, or uploaded values and the
    /// deformer's passes recorded.
    pub fn encode_deformation(
        &self,
        gpu: &Gpu,
        encoder: &mut wgpu::CommandEncoder,
        fat: &Fat,
        values: &FapValues,
    ) {
        let transforms = mesh_transforms(fat, self.mesh_count, values);
        match &self.cpu {
            Some(cpu) => cpu.upload(gpu, &self.deformer, values, &transforms),
            None => {
                self.deformer.set_frame(gpu, values, &transforms);
                self.deformer.encode(encoder);
            }
        }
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
        let submitted = self.submit_image(gpu, target, 0, fat, values, camera, background);
        target.read_image_after(gpu, 0, Some(submitted))
    }

    /// Submits one frame into `target`, copied into its readback buffer `slot`, without
    /// waiting: `target.read_image_after(gpu, slot, Some(index))` takes the image. The queue
    /// runs submissions in order, so the next frame may be submitted (into another slot)
    /// before this one is read.
    #[allow(clippy::too_many_arguments)]
    pub fn submit_image(
        &self,
        gpu: &Gpu,
        target: &OffscreenTarget,
        slot: usize,
        fat: &Fat,
        values: &FapValues,
        camera: &Camera,
        background: [f32; 3],
    ) -> wgpu::SubmissionIndex {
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
        target.encode_copy_to(&mut encoder, slot);
        gpu.queue.submit([encoder.finish()])
    }
}
