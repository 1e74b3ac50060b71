//! The benchmark's results and their plain-text table.

use faplay::gpu::FRAMES_IN_FLIGHT;
use std::fmt;

/// Frames per second the bundled head must reach (render + readback) to pass.
pub const TARGET_FPS: f64 = 60.0;

/// How the GPU deformation was timed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GpuTiming {
    /// `Features::TIMESTAMP_QUERY`: GPU time between timestamps around the passes.
    TimestampQueries,
    /// No timestamps: wall clock over many submits and one `device.poll(wait)`.
    WallClock,
}

/// The measurements of one head.
#[derive(Debug, Clone, PartialEq)]
pub struct HeadResult {
    pub name: String,
    pub vertices: usize,
    pub triangles: usize,
    /// (vertex, FAP) entries of the sparse FAT with a non-zero displacement.
    pub fat_entries: usize,
    /// Deformation + normals passes, ms per frame, as [`BenchReport::gpu_timing`] says.
    pub gpu_deform_ms: f64,
    /// The deformation pass alone (timestamp queries only), ms per frame.
    pub gpu_deform_pass_ms: Option<f64>,
    /// Deformation + normals by wall clock (submits, then one `poll(wait)`), ms per frame.
    pub gpu_deform_wall_ms: f64,
    /// Frames the render + readback mean is over (fewer than asked when the time budget ran
    /// out).
    pub render_frames: usize,
    /// One whole frame: FAP upload, deformation, draw, resolve, copy and map back, ms (wall).
    pub frame_ms: f64,
    /// PNG encoding of the read-back image, in memory, ms per frame.
    pub png_ms: f64,
    /// `fat::pose` on one thread, ms per frame.
    pub cpu_deform_ms: f64,
    /// The same pose over [`BenchReport::threads`] threads, ms per frame.
    pub cpu_deform_threads_ms: f64,
    /// Each pass of a frame alone (split submissions, wall clock).
    pub passes: super::bench_passes::PassTimes,
    /// Render + readback with frames in flight (`render`'s own path), no sink.
    pub in_flight_fps: f64,
    /// `render`'s path with its PNG sink: frames written per second into a scratch folder.
    pub png_sink_fps: f64,
    /// The process's CPU time per frame (every thread), ms, over
    /// [`in_flight_fps`](Self::in_flight_fps)'s run; `None` without a process CPU clock.
    pub in_flight_cpu_ms: Option<f64>,
    /// The same over [`png_sink_fps`](Self::png_sink_fps)'s run.
    pub png_sink_cpu_ms: Option<f64>,
    /// [`in_flight_fps`](Self::in_flight_fps) with every open mesh two-sided (no hidden-back
    /// test), back to back; `None` where the head's backs were not tested.
    pub two_sided_fps: Option<f64>,
    /// Share of the triangles drawn with back faces culled (closed meshes and hidden backs).
    pub culled_share: Option<f64>,
    /// Seconds the hidden-back test took (once per head and tables; `render` caches it).
    pub hidden_backs_s: Option<f64>,
    /// [`in_flight_fps`](Self::in_flight_fps) culling only what no viewer sees, back to back;
    /// `None` where the bench's camera was not tested (its values turn the head too far).
    pub any_view_fps: Option<f64>,
    /// Share of the triangles culled by what no viewer sees alone.
    pub any_view_share: Option<f64>,
    /// Eyes the view's test ran from (the bench's camera at each head turn of its frames).
    pub view_eyes: Option<usize>,
    /// Seconds the test for the bench's camera took (once per view; `render` caches it).
    pub view_backs_s: Option<f64>,
    /// [`in_flight_fps`](Self::in_flight_fps) drawing every triangle (backs still culled for
    /// the bench's camera), back to back; `None` where none was left out.
    pub all_drawn_fps: Option<f64>,
    /// Share of the triangles left out: the bench's camera sees neither side.
    pub unseen_share: Option<f64>,
}

impl HeadResult {
    /// Frames per second from [`frame_ms`](Self::frame_ms) (PNG encoding excluded).
    pub fn fps(&self) -> f64 {
        1000.0 / self.frame_ms
    }

    /// Single-thread CPU time over the GPU's for the same work: the deformation pass alone
    /// when timestamps measured it, else deformation + normals.
    pub fn cpu_gpu_ratio(&self) -> f64 {
        self.cpu_deform_ms / self.gpu_deform_pass_ms.unwrap_or(self.gpu_deform_ms)
    }
}

/// What [`super::run_bench`] measured; `Display` gives the table.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchReport {
    /// `Gpu::adapter_name()`.
    pub adapter: String,
    /// `/proc/cpuinfo` "model name" (or "unknown CPU").
    pub cpu_model: String,
    /// Logical CPUs available to this process.
    pub cores: usize,
    /// Threads used for the multi-thread CPU column.
    pub threads: usize,
    pub gpu_timing: GpuTiming,
    pub size: (u32, u32),
    /// Measured frames per head (after the warm-up).
    pub frames: usize,
    pub warmup: usize,
    /// The stream whose values drive the frames.
    pub stream: String,
    /// Bundled head first, then the dense one.
    pub heads: Vec<HeadResult>,
}

impl BenchReport {
    /// The 60 fps target: the bundled head's render + readback at 512×512, as `render` runs
    /// it (frames in flight), reaches 60 frames/s. `None` when this run was not at 512×512
    /// (the target is not measured).
    pub fn meets_target(&self) -> Option<bool> {
        let head = self.heads.first()?;
        (self.size == (512, 512)).then(|| head.in_flight_fps >= TARGET_FPS)
    }
}

/// The model name of the first CPU in /proc/cpuinfo.
pub fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|text| {
            text.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        })
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| format!("unknown CPU ({})", std::env::consts::ARCH))
}

/// Logical CPUs available to this process.
pub fn core_count() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

impl fmt::Display for BenchReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let timing = match self.gpu_timing {
            GpuTiming::TimestampQueries => "timestamp queries",
            GpuTiming::WallClock => "wall clock (submits + poll(wait); no TIMESTAMP_QUERY)",
        };
        writeln!(f, "faplay bench")?;
        writeln!(f, "GPU: {}", self.adapter)?;
        writeln!(f, "CPU: {}, {} cores", self.cpu_model, self.cores)?;
        writeln!(
            f,
            "{}×{} MSAA 4×, {} frames after {} warm-up (render: fewer past a {} s budget), FAP values from {}",
            self.size.0,
            self.size.1,
            self.frames,
            self.warmup,
            super::bench_player::RENDER_BUDGET.as_secs(),
            self.stream
        )?;
        writeln!(f, "GPU deformation timed by {timing}")?;
        writeln!(f)?;
        let ms = |v: f64| format!("{v:.3}");
        let mut rows: Vec<(String, Vec<String>)> = vec![
            (
                "".into(),
                self.heads.iter().map(|h| h.name.clone()).collect(),
            ),
            row(&self.heads, "vertices", |h| h.vertices.to_string()),
            row(&self.heads, "triangles", |h| h.triangles.to_string()),
            row(&self.heads, "FAT entries (non-zero)", |h| {
                h.fat_entries.to_string()
            }),
            row(&self.heads, "GPU deform + normals, ms/frame", |h| {
                ms(h.gpu_deform_ms)
            }),
        ];
        if self.heads.iter().any(|h| h.gpu_deform_pass_ms.is_some()) {
            rows.push(row(&self.heads, "GPU deform pass alone, ms/frame", |h| {
                h.gpu_deform_pass_ms.map_or("n/a".into(), ms)
            }));
        }
        if self.gpu_timing == GpuTiming::TimestampQueries {
            rows.push(row(&self.heads, "GPU deform + normals, wall clock", |h| {
                ms(h.gpu_deform_wall_ms)
            }));
        }
        rows.extend([
            row(&self.heads, "frames timed (render + readback)", |h| {
                h.render_frames.to_string()
            }),
            row(&self.heads, "render + readback, ms/frame", |h| {
                ms(h.frame_ms)
            }),
            row(&self.heads, "frames/s (render + readback)", |h| {
                format!("{:.1}", h.fps())
            }),
            row(&self.heads, "PNG encode, ms/frame", |h| ms(h.png_ms)),
            row(&self.heads, "CPU deform 1 thread, ms/frame", |h| {
                ms(h.cpu_deform_ms)
            }),
            row(
                &self.heads,
                &format!("CPU deform {} threads, ms/frame", self.threads),
                |h| ms(h.cpu_deform_threads_ms),
            ),
            row(&self.heads, "CPU/GPU deform (1 thread)", |h| {
                format!("{:.2}×", h.cpu_gpu_ratio())
            }),
            row(
                &self.heads,
                &format!("render + readback, {FRAMES_IN_FLIGHT} frames in flight, frames/s"),
                |h| format!("{:.1}", h.in_flight_fps),
            ),
            row(&self.heads, "  … over one at a time", |h| {
                format!("{:.2}×", h.in_flight_fps / h.fps())
            }),
            row(
                &self.heads,
                "  … all open meshes two-sided, frames/s",
                |h| h.two_sided_fps.map_or("n/a".into(), |f| format!("{f:.1}")),
            ),
            row(
                &self.heads,
                "  … culled hidden backs over two-sided",
                |h| {
                    h.two_sided_fps
                        .map_or("n/a".into(), |f| format!("{:.2}×", h.in_flight_fps / f))
                },
            ),
            row(
                &self.heads,
                "  … culling only what no viewer sees, frames/s",
                |h| h.any_view_fps.map_or("n/a".into(), |f| format!("{f:.1}")),
            ),
            row(
                &self.heads,
                "  … culled for this camera over for any viewer",
                |h| {
                    h.any_view_fps
                        .map_or("n/a".into(), |f| format!("{:.2}×", h.in_flight_fps / f))
                },
            ),
            row(
                &self.heads,
                "  … drawing every triangle (none left out), frames/s",
                |h| h.all_drawn_fps.map_or("n/a".into(), |f| format!("{f:.1}")),
            ),
            row(
                &self.heads,
                "  … leaving out what this camera never sees over drawing all",
                |h| {
                    h.all_drawn_fps
                        .map_or("n/a".into(), |f| format!("{:.2}×", h.in_flight_fps / f))
                },
            ),
            row(
                &self.heads,
                "  triangles left out (this camera sees neither side)",
                |h| {
                    h.unseen_share
                        .map_or("n/a".into(), |s| format!("{:.0} %", 100.0 * s))
                },
            ),
            row(
                &self.heads,
                "  triangles culled (closed + hidden backs)",
                |h| {
                    h.culled_share
                        .map_or("n/a".into(), |s| format!("{:.0} %", 100.0 * s))
                },
            ),
            row(&self.heads, "    of them hidden from every viewer", |h| {
                h.any_view_share
                    .map_or("n/a".into(), |s| format!("{:.0} %", 100.0 * s))
            }),
            row(
                &self.heads,
                "  hidden-back test at load, s (then cached)",
                |h| h.hidden_backs_s.map_or("n/a".into(), |s| format!("{s:.1}")),
            ),
            row(
                &self.heads,
                "  test for this camera at load, s (eyes; cached)",
                |h| match (h.view_backs_s, h.view_eyes) {
                    (Some(s), Some(e)) => format!("{s:.1} ({e})"),
                    _ => "n/a".into(),
                },
            ),
            row(&self.heads, "render with PNGs written, frames/s", |h| {
                format!("{:.1}", h.png_sink_fps)
            }),
            row(&self.heads, "  … over render + readback in flight", |h| {
                format!("{:.0} %", 100.0 * h.png_sink_fps / h.in_flight_fps)
            }),
            row(
                &self.heads,
                "  CPU per frame, ms, every thread: in flight / with PNGs",
                |h| cpu_cell(h, |a, b| format!("{a:.1} / {b:.1}")),
            ),
            row(
                &self.heads,
                "  cores busy (CPU time over wall time): in flight / with PNGs",
                |h| {
                    let busy = |ms: f64, fps: f64| ms * fps / 1e3;
                    cpu_cell(h, |a, b| {
                        format!(
                            "{:.2} / {:.2}",
                            busy(a, h.in_flight_fps),
                            busy(b, h.png_sink_fps)
                        )
                    })
                },
            ),
            row(
                &self.heads,
                "  CPU per frame in flight over with PNGs (the frames/s ratio if CPU-bound)",
                |h| cpu_cell(h, |a, b| format!("{:.0} %", 100.0 * a / b)),
            ),
            ("per pass, each submitted alone, ms".into(), vec![]),
            row(&self.heads, "  frames timed", |h| {
                h.passes.frames.to_string()
            }),
            row(&self.heads, "  deformation compute (GPU)", |h| {
                ms(h.passes.deform_gpu_ms)
            }),
            row(&self.heads, "  normals compute (GPU)", |h| {
                ms(h.passes.normals_gpu_ms)
            }),
            row(&self.heads, "  deform + normals on CPU + upload", |h| {
                ms(h.passes.deform_cpu_ms)
            }),
            row(&self.heads, "  draw: vertex + fragment (MSAA)", |h| {
                ms(h.passes.draw_ms)
            }),
            row(
                &self.heads,
                &format!(
                    "    of it per vertex and triangle (the draw at {0}×{0})",
                    super::bench_passes::TINY
                ),
                |h| ms(h.passes.draw_tiny_ms),
            ),
            row(&self.heads, "  MSAA resolve", |h| ms(h.passes.resolve_ms)),
            row(&self.heads, "  copy to readback buffer", |h| {
                ms(h.passes.copy_ms)
            }),
            row(&self.heads, "  map + rows out", |h| ms(h.passes.map_ms)),
            row(&self.heads, "  empty submit + wait", |h| {
                ms(h.passes.wait_ms)
            }),
            row(&self.heads, "  whole frame, GPU deform", |h| {
                ms(h.passes.frame_gpu_deform_ms)
            }),
            row(&self.heads, "  whole frame, CPU deform", |h| {
                ms(h.passes.frame_cpu_deform_ms)
            }),
        ]);
        let label_w = rows.iter().map(|r| r.0.chars().count()).max().unwrap_or(0);
        let col_w = rows
            .iter()
            .flat_map(|r| r.1.iter().map(|c| c.chars().count()))
            .max()
            .unwrap_or(0);
        for (label, cells) in &rows {
            write!(f, "{label:<label_w$}")?;
            for c in cells {
                write!(f, "  {c:>col_w$}")?;
            }
            writeln!(f)?;
        }
        writeln!(f)?;
        let first = self.heads.first().map_or(0.0, |h| h.in_flight_fps);
        match self.meets_target() {
            Some(pass) => writeln!(
                f,
                "60 fps target (bundled head, render + readback at 512×512, frames in flight): {} ({first:.1} frames/s)",
                if pass { "PASS" } else { "FAIL" }
            )?,
            None => writeln!(
                f,
                "60 fps target (bundled head, render + readback at 512×512): not measured at {}×{}",
                self.size.0, self.size.1
            )?,
        }
        writeln!(
            f,
            "(render + readback is a whole frame incl. deformation, PNG excluded; the CPU pose \
             computes positions only, no normals, and the ratio compares it with the GPU's \
             deformation pass alone when timestamps give it)"
        )
    }
}

fn row(
    heads: &[HeadResult],
    label: &str,
    cell: impl Fn(&HeadResult) -> String,
) -> (String, Vec<String>) {
    (label.to_string(), heads.iter().map(cell).collect())
}

/// A cell of the CPU rows: `f` of (in flight, with PNGs) CPU ms per frame, "n/a" without them.
fn cpu_cell(h: &HeadResult, f: impl Fn(f64, f64) -> String) -> String {
    match (h.in_flight_cpu_ms, h.png_sink_cpu_ms) {
        (Some(a), Some(b)) if b > 0.0 => f(a, b),
        _ => "n/a".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn head(name: &str, frame_ms: f64) -> HeadResult {
        HeadResult {
            name: name.into(),
            vertices: 10,
            triangles: 20,
            fat_entries: 5,
            gpu_deform_ms: 0.5,
            gpu_deform_pass_ms: Some(0.25),
            gpu_deform_wall_ms: 0.7,
            render_frames: 60,
            frame_ms,
            png_ms: 3.0,
            cpu_deform_ms: 1.0,
            cpu_deform_threads_ms: 0.6,
            passes: Default::default(),
            in_flight_fps: 50.0,
            png_sink_fps: 40.0,
            in_flight_cpu_ms: Some(30.0),
            png_sink_cpu_ms: Some(36.0),
            two_sided_fps: Some(40.0),
            culled_share: Some(0.5),
            hidden_backs_s: Some(1.0),
            any_view_fps: Some(45.0),
            any_view_share: Some(0.4),
            view_eyes: Some(6),
            view_backs_s: Some(0.5),
            all_drawn_fps: Some(48.0),
            unseen_share: Some(0.3),
        }
    }

    #[test]
    fn the_table_names_the_machine_and_both_heads_and_judges_the_target() {
        let mut r = BenchReport {
            adapter: "llvmpipe (Vulkan, Cpu)".into(),
            cpu_model: "Some CPU".into(),
            cores: 2,
            threads: 2,
            gpu_timing: GpuTiming::TimestampQueries,
            size: (512, 512),
            frames: 60,
            warmup: 5,
            stream: "joy.fap".into(),
            heads: vec![head("Song", 20.0), head("dense", 100.0)],
        };
        let text = r.to_string();
        for s in [
            "llvmpipe",
            "Some CPU, 2 cores",
            "Song",
            "dense",
            "FAIL",
            "4.00×",
            "50.0",
            "1.25×",
            // CPU per frame, cores busy (30 ms × 50 frames/s, 36 × 40), their ratio.
            "30.0 / 36.0",
            "1.50 / 1.44",
            "83 %",
        ] {
            assert!(text.contains(s), "{s:?} missing from\n{text}");
        }
        assert_eq!(r.meets_target(), Some(false));
        // The target is `render`'s own path, frames in flight.
        r.heads[0].frame_ms = 16.0;
        assert_eq!(r.meets_target(), Some(false));
        r.heads[0].in_flight_fps = 61.0;
        assert_eq!(r.meets_target(), Some(true));
        r.size = (256, 256);
        assert_eq!(r.meets_target(), None);
        assert!(!cpu_model().is_empty() && core_count() >= 1);
    }
}
