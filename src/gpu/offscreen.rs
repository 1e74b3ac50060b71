//! An offscreen render target (MSAA colour, resolve, depth) and its padded readbacks.

use super::context::{Gpu, GpuError};
use super::readback::read_buffer_after;
use super::renderer::{DEPTH_FORMAT, SAMPLE_COUNT};

/// The offscreen colour format: bytes sRGB-encoded by the face shader (`ENCODE_SRGB`), not by
/// the target. NOTE: into an sRGB target, lavapipe converts on every sample store (four per
/// pixel at MSAA 4×) and back again to resolve; `bench player` (release, 2026-12-22, back to
/// back) gave Song 33.3–34.7 → 42.6 frames/s in flight, its draw 27.7 → 23.5 ms and the resolve
/// 3.9–4.3 → 1.8 ms. The cost: the resolve averages encoded values, not linear ones, so
/// silhouette pixels between a light and a dark surface come out a little darker (in the
/// posed goldens ~1 % of pixels differ by more than 1/255, ~0.4 % by more than 12/255, all
/// along silhouettes).
pub const OFFSCREEN_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

/// Textures of one image size, reused frame after frame.
pub struct OffscreenTarget {
    pub width: u32,
    pub height: u32,
    msaa: wgpu::TextureView,
    resolve: wgpu::Texture,
    resolve_view: wgpu::TextureView,
    depth: wgpu::TextureView,
    /// One per frame in flight ([`FRAMES_IN_FLIGHT`]): frame k + 1 draws into the same
    /// textures while frame k's bytes wait in their buffer to be mapped.
    readback: Vec<wgpu::Buffer>,
    padded_row: u32,
}

/// Readback buffers per target: frames that may be submitted before the oldest is read.
pub const FRAMES_IN_FLIGHT: usize = 2;

impl OffscreenTarget {
    /// [`OffscreenTarget::new`] checked: the size against the device's limits, the
    /// allocation (an MSAA colour and depth target of `--size` 8192×8192 is 2 GiB) inside
    /// error scopes, so a GPU without the memory gives an error instead of a panic.
    pub fn try_new(gpu: &Gpu, width: u32, height: u32) -> Result<OffscreenTarget, GpuError> {
        let what = format!("the {width}×{height} offscreen image");
        let limit = gpu.device.limits().max_texture_dimension_2d;
        if width.max(height) > limit {
            return Err(GpuError::TextureTooLarge {
                what,
                size: width.max(height),
                limit,
            });
        }
        let padded_row = (4 * width as u64).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT as u64)
            * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT as u64;
        gpu.check_buffer_size(&format!("{what}'s readback"), padded_row * height as u64)?;
        gpu.scoped(&what, || Self::new(gpu, width, height))
    }

    pub fn new(gpu: &Gpu, width: u32, height: u32) -> OffscreenTarget {
        Self::with_format(gpu, width, height, OFFSCREEN_FORMAT)
    }

    /// A target of another 8-bit RGBA `format` than [`OFFSCREEN_FORMAT`] (the sRGB one, to
    /// check that both give the same image); draw into it with a pipeline of that format.
    pub fn with_format(
        gpu: &Gpu,
        width: u32,
        height: u32,
        format: wgpu::TextureFormat,
    ) -> OffscreenTarget {
        assert!(
            matches!(
                format,
                wgpu::TextureFormat::Rgba8Unorm | wgpu::TextureFormat::Rgba8UnormSrgb
            ),
            "readback takes 4-byte RGBA pixels"
        );
        let size = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        let texture = |label, format, samples, usage| {
            gpu.device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size,
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let attach = wgpu::TextureUsages::RENDER_ATTACHMENT;
        let msaa = texture("OffscreenTarget::msaa", format, SAMPLE_COUNT, attach)
            .create_view(&Default::default());
        let resolve = texture(
            "OffscreenTarget::resolve",
            format,
            1,
            attach | wgpu::TextureUsages::COPY_SRC,
        );
        let resolve_view = resolve.create_view(&Default::default());
        let depth = texture("OffscreenTarget::depth", DEPTH_FORMAT, SAMPLE_COUNT, attach)
            .create_view(&Default::default());
        // copy_texture_to_buffer needs rows padded to 256 bytes.
        let padded_row = (4 * width).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
            * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let readback = (0..FRAMES_IN_FLIGHT)
            .map(|_| {
                gpu.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("OffscreenTarget::readback"),
                    size: padded_row as u64 * height as u64,
                    usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                })
            })
            .collect();
        OffscreenTarget {
            width,
            height,
            msaa,
            resolve,
            resolve_view,
            depth,
            readback,
            padded_row,
        }
    }

    pub fn views(&self) -> (&wgpu::TextureView, &wgpu::TextureView, &wgpu::TextureView) {
        (&self.msaa, &self.resolve_view, &self.depth)
    }

    pub fn aspect(&self) -> f32 {
        self.width as f32 / self.height as f32
    }

    /// Records a pass that only resolves the stored MSAA samples into the resolved image
    /// (after `Renderer::encode_draw` without a resolve target).
    pub fn encode_resolve(&self, encoder: &mut wgpu::CommandEncoder) {
        drop(encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("OffscreenTarget::resolve_pass"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &self.msaa,
                depth_slice: None,
                resolve_target: Some(&self.resolve_view),
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Load,
                    store: wgpu::StoreOp::Discard,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        }));
    }

    /// Records the copy of the resolved image into the (first) readback buffer.
    pub fn encode_copy(&self, encoder: &mut wgpu::CommandEncoder) {
        self.encode_copy_to(encoder, 0);
    }

    /// Records the copy of the resolved image into readback buffer `slot`
    /// (0..[`FRAMES_IN_FLIGHT`]).
    pub fn encode_copy_to(&self, encoder: &mut wgpu::CommandEncoder, slot: usize) {
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.resolve,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.readback[slot],
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded_row),
                    rows_per_image: Some(self.height),
                },
            },
            wgpu::Extent3d {
                width: self.width,
                height: self.height,
                depth_or_array_layers: 1,
            },
        );
    }

    /// Waits for the GPU and returns the image (sRGB RGBA8), row padding removed.
    pub fn read_image(&self, gpu: &Gpu) -> Result<image::RgbaImage, GpuError> {
        self.read_image_after(gpu, 0, None)
    }

    /// The image in readback buffer `slot`, once `submission` (the one that copied it
    /// there) is done; frames submitted after it may still be drawing.
    pub fn read_image_after(
        &self,
        gpu: &Gpu,
        slot: usize,
        submission: Option<wgpu::SubmissionIndex>,
    ) -> Result<image::RgbaImage, GpuError> {
        let data = read_buffer_after(gpu, &self.readback[slot], submission)?;
        let row = 4 * self.width as usize;
        let mut pixels = Vec::with_capacity(row * self.height as usize);
        for y in 0..self.height as usize {
            let start = y * self.padded_row as usize;
            pixels.extend_from_slice(&data[start..start + row]);
        }
        image::RgbaImage::from_raw(self.width, self.height, pixels)
            .ok_or_else(|| GpuError::Readback("image size".into()))
    }
}
