//! `faplay bench player`'s per-pass table: where one frame's time goes. Each pass is submitted
//! alone and waited for, timed on the CPU (split submissions). On a CPU adapter the passes are
//! CPU work on the same cores, so a lone submission's wall time is their cost; timestamp
//! queries would leave out the driver's own work (lavapipe records and bins draws on its
//! queue thread), and this way reads the same on every adapter.

use super::bench_player::BenchError;
use faplay::fat::{FapValues, FatCsr, mesh_transforms};
use faplay::gpu::{
    Camera, CpuDeformer, DeformOn, Gpu, HeadPipeline, OFFSCREEN_FORMAT, OffscreenTarget,
};
use faplay::rig::Rig;
use std::time::{Duration, Instant};

/// Mean milliseconds per frame of each pass, alone.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PassTimes {
    /// Frames the means are over.
    pub frames: usize,
    /// FAP upload + the deformation compute pass.
    pub deform_gpu_ms: f64,
    /// The normals compute pass.
    pub normals_gpu_ms: f64,
    /// Deformation and normals on the CPU (`CpuDeformer`, all cores) + their upload.
    pub deform_cpu_ms: f64,
    /// Clear, vertex and fragment work into the MSAA target (samples stored).
    pub draw_ms: f64,
    /// The same draw into a [`TINY`]² target: every vertex shaded and every triangle set up
    /// and binned, next to no pixel shaded; the rest of `draw_ms` is per-pixel work.
    pub draw_tiny_ms: f64,
    /// The MSAA resolve alone.
    pub resolve_ms: f64,
    /// The resolved image into the readback buffer.
    pub copy_ms: f64,
    /// Mapping the readback buffer and taking the rows out.
    pub map_ms: f64,
    /// An empty submission and its wait: the fixed cost each pass above includes.
    pub wait_ms: f64,
    /// A whole frame in one submission with deformation on the GPU, read back.
    pub frame_gpu_deform_ms: f64,
    /// The same with deformation on the CPU.
    pub frame_cpu_deform_ms: f64,
}

/// The side of the target that isolates per-vertex and per-triangle work.
pub const TINY: u32 = 16;

/// Times each pass of `rig` at `size` over `values` (the first `warmup` untimed),
/// stopping early past `budget` once one frame is timed.
pub fn measure_passes(
    gpu: &Gpu,
    rig: &Rig,
    values: &[FapValues],
    warmup: usize,
    size: (u32, u32),
    background: [f32; 3],
    budget: Duration,
) -> Result<PassTimes, BenchError> {
    let (head, fat) = (&rig.head, &rig.fat);
    let make = |on| {
        HeadPipeline::culling(
            gpu,
            head,
            fat,
            OFFSCREEN_FORMAT,
            Default::default(),
            on,
            rig.culling(),
        )
    };
    let (on_gpu, on_cpu) = (make(DeformOn::Gpu)?, make(DeformOn::Cpu)?);
    let cpu = CpuDeformer::new(head, FatCsr::build(head, fat));
    let target = OffscreenTarget::try_new(gpu, size.0, size.1)?;
    let tiny = OffscreenTarget::try_new(gpu, TINY, TINY)?;
    let camera = Camera::framing(head, Some(&rig.feature_points));
    let (color, _, depth) = target.views();
    let (tiny_color, _, tiny_depth) = tiny.views();
    let encoder = || gpu.device.create_command_encoder(&Default::default());
    // Submits what `record` encodes and waits; returns the milliseconds.
    let timed = |record: &dyn Fn(&mut wgpu::CommandEncoder)| -> Result<f64, BenchError> {
        let start = Instant::now();
        let mut e = encoder();
        record(&mut e);
        gpu.queue.submit([e.finish()]);
        gpu.wait()?;
        Ok(start.elapsed().as_secs_f64() * 1e3)
    };
    let mut sums = [0f64; 11];
    let mut frames = 0;
    let began = Instant::now();
    for (k, v) in values.iter().enumerate() {
        if frames > 0 && began.elapsed() > budget {
            break;
        }
        let transforms = mesh_transforms(fat, head.meshes.len(), v);
        let d = &on_gpu.deformer;
        let t = [
            timed(&|e| {
                d.set_frame(gpu, v, &transforms);
                d.encode_deform_pass(e, None);
            })?,
            timed(&|e| d.encode_normals_pass(e))?,
            timed(&|_| cpu.upload(gpu, d, v, &transforms))?,
            timed(&|e| {
                on_gpu
                    .renderer
                    .set_camera(gpu, &on_gpu.draw, &camera, target.aspect());
                on_gpu
                    .renderer
                    .encode_draw(e, &on_gpu.draw, color, None, depth, background);
            })?,
            timed(&|e| {
                // The camera as set for the full-size draw: the same triangles face it.
                on_gpu.renderer.encode_draw(
                    e,
                    &on_gpu.draw,
                    tiny_color,
                    None,
                    tiny_depth,
                    background,
                );
            })?,
            timed(&|e| target.encode_resolve(e))?,
            timed(&|e| target.encode_copy(e))?,
            {
                let start = Instant::now();
                std::hint::black_box(target.read_image(gpu)?);
                start.elapsed().as_secs_f64() * 1e3
            },
            timed(&|_| {})?,
            {
                let start = Instant::now();
                on_gpu.render_image(gpu, &target, fat, v, &camera, background)?;
                start.elapsed().as_secs_f64() * 1e3
            },
            {
                let start = Instant::now();
                on_cpu.render_image(gpu, &target, fat, v, &camera, background)?;
                start.elapsed().as_secs_f64() * 1e3
            },
        ];
        if k >= warmup {
            sums.iter_mut().zip(t).for_each(|(s, t)| *s += t);
            frames += 1;
        }
    }
    let m = sums.map(|s| s / frames.max(1) as f64);
    Ok(PassTimes {
        frames,
        deform_gpu_ms: m[0],
        normals_gpu_ms: m[1],
        deform_cpu_ms: m[2],
        draw_ms: m[3],
        draw_tiny_ms: m[4],
        resolve_ms: m[5],
        copy_ms: m[6],
        map_ms: m[7],
        wait_ms: m[8],
        frame_gpu_deform_ms: m[9],
        frame_cpu_deform_ms: m[10],
    })
}
