//! `faplay bench --soak SECONDS`: a long run of `faplay render --listen` (a child process,
//! recording a small video) under the socket load mix, its resident memory, open file
//! descriptors and threads sampled from /proc every few seconds. A live head runs for hours:
//! what it holds must be flat once warmed up.
//!
//! The child takes a token (`--token-file`), so every connection goes through the auth line
//! and the vanishers are refused at it. `tests/soak.rs` runs 60 s in CI; the one-hour
//! curve is in the README ("Trust boundaries").

use super::socket_load::{
    DriveReport, LOAD_TOKEN, LoadOptions, drive_load, per_client_bound_kib, proc_status_field,
};
use faplay::player::{AuthToken, ServerOptions};
use std::fmt;
use std::io::{BufRead, BufReader, Write};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

#[derive(Debug, Clone)]
pub struct SoakOptions {
    pub duration: Duration,
    /// Time between samples.
    pub every: Duration,
    /// Load clients (manners as in the socket load: per 20, 5 JSON and 5 `.fap` senders, 3
    /// slow readers, 4 garbage clients, 3 vanishers).
    pub clients: usize,
    /// Frames per second of each well-behaved sender.
    pub rate: f64,
    /// Image size of the recording.
    pub size: (u32, u32),
    /// Images per second of the recording.
    pub fps: f32,
    /// The `faplay` program to run as the server.
    pub faplay: PathBuf,
    /// Also write every sample here (CSV: seconds, rss_kib, fds, threads).
    pub csv: Option<PathBuf>,
}

impl SoakOptions {
    /// A soak of `duration` with the defaults: 20 clients at 25 frames/s each, 128×128 at
    /// 10 images/s, a sample every 5 s. Small on purpose: the run measures growth, not speed,
    /// and must leave a shared machine usable for an hour.
    pub fn new(duration: Duration, faplay: PathBuf) -> Self {
        SoakOptions {
            duration,
            every: Duration::from_secs(5),
            clients: 20,
            rate: 25.0,
            size: (128, 128),
            fps: 10.0,
            faplay,
            csv: None,
        }
    }

    /// Samples before this are warm-up (allocator arenas, the video encoder's buffers, the
    /// first of every client kind): a sixth of the run, 10 s to 5 min.
    pub fn warmup(&self) -> Duration {
        (self.duration / 6).clamp(Duration::from_secs(10), Duration::from_secs(300))
    }
}

/// One look at the server process.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sample {
    /// Since the clients started.
    pub t: Duration,
    pub rss_kib: u64,
    pub fds: u64,
    pub threads: u64,
}

/// What a soak measured; [`SoakReport::failures`] lists the bounds it broke.
#[derive(Debug, Clone)]
pub struct SoakReport {
    pub options: SoakOptions,
    /// The server listening, before any client.
    pub idle: Sample,
    pub samples: Vec<Sample>,
    pub load: DriveReport,
    /// How the server ended (it stops itself once the clients are gone).
    pub server_exit: String,
    pub server_ok: bool,
}

/// Fixed allowance on top of the per-client buffers for the RSS excursion after warm-up:
/// allocator arenas that grow with a new peak of concurrent threads, ffmpeg's pipe.
pub const SOAK_RSS_SLACK_KIB: u64 = 8 * 1024;

/// Beyond one per client (threads) or two (file descriptors: the socket and its clone for
/// replies): the accept loop, a connection being refused, the PNG/video workers' transients.
pub const SOAK_HANDLE_SLACK: u64 = 16;

impl SoakReport {
    /// Samples after warm-up.
    pub fn settled(&self) -> &[Sample] {
        let w = self.options.warmup();
        let k = self.samples.partition_point(|s| s.t < w);
        &self.samples[k..]
    }

    /// The bound on RSS after warm-up minus RSS at its end: what the clients may hold at
    /// once (each client's server-side buffers, see `socket_load::per_client_bound_kib`)
    /// plus [`SOAK_RSS_SLACK_KIB`]. Growth that accumulates over time breaks it however small
    /// per frame: 1 byte a frame at 500 frames/s is 1.7 MiB an hour, and a leak per
    /// connection far more.
    pub fn rss_bound_kib(&self) -> u64 {
        let per_client = per_client_bound_kib(&ServerOptions::default());
        self.options.clients as u64 * per_client + SOAK_RSS_SLACK_KIB
    }

    /// Highest settled RSS minus the first settled one.
    pub fn rss_excursion_kib(&self) -> Option<u64> {
        let s = self.settled();
        let first = s.first()?.rss_kib;
        Some(s.iter().map(|x| x.rss_kib).max()?.saturating_sub(first))
    }

    /// Least-squares slope of settled RSS, KiB per hour (reported, not bounded: a slope over
    /// 50 s of noise is noise).
    pub fn rss_slope_kib_per_hour(&self) -> Option<f64> {
        let s = self.settled();
        if s.len() < 3 {
            return None;
        }
        let n = s.len() as f64;
        let xs: Vec<f64> = s.iter().map(|x| x.t.as_secs_f64() / 3600.0).collect();
        let ys: Vec<f64> = s.iter().map(|x| x.rss_kib as f64).collect();
        let (mx, my) = (xs.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n);
        let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
        let sxx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
        (sxx > 0.0).then(|| sxy / sxx)
    }

    pub fn fd_bound(&self) -> u64 {
        self.idle.fds + 2 * self.options.clients as u64 + SOAK_HANDLE_SLACK
    }

    pub fn thread_bound(&self) -> u64 {
        self.idle.threads + self.options.clients as u64 + SOAK_HANDLE_SLACK
    }

    pub fn failures(&self) -> Vec<String> {
        let mut out = self.load.failures();
        if self.settled().len() < 2 {
            out.push(format!(
                "only {} samples after the warm-up",
                self.settled().len()
            ));
        }
        if let Some(g) = self.rss_excursion_kib()
            && g > self.rss_bound_kib()
        {
            out.push(format!(
                "RSS rose {g} KiB after warm-up (bound {} KiB)",
                self.rss_bound_kib()
            ));
        }
        let max = |f: fn(&Sample) -> u64| self.samples.iter().map(f).max().unwrap_or(0);
        if max(|s| s.fds) > self.fd_bound() {
            out.push(format!(
                "{} open file descriptors (bound {})",
                max(|s| s.fds),
                self.fd_bound()
            ));
        }
        if max(|s| s.threads) > self.thread_bound() {
            out.push(format!(
                "{} threads (bound {})",
                max(|s| s.threads),
                self.thread_bound()
            ));
        }
        if !self.server_ok {
            out.push(format!("the server ended badly: {}", self.server_exit));
        }
        out
    }

    /// About `rows` samples spread over the run (the first, the last, and evenly between).
    pub fn curve(&self, rows: usize) -> Vec<Sample> {
        let n = self.samples.len();
        if n <= rows || rows < 2 {
            return self.samples.clone();
        }
        (0..rows)
            .map(|k| self.samples[k * (n - 1) / (rows - 1)])
            .collect()
    }
}

impl fmt::Display for SoakReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let o = &self.options;
        writeln!(
            f,
            "soak: faplay render --listen (token, {}×{} video at {} fps) under {} load clients \
             ({} frames/s per sender) for {} s; warm-up {} s",
            o.size.0,
            o.size.1,
            o.fps,
            o.clients,
            o.rate,
            o.duration.as_secs(),
            o.warmup().as_secs()
        )?;
        writeln!(f, "| t (s) | RSS (MiB) | open fds | threads |")?;
        writeln!(f, "| ---: | ---: | ---: | ---: |")?;
        let row = |f: &mut fmt::Formatter<'_>, label: &str, s: &Sample| {
            writeln!(
                f,
                "| {label} | {:.1} | {} | {} |",
                s.rss_kib as f64 / 1024.0,
                s.fds,
                s.threads
            )
        };
        row(f, "idle", &self.idle)?;
        for s in self.curve(13) {
            row(f, &s.t.as_secs().to_string(), &s)?;
        }
        let settled = self.settled();
        let range = |g: fn(&Sample) -> u64| {
            let v = settled.iter().map(g);
            (v.clone().min().unwrap_or(0), v.max().unwrap_or(0))
        };
        let (r0, r1) = range(|s| s.rss_kib);
        writeln!(
            f,
            "after warm-up ({} samples): RSS {:.1}..{:.1} MiB, rose at most {:.1} MiB (bound {:.1} MiB), slope {}; fds {:?} (bound {}); threads {:?} (bound {})",
            settled.len(),
            r0 as f64 / 1024.0,
            r1 as f64 / 1024.0,
            self.rss_excursion_kib().unwrap_or(0) as f64 / 1024.0,
            self.rss_bound_kib() as f64 / 1024.0,
            self.rss_slope_kib_per_hour()
                .map_or("n/a".into(), |s| format!("{:+.0} KiB/h", s)),
            range(|s| s.fds),
            self.fd_bound(),
            range(|s| s.threads),
            self.thread_bound()
        )?;
        let sent: u64 = self.load.senders.iter().map(|s| s.sent).sum();
        writeln!(
            f,
            "load: {} frames sent by {} senders, none refused or answered; {} garbage replies; server {}",
            sent,
            self.load.senders.len(),
            self.load.garbage_replies,
            self.server_exit
        )?;
        let failures = self.failures();
        if failures.is_empty() {
            writeln!(f, "every bound held")
        } else {
            writeln!(f, "FAILED:")?;
            failures.iter().try_for_each(|l| writeln!(f, "  {l}"))
        }
    }
}

/// VmRSS and Threads of process `pid`, and its open file descriptors.
pub fn sample_process(pid: u32, t: Duration) -> Option<Sample> {
    let status = format!("/proc/{pid}/status");
    let field = |name: &str| proc_status_field(&status, name);
    let fds = std::fs::read_dir(format!("/proc/{pid}/fd")).ok()?.count() as u64;
    Some(Sample {
        t,
        rss_kib: field("VmRSS:")?,
        fds,
        threads: field("Threads:")?,
    })
}

/// Ends the child if the soak itself fails half-way.
struct Server(Child);

impl Drop for Server {
    fn drop(&mut self) {
        if matches!(self.0.try_wait(), Ok(None)) {
            let _ = self.0.kill();
            let _ = self.0.wait();
        }
    }
}

pub fn soak(options: &SoakOptions) -> Result<SoakReport, super::BenchError> {
    let fail = |what: String| super::BenchError::Options(format!("soak: {what}"));
    if options.clients == 0 || options.duration.is_zero() || options.every.is_zero() {
        return Err(fail(
            "needs clients, a duration and a sample interval".into(),
        ));
    }
    let dir = std::env::temp_dir().join(format!("faplay-soak-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).map_err(|e| fail(format!("{}: {e}", dir.display())))?;
    let result = soak_in(options, &dir);
    let _ = std::fs::remove_dir_all(&dir);
    result
}

fn soak_in(options: &SoakOptions, dir: &Path) -> Result<SoakReport, super::BenchError> {
    let fail = |what: String| super::BenchError::Options(format!("soak: {what}"));
    let token_file = dir.join("token");
    std::fs::write(&token_file, LOAD_TOKEN).map_err(|e| fail(e.to_string()))?;
    let token = AuthToken::new(LOAD_TOKEN, "LOAD_TOKEN").expect("a valid token");
    let child = Command::new(&options.faplay)
        .args(["render", "--listen", "127.0.0.1:0", "--token-file"])
        .arg(&token_file)
        .args(["--idle", "3", "--fps", &options.fps.to_string(), "--size"])
        .arg(format!("{}x{}", options.size.0, options.size.1))
        .arg("--video")
        .arg(dir.join("soak.mp4"))
        .env_remove(faplay::player::TOKEN_ENV)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| fail(format!("{}: {e}", options.faplay.display())))?;
    let mut server = Server(child);
    let pid = server.0.id();
    // Read stderr on the side for good (a full pipe would stall the server); the first
    // "listening on ADDR" line gives the port.
    let (tx, rx) = crossbeam_channel::bounded::<Result<SocketAddr, String>>(1);
    let stderr = server.0.stderr.take().expect("piped");
    let log = std::thread::spawn(move || {
        let mut tail: Vec<String> = Vec::new();
        let mut told = false;
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            if !told && let Some(rest) = line.split("listening on ").nth(1) {
                let addr = rest.split_whitespace().next().unwrap_or("");
                let _ = tx.send(addr.parse().map_err(|_| line.clone()));
                told = true;
            }
            tail.push(line);
            if tail.len() > 20 {
                tail.remove(0);
            }
        }
        if !told {
            let _ = tx.send(Err(tail.join("\n")));
        }
        tail
    });
    let addr = match rx.recv_timeout(Duration::from_secs(120)) {
        Ok(Ok(a)) => a,
        Ok(Err(said)) => return Err(fail(format!("the server did not start: {said}"))),
        Err(_) => return Err(fail("the server did not listen within 120 s".into())),
    };
    let idle = sample_process(pid, Duration::ZERO)
        .ok_or_else(|| fail(format!("cannot read /proc/{pid}")))?;
    let mut csv = match &options.csv {
        Some(p) => {
            let mut f =
                std::fs::File::create(p).map_err(|e| fail(format!("{}: {e}", p.display())))?;
            let _ = writeln!(f, "seconds,rss_kib,fds,threads");
            Some(f)
        }
        None => None,
    };
    let load = LoadOptions {
        clients: options.clients,
        duration: options.duration,
        rate: options.rate,
        authenticated: true,
    };
    let start = Instant::now();
    let driver = std::thread::spawn(move || {
        drive_load(addr, &load, ServerOptions::default().max_line, Some(token))
    });
    let mut samples = Vec::new();
    let mut next = start + options.every;
    while !driver.is_finished() {
        let now = Instant::now();
        if now < next {
            std::thread::sleep((next - now).min(Duration::from_millis(200)));
            continue;
        }
        next += options.every;
        let Some(s) = sample_process(pid, start.elapsed()) else {
            break;
        };
        if let Some(f) = csv.as_mut() {
            let _ = writeln!(
                f,
                "{},{},{},{}",
                s.t.as_secs_f64(),
                s.rss_kib,
                s.fds,
                s.threads
            );
        }
        eprintln!(
            "soak {:>5} s: RSS {:.1} MiB, {} fds, {} threads",
            s.t.as_secs(),
            s.rss_kib as f64 / 1024.0,
            s.fds,
            s.threads
        );
        samples.push(s);
    }
    let load = driver
        .join()
        .map_err(|_| fail("the load clients panicked".into()))??;
    // With no client left the server stops itself (`--idle 3`) and finishes its video.
    let until = Instant::now() + Duration::from_secs(120);
    let status = loop {
        match server.0.try_wait() {
            Ok(Some(st)) => break Some(st),
            Ok(None) if Instant::now() < until => std::thread::sleep(Duration::from_millis(100)),
            _ => break None,
        }
    };
    let tail = if status.is_some() {
        log.join().unwrap_or_default()
    } else {
        Vec::new()
    };
    let (server_ok, server_exit) = match status {
        Some(st) if st.success() => (true, "stopped itself when idle, exit 0".to_string()),
        Some(st) => (false, format!("{st}: {}", tail.join(" / "))),
        None => (
            false,
            "still running 120 s after the clients stopped".into(),
        ),
    };
    Ok(SoakReport {
        options: options.clone(),
        idle,
        samples,
        load,
        server_exit,
        server_ok,
    })
}
