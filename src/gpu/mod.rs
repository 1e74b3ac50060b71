//! GPU: device, sparse-FAT deformer, renderer, offscreen readback.
mod camera;
mod context;
mod deform_cpu;
mod deformer;
mod head_pipeline;
mod offscreen;
mod readback;
mod renderer;

pub use camera::{Camera, View};
pub use context::{Gpu, GpuError};
pub use deform_cpu::CpuDeformer;
pub use deformer::{Deformer, DeformerOptions};
pub use head_pipeline::{DeformOn, HeadPipeline};
pub use offscreen::{FRAMES_IN_FLIGHT, OFFSCREEN_FORMAT, OffscreenTarget};
pub use readback::read_buffer;
pub use renderer::{Culling, DEPTH_FORMAT, HeadDraw, Renderer, SAMPLE_COUNT};
