//! `faplay bench player`: GPU deformation, render + readback, PNG encoding and the CPU pose, timed for
//! the bundled Song head and a subdivided dense copy of it.

use super::pose_threads::pose_threads;
use super::subdivide_head::subdivide_rig;
use super::table::{BenchReport, GpuTiming, HeadResult, core_count, cpu_model};
use faplay::fap::{FapError, MaskedPolicy, Timeline, decode_all};
use faplay::fat::{FapValues, FatCsr, mesh_transforms, pose};
use faplay::gpu::{Camera, Culling, Gpu, GpuError, HeadPipeline, OffscreenTarget, read_buffer};
use faplay::rig::{Rig, RigError, song};
use std::time::{Duration, Instant};

/// The stream that drives the frames, shipped with faplay (fap_streams/xface, zlib licence).
const STREAM_NAME: &str = "fap_streams/xface/joy.fap";
const STREAM: &[u8] = include_bytes!("../fap_streams/xface/joy.fap");

/// Frames rendered before timing starts (pipelines, caches, lazy allocations).
pub const WARMUP_FRAMES: usize = 5;

/// Warm-up frames of the per-pass and PNG-sink measurements, which follow the whole frames.
const EXTRA_WARMUP: usize = 2;

/// A head's render + readback loop stops early once it has run this long (warm-up included)
/// and timed at least [`MIN_RENDER_FRAMES`]: the dense head takes seconds per frame on
/// lavapipe, and the whole bench should stay near a minute there.
pub const RENDER_BUDGET: Duration = Duration::from_secs(30);
pub const MIN_RENDER_FRAMES: usize = 3;

/// Background of the rendered frames (the CLI's default, `30343b`).
const BACKGROUND: [f32; 3] = [
    0x30 as f32 / 255.0,
    0x34 as f32 / 255.0,
    0x3b as f32 / 255.0,
];

/// What to measure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BenchOptions {
    /// Timed frames per head (after [`WARMUP_FRAMES`]).
    pub frames: usize,
    /// Image size of the render + readback measurement.
    pub size: (u32, u32),
    /// The dense head is Song subdivided until it has at least this many vertices.
    pub dense_min_vertices: usize,
    /// How long the socket load section runs (`--socket-load` alone runs 30 s).
    pub socket_load: Duration,
}

impl Default for BenchOptions {
    fn default() -> Self {
        BenchOptions {
            frames: 60,
            size: (512, 512),
            dense_min_vertices: 250_000,
            socket_load: Duration::from_secs(10),
        }
    }
}

impl BenchOptions {
    /// A smoke test for CI: a few small frames and a lighter dense head.
    pub fn quick() -> Self {
        BenchOptions {
            frames: 3,
            size: (128, 128),
            dense_min_vertices: 30_000,
            socket_load: Duration::from_secs(2),
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    #[error(transparent)]
    Rig(#[from] RigError),
    #[error(transparent)]
    Gpu(#[from] GpuError),
    #[error(transparent)]
    Stream(#[from] FapError),
    #[error("PNG encoding failed: {0}")]
    Png(String),
    #[error("bench options: {0}")]
    Options(String),
    #[error(transparent)]
    Live(#[from] faplay::player::PlayerError),
    #[error(transparent)]
    Socket(#[from] faplay::player::SocketError),
    #[error("socket load: {0} requirements failed (see the table above)")]
    SocketLoad(usize),
    #[error("soak: {0} bounds failed (see the report above)")]
    Soak(usize),
}

impl faplay::exit::ExitCode for BenchError {
    fn exit_code(&self) -> i32 {
        use faplay::exit;
        match self {
            BenchError::Rig(e) => e.exit_code(),
            BenchError::Gpu(e) => e.exit_code(),
            BenchError::Live(e) => e.exit_code(),
            BenchError::Socket(e) => e.exit_code(),
            // A benchmark's inputs: its streams, models and options.
            BenchError::Stream(_) | BenchError::Options(_) => exit::INPUT,
            BenchError::Png(_) => exit::OUTPUT,
            BenchError::SocketLoad(_) | BenchError::Soak(_) => exit::NETWORK,
        }
    }
}

/// Measures the bundled Song head and a dense head made from it (see [`BenchReport`]).
pub fn run_bench(gpu: &Gpu, options: &BenchOptions) -> Result<BenchReport, BenchError> {
    let (w, h) = options.size;
    let max = gpu.device.limits().max_texture_dimension_2d;
    if options.frames == 0 {
        return Err(BenchError::Options("frames must be at least 1".into()));
    }
    if w == 0 || h == 0 || w > max || h > max {
        return Err(BenchError::Options(format!(
            "size {w}×{h}: each side must be 1..={max} on this GPU"
        )));
    }
    let stream = decode_all(STREAM, STREAM_NAME)?;
    let timeline = Timeline::new(&stream, MaskedPolicy::Hold, true, None);
    let values = frame_values(&timeline, WARMUP_FRAMES + options.frames);

    let mut song = song(Default::default())?;
    // Tested for its own backs, timed like the others (`render` caches the answer).
    let mut dense = subdivide_rig(&song, options.dense_min_vertices);
    let dense_backs_s = with_hidden_backs(&mut dense);
    let song_backs_s = with_hidden_backs(&mut song);
    let mut ict = ict_cloned()?;
    let ict_backs_s = with_hidden_backs(&mut ict);
    let ict_values = every_fap_values(WARMUP_FRAMES + options.frames);
    // Then what the bench's one camera never sees, as `render` culls it.
    let dense_view = with_view_culling(&mut dense, &values);
    let song_view = with_view_culling(&mut song, &values);
    // The same head playing the bundled stream, as a user renders one (every-FAP values turn
    // it up to 45°, joy.fap a few degrees).
    let mut ict_joy = ict.clone();
    let ict_view = with_view_culling(&mut ict, &ict_values);
    let ict_joy_view = with_view_culling(&mut ict_joy, &values);
    let levels = levels(&song, &dense);
    let threads = core_count();
    let timing = if gpu
        .device
        .features()
        .contains(wgpu::Features::TIMESTAMP_QUERY)
    {
        GpuTiming::TimestampQueries
    } else {
        GpuTiming::WallClock
    };
    let heads = vec![
        measure_head(
            gpu,
            "Song (bundled)",
            &song,
            &values,
            options,
            timing,
            threads,
            Some(song_backs_s),
            song_view,
        )?,
        measure_head(
            gpu,
            &format!("Song subdivided {levels}×"),
            &dense,
            &values,
            options,
            timing,
            threads,
            Some(dense_backs_s),
            dense_view,
        )?,
        measure_head(
            gpu,
            "ICT-FaceKit cloned from Song, every FAP active",
            &ict,
            &ict_values,
            options,
            timing,
            threads,
            Some(ict_backs_s),
            ict_view,
        )?,
        measure_head(
            gpu,
            "ICT-FaceKit cloned from Song, joy.fap",
            &ict_joy,
            &values,
            options,
            timing,
            threads,
            Some(ict_backs_s),
            ict_joy_view,
        )?,
    ];
    Ok(BenchReport {
        adapter: gpu.adapter_name(),
        cpu_model: cpu_model(),
        cores: core_count(),
        threads,
        gpu_timing: timing,
        size: options.size,
        frames: options.frames,
        warmup: WARMUP_FRAMES,
        stream: STREAM_NAME.rsplit('/').next().unwrap_or(STREAM_NAME).into(),
        heads,
    })
}

/// Finds which backs `rig` may cull, uncached (`render` caches it), and returns the seconds it
/// took.
fn with_hidden_backs(rig: &mut Rig) -> f64 {
    let start = Instant::now();
    faplay::rig::find_hidden_backs(rig, None, &faplay::progress::no_progress);
    start.elapsed().as_secs_f64()
}

/// What [`with_view_culling`] replaced: the answer for every viewer, and the view's test.
struct ViewCulling {
    any_view: Vec<Vec<bool>>,
    eyes: usize,
    seconds: f64,
}

/// Sets `rig.hidden_backs` to the backs the bench's camera never sees while playing `values`
/// and `rig.unseen` to the triangles it sees from neither side (`render`'s culling:
/// `rig::backs_hidden_from_eyes`, `rig::unseen_from_eyes`, uncached), returning the answer for
/// every viewer it replaced; `None`, leaving that answer, where the view cannot be culled for
/// (`rig::NoViewCulling`), as `render` does then.
fn with_view_culling(rig: &mut Rig, values: &[FapValues]) -> Option<ViewCulling> {
    let start = Instant::now();
    let camera = Camera::framing(&rig.head, Some(&rig.feature_points));
    let eyes = faplay::rig::camera_eyes(
        &rig.fat,
        rig.head.meshes.len(),
        camera.eye(),
        camera.target,
        values,
    )
    .ok()?;
    let extra = faplay::rig::stream_poses(values);
    let (view, _) = faplay::rig::backs_hidden_from_eyes(
        rig,
        &eyes,
        &extra,
        None,
        &faplay::progress::no_progress,
    );
    let (unseen, _) = faplay::rig::unseen_from_eyes(
        rig,
        &eyes,
        &extra,
        &view,
        None,
        &faplay::progress::no_progress,
    );
    rig.unseen = Some(unseen);
    let any_view = rig.hidden_backs.replace(view)?;
    Some(ViewCulling {
        any_view,
        eyes: eyes.len(),
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// Subdivision levels between `a` and its subdivided copy `b` (triangles × 4 per level).
fn levels(a: &Rig, b: &Rig) -> u32 {
    let (t0, t1) = (a.head.triangle_count().max(1), b.head.triangle_count());
    (0..16).find(|&l| t0 << (2 * l) >= t1).unwrap_or(16)
}

/// `n` frames of the stream at its own rate, looping, so every frame's values differ from the
/// last one's.
fn frame_values(timeline: &Timeline, n: usize) -> Vec<FapValues> {
    let fps = timeline.fps() as f64;
    let duration = timeline.duration();
    (0..n)
        .map(|k| {
            let t = k as f64 / fps;
            timeline.sample(if duration > 0.0 { t % duration } else { 0.0 })
        })
        .collect()
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

#[allow(clippy::too_many_arguments)]
fn measure_head(
    gpu: &Gpu,
    name: &str,
    rig: &Rig,
    values: &[FapValues],
    options: &BenchOptions,
    timing: GpuTiming,
    threads: usize,
    hidden_backs_s: Option<f64>,
    view: Option<ViewCulling>,
) -> Result<HeadResult, BenchError> {
    let (head, fat) = (&rig.head, &rig.fat);
    let backs = rig.hidden_backs.as_deref();
    let csr = FatCsr::build(head, fat);
    let fat_entries = csr
        .entries
        .iter()
        .filter(|e| {
            let d0 = e.displacement_start as usize;
            csr.displacements[d0..=d0 + e.border_count as usize]
                .iter()
                .any(|d| d.iter().any(|&x| x != 0.0))
        })
        .count();
    let pipeline = HeadPipeline::offscreen_for(gpu, head, fat, rig.culling())?;
    let (timed, warm) = (&values[WARMUP_FRAMES..], &values[..WARMUP_FRAMES]);

    // GPU deformation alone.
    let (gpu_deform_ms, gpu_deform_pass_ms) = match timing {
        GpuTiming::TimestampQueries => {
            let (both, pass) = deform_timestamps(gpu, &pipeline, rig, values)?;
            (both, Some(pass))
        }
        GpuTiming::WallClock => (deform_wall_clock(gpu, &pipeline, rig, warm, timed)?, None),
    };
    let gpu_deform_wall_ms = match timing {
        GpuTiming::WallClock => gpu_deform_ms,
        GpuTiming::TimestampQueries => deform_wall_clock(gpu, &pipeline, rig, warm, timed)?,
    };

    // Whole frames: upload, deform, draw, resolve, copy, map back; then PNG, timed apart.
    let target = OffscreenTarget::new(gpu, options.size.0, options.size.1);
    let camera = Camera::framing(head, Some(&rig.feature_points));
    let (mut frame, mut png) = (Vec::new(), Vec::new());
    let began = Instant::now();
    for (k, v) in values.iter().enumerate() {
        if frame.len() >= MIN_RENDER_FRAMES.min(timed.len()) && began.elapsed() >= RENDER_BUDGET {
            break;
        }
        let start = Instant::now();
        let image = pipeline.render_image(gpu, &target, fat, v, &camera, BACKGROUND)?;
        let rendered = start.elapsed();
        let start = Instant::now();
        let mut bytes = Vec::new();
        faplay::player::encode_png(&image, &mut bytes)
            .map_err(|e| BenchError::Png(e.to_string()))?;
        let encoded = start.elapsed();
        if k >= WARMUP_FRAMES {
            frame.push(ms(rendered));
            png.push(ms(encoded));
        }
    }

    // As many frames as the whole-frame loop timed, after fewer warm-ups: the shaders are
    // compiled by now, and the dense head takes seconds a frame.
    let again = &values[WARMUP_FRAMES - EXTRA_WARMUP..WARMUP_FRAMES + frame.len()];
    let passes = super::bench_passes::measure_passes(
        gpu,
        rig,
        again,
        EXTRA_WARMUP,
        options.size,
        BACKGROUND,
        RENDER_BUDGET,
    )?;
    let in_flight = sink_run(gpu, rig, rig.culling(), again, options, false)?;
    let png_sink = sink_run(gpu, rig, rig.culling(), again, options, true)?;
    let (in_flight_fps, png_sink_fps) = (in_flight.fps, png_sink.fps);
    // Back to back with the same frames: every open mesh two-sided, as before the test.
    let two_sided_fps = match backs {
        Some(_) => Some(sink_run(gpu, rig, Culling::default(), again, options, false)?.fps),
        None => None,
    };
    // And with what every viewer misses only, where the view's culling replaced it.
    let any_view_fps = match &view {
        Some(v) => {
            let culling = Culling::backs(Some(&v.any_view));
            Some(sink_run(gpu, rig, culling, again, options, false)?.fps)
        }
        None => None,
    };
    // And drawing every triangle, the backs still culled for this camera.
    let all_drawn_fps = match &rig.unseen {
        Some(_) => Some(sink_run(gpu, rig, Culling::backs(backs), again, options, false)?.fps),
        None => None,
    };
    let unseen_share = rig.unseen.as_ref().map(|u| {
        let left_out = u.iter().flatten().filter(|&&h| h).count();
        left_out as f64 / head.triangle_count().max(1) as f64
    });
    let share = |b: &[Vec<bool>]| {
        let culled = b.iter().flatten().filter(|&&h| h).count();
        culled as f64 / head.triangle_count().max(1) as f64
    };
    let culled_share = backs.map(share);
    let any_view_share = view.as_ref().map(|v| share(&v.any_view)).or(culled_share);

    // The CPU reference, one thread and all of them.
    let cpu = |f: &dyn Fn(&FapValues)| {
        warm.iter().for_each(f);
        let start = Instant::now();
        timed.iter().for_each(f);
        ms(start.elapsed()) / timed.len() as f64
    };
    let cpu_deform_ms = cpu(&|v| {
        std::hint::black_box(pose(head, fat, &csr, v));
    });
    let cpu_deform_threads_ms = cpu(&|v| {
        std::hint::black_box(pose_threads(head, fat, &csr, v, threads));
    });

    Ok(HeadResult {
        name: name.to_string(),
        vertices: head.vertex_count(),
        triangles: head.triangle_count(),
        fat_entries,
        gpu_deform_ms,
        gpu_deform_pass_ms,
        gpu_deform_wall_ms,
        render_frames: frame.len(),
        frame_ms: mean(&frame),
        png_ms: mean(&png),
        cpu_deform_ms,
        cpu_deform_threads_ms,
        passes,
        in_flight_fps,
        in_flight_cpu_ms: in_flight.cpu_ms,
        png_sink_fps,
        png_sink_cpu_ms: png_sink.cpu_ms,
        two_sided_fps,
        culled_share,
        hidden_backs_s,
        any_view_fps,
        any_view_share,
        view_eyes: view.as_ref().map(|v| v.eyes),
        view_backs_s: view.as_ref().map(|v| v.seconds),
        all_drawn_fps,
        unseen_share,
    })
}

/// What [`sink_run`] measured.
struct SinkRun {
    fps: f64,
    /// The whole process's CPU time per frame (every thread: llvmpipe's, the PNG writers'),
    /// ms; `None` where the system does not say.
    cpu_ms: Option<f64>,
}

/// The process's CPU time so far, user + system, every thread (those that ended too), in
/// seconds: POSIX's `CLOCK_PROCESS_CPUTIME_ID`; `None` where there is none.
fn process_cpu_s() -> Option<f64> {
    #[cfg(unix)]
    {
        let mut t = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: `t` is a valid, writable timespec for the call's duration.
        let ok = unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut t) } == 0;
        ok.then(|| t.tv_sec as f64 + 1e-9 * t.tv_nsec as f64)
    }
    #[cfg(not(unix))]
    None
}

/// Frames per second, and the process's CPU time per frame over the same span, of `render`'s
/// own path drawing what `culling` says: the offscreen renderer with frames in flight as the
/// player loop keeps them (frame k + 1 submitted before frame k is taken), into a [`PngSink`]
/// writing a scratch folder (removed after) when `pngs`, else into none; from the first frame
/// until every file is written, the first [`EXTRA_WARMUP`] rendered untimed.
fn sink_run(
    gpu: &Gpu,
    rig: &Rig,
    culling: Culling<'_>,
    values: &[FapValues],
    options: &BenchOptions,
    pngs: bool,
) -> Result<SinkRun, BenchError> {
    use faplay::player::{FrameRenderer, FrameSink, OffscreenRenderer, PngSink, RenderSettings};
    let settings = RenderSettings {
        width: options.size.0,
        height: options.size.1,
        camera: Camera::framing(&rig.head, Some(&rig.feature_points)),
        background: BACKGROUND,
    };
    let mut renderer = OffscreenRenderer::culling(gpu, &rig.head, &rig.fat, culling, settings)?;
    let dir = std::env::temp_dir().join(format!("faplay-bench-png-{}", std::process::id()));
    let png = |e: faplay::player::SinkError| BenchError::Png(e.to_string());
    let mut sink = match pngs {
        true => Some(Box::new(
            PngSink::create(&dir, PngSink::default_workers()).map_err(png)?,
        )),
        false => None,
    };
    let (warm, timed) = values.split_at(EXTRA_WARMUP.min(values.len()));
    let mut in_flight = renderer.in_flight();
    for v in warm {
        in_flight.submit(v)?;
        in_flight.take()?;
    }
    let start = Instant::now();
    let cpu_start = process_cpu_s();
    let mut push = |k: usize, image: image::RgbaImage| match sink.as_mut() {
        Some(sink) => sink.push(k, &std::sync::Arc::new(image)).map_err(png),
        None => Ok(()),
    };
    for (k, v) in timed.iter().enumerate() {
        in_flight.submit(v)?;
        if k >= 1 {
            push(k - 1, in_flight.take()?)?;
        }
    }
    if !timed.is_empty() {
        push(timed.len() - 1, in_flight.take()?)?;
    }
    let finished = match sink {
        Some(sink) => sink.finish(true).map_err(png),
        None => Ok(()),
    };
    let elapsed = start.elapsed().as_secs_f64();
    let cpu = process_cpu_s().zip(cpu_start).map(|(b, a)| b - a);
    let _ = std::fs::remove_dir_all(&dir);
    finished?;
    let frames = timed.len().max(1) as f64;
    Ok(SinkRun {
        fps: timed.len() as f64 / elapsed,
        cpu_ms: cpu.map(|c| 1e3 * c / frames),
    })
}

/// Mean GPU time of (deformation + normals, deformation pass alone) over the timed frames:
/// timestamps 0 and 1 around the deformation pass (the deformer writes them), 2 at the end of
/// an empty pass recorded after the normals pass.
fn deform_timestamps(
    gpu: &Gpu,
    pipeline: &HeadPipeline,
    rig: &Rig,
    values: &[FapValues],
) -> Result<(f64, f64), BenchError> {
    let device = &gpu.device;
    let queries = device.create_query_set(&wgpu::QuerySetDescriptor {
        label: Some("bench::timestamps"),
        ty: wgpu::QueryType::Timestamp,
        count: 3,
    });
    let bytes = 3 * size_of::<u64>() as u64;
    let resolve = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("bench::timestamp_resolve"),
        size: bytes,
        usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let staging = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("bench::timestamp_staging"),
        size: bytes,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let period_ns = gpu.queue.get_timestamp_period() as f64;
    let (mut both, mut pass) = (Vec::new(), Vec::new());
    for (k, v) in values.iter().enumerate() {
        let transforms = mesh_transforms(&rig.fat, rig.head.meshes.len(), v);
        pipeline.deformer.set_frame(gpu, v, &transforms);
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("bench::deform_timestamps"),
        });
        pipeline
            .deformer
            .encode_passes(&mut encoder, Some(&queries));
        drop(encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("bench::end_timestamp"),
            timestamp_writes: Some(wgpu::ComputePassTimestampWrites {
                query_set: &queries,
                beginning_of_pass_write_index: None,
                end_of_pass_write_index: Some(2),
            }),
        }));
        encoder.resolve_query_set(&queries, 0..3, &resolve, 0);
        encoder.copy_buffer_to_buffer(&resolve, 0, &staging, 0, bytes);
        gpu.queue.submit([encoder.finish()]);
        let data = read_buffer(gpu, &staging)?;
        let t: &[u64] = bytemuck::cast_slice(&data);
        if k >= WARMUP_FRAMES {
            let span = |a: u64, b: u64| b.saturating_sub(a) as f64 * period_ns * 1e-6;
            both.push(span(t[0], t[2]));
            pass.push(span(t[0], t[1]));
        }
    }
    Ok((mean(&both), mean(&pass)))
}

/// Mean wall-clock time of deformation + normals: every timed frame submitted, then one wait.
fn deform_wall_clock(
    gpu: &Gpu,
    pipeline: &HeadPipeline,
    rig: &Rig,
    warm: &[FapValues],
    timed: &[FapValues],
) -> Result<f64, BenchError> {
    let submit = |v: &FapValues| {
        let transforms = mesh_transforms(&rig.fat, rig.head.meshes.len(), v);
        pipeline.deformer.set_frame(gpu, v, &transforms);
        let mut encoder = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("bench::deform_wall_clock"),
            });
        pipeline.deformer.encode(&mut encoder);
        gpu.queue.submit([encoder.finish()]);
    };
    warm.iter().for_each(submit);
    gpu.wait()?;
    let start = Instant::now();
    timed.iter().for_each(submit);
    gpu.wait()?;
    Ok(ms(start.elapsed()) / timed.len() as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bundled_stream_gives_changing_values_for_every_frame() {
        let stream = decode_all(STREAM, STREAM_NAME).unwrap();
        let timeline = Timeline::new(&stream, MaskedPolicy::Hold, true, None);
        let v = frame_values(&timeline, 200);
        assert_eq!(v.len(), 200);
        let changed = v.windows(2).filter(|w| w[0] != w[1]).count();
        assert!(changed > 150, "{changed} of 199 frames change");
        assert!(v.iter().any(|f| f.iter().any(|&x| x != 0.0)));
    }

    #[test]
    fn the_process_cpu_time_grows_with_work() {
        let Some(before) = process_cpu_s() else {
            assert!(!cfg!(unix), "no process CPU clock on a unix");
            return;
        };
        // 20 ms of this thread's work, however long a loaded machine takes to give it.
        let start = Instant::now();
        let mut x = 0u64;
        while process_cpu_s().unwrap() - before < 0.02 {
            assert!(
                start.elapsed() < Duration::from_secs(20),
                "the clock did not move"
            );
            x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
        }
    }
}

/// The shipped ICT-FaceKit head (26,719 vertices) with FATs cloned from Song at load time, as
/// a user's own head plays (read from the checkout faplay was built in).
fn ict_cloned() -> Result<Rig, BenchError> {
    let request = faplay::rig::RigRequest {
        head: Some(
            concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/assets/ict-facekit/generic_neutral_mesh.obj"
            )
            .into(),
        ),
        ..Default::default()
    };
    Ok(faplay::rig::load_rig(
        &request,
        &faplay::progress::no_progress,
    )?)
}

/// `n` frames in which every low-level FAP (3-68) is non-zero and changes every frame: each
/// swings at its own rate through a quarter of its default coding range, so no table is
/// skipped (the three.js comparison in the issue drives 66 morph targets at once).
fn every_fap_values(n: usize) -> Vec<FapValues> {
    (0..n)
        .map(|k| {
            let mut v: FapValues = [0.0; faplay::mpeg4::NUM_CHANNELS];
            for (i, x) in v
                .iter_mut()
                .enumerate()
                .take(faplay::mpeg4::NUM_FAPS)
                .skip(2)
            {
                let range = faplay::mpeg4::CODING_RANGE[i];
                let phase = 0.37 * k as f32 + 0.61 * i as f32;
                // NOTE: 0.1 keeps the swing off zero, so the evaluator skips no entry.
                *x = 0.25 * range * (0.1 + 0.9 * phase.sin().abs());
            }
            v
        })
        .collect()
}
