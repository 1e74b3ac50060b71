//! Live input under `faplay bench`: latency from a frame's arrival to its image being ready,
//! and frames per second accepted, for the bundled head over loopback.

use faplay::fap::MaskedPolicy;
use faplay::gpu::{Camera, Gpu};
use faplay::player::{
    FrameSink, FrameSource, LiveSource, OffscreenRenderer, PlayerError, PngSink, RenderSettings,
    Schedule, ServerOptions, SocketServer, run_player,
};
use faplay::rig::song;
use std::fmt;
use std::io::Write;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

/// Latency percentiles and throughput of `render --listen` with one JSON-lines client
/// sending as fast as TCP back-pressure lets it.
#[derive(Debug, Clone)]
pub struct SocketBench {
    pub frames: usize,
    pub size: (u32, u32),
    pub p50: Duration,
    pub p99: Duration,
    pub max: Duration,
    pub frames_per_second: f64,
}

impl fmt::Display for SocketBench {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "live input (render --listen, one JSON-lines client on loopback, {} frames at {}×{}):",
            self.frames, self.size.0, self.size.1
        )?;
        writeln!(
            f,
            "  arrival → image ready   p50 {:.1} ms   p99 {:.1} ms   max {:.1} ms",
            ms(self.p50),
            ms(self.p99),
            ms(self.max)
        )?;
        writeln!(
            f,
            "  frames accepted          {:.1} frames/s (PNG encoding on worker threads included)",
            self.frames_per_second
        )
    }
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

/// Runs the live recorder for `frames` frames into a scratch folder (removed afterwards).
pub fn bench_socket(
    gpu: &Gpu,
    frames: usize,
    size: (u32, u32),
) -> Result<SocketBench, super::BenchError> {
    let rig = song(Default::default())?;
    let camera = Camera::framing(&rig.head, Some(&rig.feature_points));
    let dir = std::env::temp_dir().join(format!("faplay-bench-live-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let server = SocketServer::bind(
        "127.0.0.1:0".parse().expect("address"),
        ServerOptions::default(),
    )?;
    let addr = server.local_addr();
    let sender = std::thread::spawn(move || -> std::io::Result<()> {
        let mut s = std::net::TcpStream::connect(addr)?;
        let mut out = std::io::BufWriter::new(&mut s);
        for i in 0..frames {
            let jaw = 400.0 * ((i % 20) as f32 / 10.0 - 1.0).abs();
            writeln!(
                out,
                "{{\"faps\": {{\"open_jaw\": {jaw}, \"raise_b_midlip\": {}, \"head_yaw\": {}}}}}",
                -jaw,
                50 * i
            )?;
        }
        out.flush()
    });
    let settings = RenderSettings {
        width: size.0,
        height: size.1,
        camera,
        background: [0.19, 0.2, 0.23],
    };
    let renderer = OffscreenRenderer::new(gpu, &rig.head, &rig.fat, None, settings)?;
    let sinks: Vec<Box<dyn FrameSink>> = vec![Box::new(
        PngSink::create(&dir, PngSink::default_workers())
            .map_err(|e| super::BenchError::Png(e.to_string()))?,
    )];
    let mut player = faplay::player::Player::new(
        FrameSource::Live(LiveSource::new(server, MaskedPolicy::Hold, false)),
        Schedule::EveryInput,
    );
    player.max_frames = Some(frames);
    player.idle = Some(Duration::from_secs(10));
    let start = Instant::now();
    let report = run_player(
        &mut player,
        &mut |v| renderer.render(v).map_err(PlayerError::render),
        sinks,
        &AtomicBool::new(false),
        &faplay::progress::no_progress,
    )?;
    let elapsed = start.elapsed();
    let _ = sender.join();
    let _ = std::fs::remove_dir_all(&dir);
    let mut lat = report.latencies.clone();
    lat.sort();
    let pick = |q: f64| {
        lat.get(((lat.len() as f64 - 1.0) * q).round() as usize)
            .copied()
            .unwrap_or_default()
    };
    Ok(SocketBench {
        frames: report.frames,
        size,
        p50: pick(0.5),
        p99: pick(0.99),
        max: lat.last().copied().unwrap_or_default(),
        frames_per_second: report.frames as f64 / elapsed.as_secs_f64(),
    })
}
