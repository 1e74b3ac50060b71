//! The socket server under load: many clients at once on loopback, of five manners, for a
//! bounded time. Well-behaved senders (JSON lines and `.fap` text) send numbered frames at a
//! steady rate; slow readers send bad lines and never read their error replies; garbage
//! clients send random bytes, overlong and endless lines and bad values; vanishers connect
//! and drop the connection at once or mid-line. What is checked: every frame a well-behaved
//! client sent is recorded, under that client, exactly and in order, no well-behaved client
//! gets an error or loses its connection, every reply is at most [`MAX_REPLY`] bytes, and the
//! process's resident memory stays under [`LoadReport::rss_bound_kib`].
//!
//! `tests/socket_load.rs` runs [`LoadOptions::quick`] in CI; `faplay bench player` 10 s, `faplay bench socket-load` 30 s.

use faplay::fap::{FapFrame, FapHeader, write_frame, write_header};
use faplay::player::{AuthToken, Event, MAX_REPLY, ServerOptions, ServerStats, SocketServer};
use std::collections::HashMap;
use std::fmt;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{Shutdown, SocketAddr, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How many clients, for how long, at what rate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadOptions {
    pub clients: usize,
    pub duration: Duration,
    /// Frames per second of each well-behaved sender.
    pub rate: f64,
    /// The server takes a token ([`LOAD_TOKEN`]): every client but the vanishers shows it,
    /// and the vanishers' half lines must then reach nothing.
    pub authenticated: bool,
}

/// The token of an authenticated load run.
pub const LOAD_TOKEN: &str = "load-test-token-0123456789";

impl Default for LoadOptions {
    /// The full run `faplay bench socket-load` reports.
    fn default() -> Self {
        LoadOptions {
            clients: 100,
            duration: Duration::from_secs(30),
            rate: 60.0,
            authenticated: false,
        }
    }
}

impl LoadOptions {
    /// The CI version: the same clients for 2 s.
    pub fn quick() -> Self {
        LoadOptions {
            duration: Duration::from_secs(2),
            ..Default::default()
        }
    }
}

/// How a load client behaves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Manner {
    /// Numbered frames as JSON lines at [`LoadOptions::rate`].
    JsonSender,
    /// Numbered frames as `.fap` text (header, then mask and value lines) at the same rate.
    FapSender,
    /// Bursts of bad lines, replies never read; reconnects when the server closes it.
    SlowReader,
    /// Random bytes, overlong lines, endless lines, out-of-range values; reads its replies.
    Garbage,
    /// Connects and drops the connection, at once or in the middle of a line.
    Vanisher,
}

impl Manner {
    /// Client `i`'s manner: per 20 clients, 5 JSON and 5 `.fap` senders, 3 slow readers,
    /// 4 garbage clients and 3 vanishers.
    pub fn of(i: usize) -> Manner {
        match i % 20 {
            0..=4 => Manner::JsonSender,
            5..=9 => Manner::FapSender,
            10..=12 => Manner::SlowReader,
            13..=16 => Manner::Garbage,
            _ => Manner::Vanisher,
        }
    }

    pub fn is_sender(self) -> bool {
        matches!(self, Manner::JsonSender | Manner::FapSender)
    }
}

/// What one well-behaved sender did and what the server recorded for it.
#[derive(Debug, Clone, PartialEq)]
pub struct SenderResult {
    pub manner: Manner,
    pub sent: u64,
    /// Frames recorded under this client that equal, in order, the ones it sent.
    pub recorded: u64,
    /// Frames recorded under this client that were not the next one it sent.
    pub mismatched: u64,
    /// Bytes the server wrote back (error replies); 0 for a well-behaved client.
    pub reply_bytes: u64,
    /// A write failed: the server closed a well-behaved client.
    pub write_failed: Option<String>,
}

impl SenderResult {
    /// Sender `i`, whose thread died before it could report.
    fn panicked(i: usize) -> SenderResult {
        SenderResult {
            manner: Manner::of(i),
            sent: 0,
            recorded: 0,
            mismatched: 0,
            reply_bytes: 0,
            write_failed: Some("its thread panicked".into()),
        }
    }
}

/// The outcome of a load run; [`LoadReport::failures`] lists what broke a requirement.
#[derive(Debug, Clone)]
pub struct LoadReport {
    pub options: LoadOptions,
    pub server: ServerOptions,
    pub senders: Vec<SenderResult>,
    /// Connections made by each kind of misbehaving client.
    pub connections: HashMap<Manner, u64>,
    /// `error:` lines garbage clients read back, and the longest of them.
    pub garbage_replies: u64,
    pub longest_reply: usize,
    /// Frames recorded under clients that are not well-behaved senders (a vanisher's
    /// half line can still be a frame: the end of input ends a line).
    pub foreign_frames: u64,
    pub stats: ServerStats,
    /// VmRSS before the clients start, the highest sampled while they run (every 10 ms), and
    /// after they are gone; `None` where /proc/self/status is missing.
    pub rss_before_kib: Option<u64>,
    pub rss_peak_kib: Option<u64>,
    pub rss_after_kib: Option<u64>,
    /// Send → arrival at the consumer of the well-behaved senders' frames.
    pub p50: Duration,
    pub p99: Duration,
    pub max: Duration,
    pub elapsed: Duration,
    /// The first few mismatches, described.
    pub problems: Vec<String>,
}

/// Resident memory a load run may add, per client, in KiB, and why:
/// the server holds per connection a read buffer (8 KiB), a line buffer of at most `max_line`
/// bytes (capacity up to twice that as a `Vec` grows), the lossy UTF-8 copy of a JSON line (at
/// most 3 × `max_line`), one reply of [`MAX_REPLY`] bytes and its thread's touched stack
/// (taken as 64 KiB); the load client in the same process holds one overlong line
/// (`max_line` + 1 KiB) and its own stack.
pub fn per_client_bound_kib(server: &ServerOptions) -> u64 {
    let line = server.max_line as u64;
    let server_side = 8 * 1024 + 2 * line + 3 * line + MAX_REPLY as u64 + 64 * 1024;
    let client_side = line + 1024 + 64 * 1024;
    (server_side + client_side).div_ceil(1024)
}

/// Fixed allowance on top of the per-client bound: the event queue, the consumer's tables
/// and the allocator's per-thread arenas.
pub const RSS_SLACK_KIB: u64 = 32 * 1024;

impl LoadReport {
    /// The stated bound on the peak minus the starting RSS.
    pub fn rss_bound_kib(&self) -> u64 {
        self.options.clients as u64 * per_client_bound_kib(&self.server) + RSS_SLACK_KIB
    }

    pub fn rss_growth_kib(&self) -> Option<u64> {
        Some(self.rss_peak_kib?.saturating_sub(self.rss_before_kib?))
    }

    /// Every requirement not met, described; empty when the server held.
    pub fn failures(&self) -> Vec<String> {
        let mut out = Vec::new();
        for (i, s) in self.senders.iter().enumerate() {
            if s.recorded != s.sent || s.mismatched != 0 {
                out.push(format!(
                    "sender {i} ({:?}): sent {}, recorded {} in order, {} out of place",
                    s.manner, s.sent, s.recorded, s.mismatched
                ));
            }
            if s.sent == 0 {
                out.push(format!("sender {i} ({:?}) sent nothing", s.manner));
            }
            if s.reply_bytes != 0 {
                out.push(format!(
                    "sender {i} ({:?}) got {} bytes of replies",
                    s.manner, s.reply_bytes
                ));
            }
            if let Some(e) = &s.write_failed {
                out.push(format!("sender {i} ({:?}) was cut off: {e}", s.manner));
            }
        }
        if self.longest_reply > MAX_REPLY {
            out.push(format!(
                "a reply of {} bytes (bound {MAX_REPLY})",
                self.longest_reply
            ));
        }
        if let Some(growth) = self.rss_growth_kib()
            && growth > self.rss_bound_kib()
        {
            out.push(format!(
                "RSS grew by {growth} KiB (bound {} KiB)",
                self.rss_bound_kib()
            ));
        }
        if self.options.authenticated {
            // Vanishers never authenticate: each of their connections must be refused.
            if self.stats.unauthenticated == 0 {
                out.push("no connection was refused for lacking the token".into());
            }
        }
        out.extend(self.problems.iter().cloned());
        out
    }
}

fn kib(v: Option<u64>) -> String {
    v.map_or("n/a".into(), |k| format!("{:.1} MiB", k as f64 / 1024.0))
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

impl fmt::Display for LoadReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let o = &self.options;
        let count = |m: Manner| (0..o.clients).filter(|&i| Manner::of(i) == m).count();
        writeln!(
            f,
            "socket under load ({} clients on loopback for {:.1} s, senders at {} Hz; default server limits):",
            o.clients,
            self.elapsed.as_secs_f64(),
            o.rate
        )?;
        writeln!(
            f,
            "  {:<34} {:>7} {:>12} {:>12}",
            "clients", "count", "connections", "frames"
        )?;
        for m in [Manner::JsonSender, Manner::FapSender] {
            let s: Vec<_> = self.senders.iter().filter(|s| s.manner == m).collect();
            let (lo, hi) = (
                s.iter().map(|s| s.recorded).min().unwrap_or(0),
                s.iter().map(|s| s.recorded).max().unwrap_or(0),
            );
            let sent: u64 = s.iter().map(|s| s.sent).sum();
            let rec: u64 = s.iter().map(|s| s.recorded).sum();
            writeln!(
                f,
                "  {:<34} {:>7} {:>12} {:>12}   {rec} of {sent} sent recorded in order; {lo}..{hi} per client",
                format!("{m:?} (well-behaved)"),
                s.len(),
                s.len(),
                rec
            )?;
        }
        for m in [Manner::SlowReader, Manner::Garbage, Manner::Vanisher] {
            writeln!(
                f,
                "  {:<34} {:>7} {:>12} {:>12}",
                format!("{m:?}"),
                count(m),
                self.connections.get(&m).copied().unwrap_or(0),
                if m == Manner::Vanisher {
                    self.foreign_frames.to_string()
                } else {
                    "-".into()
                }
            )?;
        }
        let s = &self.stats;
        writeln!(
            f,
            "  server: {} connections, {} frames, {} errors: {} answered, {} replies dropped (client not reading), {} clients closed after {} errors, {} refused (full)",
            s.connections,
            s.frames,
            s.errors,
            s.replies,
            s.replies_dropped,
            s.closed_for_errors,
            self.server.max_errors,
            s.refused
        )?;
        writeln!(
            f,
            "  replies read by garbage clients: {}, longest {} bytes (bound {MAX_REPLY})",
            self.garbage_replies, self.longest_reply
        )?;
        writeln!(
            f,
            "  send → consumer   p50 {:.2} ms   p99 {:.2} ms   max {:.2} ms",
            ms(self.p50),
            ms(self.p99),
            ms(self.max)
        )?;
        writeln!(
            f,
            "  RSS   before {}   peak {}   after {}   (bound: before + {:.1} MiB = {} clients × {} KiB + {} MiB)",
            kib(self.rss_before_kib),
            kib(self.rss_peak_kib),
            kib(self.rss_after_kib),
            self.rss_bound_kib() as f64 / 1024.0,
            o.clients,
            per_client_bound_kib(&self.server),
            RSS_SLACK_KIB / 1024
        )?;
        let failures = self.failures();
        if failures.is_empty() {
            writeln!(f, "  every requirement held")
        } else {
            writeln!(f, "  FAILED:")?;
            failures.iter().try_for_each(|l| writeln!(f, "    {l}"))
        }
    }
}

/// VmRSS of this process in KiB.
pub fn rss_kib() -> Option<u64> {
    proc_status_field("/proc/self/status", "VmRSS:")
}

/// The number after `field` (e.g. `VmRSS:`, `Threads:`) in a /proc/PID/status file.
pub fn proc_status_field(status: &str, field: &str) -> Option<u64> {
    let text = std::fs::read_to_string(status).ok()?;
    let line = text.lines().find(|l| l.starts_with(field))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// Frame `n` of sender `i`: its number, its index and a varying jaw value, so a frame
/// recorded under the wrong client, out of order or altered is seen.
pub fn sender_frame(i: usize, n: u64) -> FapFrame {
    let mut f = FapFrame::new(n as i64);
    f.set_value(3, ((n * 37 + i as u64 * 101) % 4000) as f32);
    f.set_value(48, n as f32);
    f.set_value(49, i as f32);
    f
}

fn json_line(f: &FapFrame, t: f64) -> String {
    let faps: Vec<String> = f
        .mask
        .iter()
        .map(|fap| format!("\"{fap}\": {}", f.values[fap as usize - 1]))
        .collect();
    format!("{{\"t\": {t}, \"faps\": {{{}}}}}\n", faps.join(", "))
}

/// The stream time a JSON sender writes for frame `n`.
fn stream_time(n: u64, rate: f64) -> f64 {
    n as f64 / rate
}

/// A small deterministic generator (xorshift64*) for the garbage: reproducible runs, no
/// dependency.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    fn bytes(&mut self, n: usize) -> Vec<u8> {
        (0..n).map(|_| self.next() as u8).collect()
    }
}

struct Shared {
    addr: SocketAddr,
    deadline: Instant,
    rate: f64,
    max_line: usize,
    /// Local address of each well-behaved sender's connection → its index.
    registry: Mutex<HashMap<SocketAddr, usize>>,
    /// When each sender wrote each frame.
    sent_at: Vec<Mutex<Vec<Instant>>>,
    connections: [AtomicU64; 3],
    garbage_replies: AtomicU64,
    longest_reply: AtomicU64,
    /// The server's token: senders, slow readers and garbage clients open with its auth line
    /// (JSON or `.fap` form, as they speak); vanishers never do.
    auth: Option<AuthToken>,
}

impl Shared {
    fn new(
        addr: SocketAddr,
        options: &LoadOptions,
        max_line: usize,
        auth: Option<AuthToken>,
    ) -> Self {
        Shared {
            addr,
            deadline: Instant::now() + options.duration,
            rate: options.rate,
            max_line,
            registry: Mutex::new(HashMap::new()),
            sent_at: (0..options.clients)
                .map(|_| Mutex::new(Vec::new()))
                .collect(),
            connections: Default::default(),
            garbage_replies: AtomicU64::new(0),
            longest_reply: AtomicU64::new(0),
            auth,
        }
    }

    /// A connection that has shown the token, if there is one.
    fn connect(&self, json: bool) -> std::io::Result<TcpStream> {
        let mut s = TcpStream::connect(self.addr)?;
        if let Some(t) = &self.auth {
            let line = if json { t.json_line() } else { t.fap_line() };
            s.write_all(line.as_bytes())?;
        }
        Ok(s)
    }
}

fn manner_slot(m: Manner) -> usize {
    match m {
        Manner::SlowReader => 0,
        Manner::Garbage => 1,
        _ => 2,
    }
}

fn run_sender(sh: &Shared, i: usize, manner: Manner) -> SenderResult {
    let mut r = SenderResult {
        manner,
        sent: 0,
        recorded: 0,
        mismatched: 0,
        reply_bytes: 0,
        write_failed: None,
    };
    let mut s = match sh.connect(manner == Manner::JsonSender) {
        Ok(s) => s,
        Err(e) => {
            r.write_failed = Some(format!("connect: {e}"));
            return r;
        }
    };
    if let Ok(local) = s.local_addr() {
        sh.registry.lock().expect("registry").insert(local, i);
    }
    let _ = s.set_nodelay(true);
    let start = Instant::now();
    let mut out = Vec::with_capacity(512);
    if manner == Manner::FapSender {
        let header = FapHeader {
            version: "2.1".into(),
            name: format!("load-{i}"),
            fps: sh.rate as f32,
            frame_count: 0,
        };
        let _ = write_header(&mut out, &header, 0);
    }
    let mut n = 0u64;
    while Instant::now() < sh.deadline {
        let frame = sender_frame(i, n);
        match manner {
            Manner::JsonSender => out.extend(json_line(&frame, stream_time(n, sh.rate)).bytes()),
            _ => {
                let _ = write_frame(&mut out, &frame);
            }
        }
        sh.sent_at[i].lock().expect("sent_at").push(Instant::now());
        if let Err(e) = s.write_all(&out) {
            r.write_failed = Some(e.to_string());
            break;
        }
        out.clear();
        n += 1;
        r.sent = n;
        let due = start + Duration::from_secs_f64(n as f64 / sh.rate);
        if let Some(wait) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
    }
    // Done: half-close and read what the server says until it closes (nothing, if well).
    let _ = s.shutdown(Shutdown::Write);
    let _ = s.set_read_timeout(Some(Duration::from_secs(10)));
    let mut buf = [0u8; 4096];
    loop {
        match s.read(&mut buf) {
            Ok(0) => break,
            Ok(k) => r.reply_bytes += k as u64,
            Err(e) => {
                r.write_failed
                    .get_or_insert(format!("reading the close: {e}"));
                break;
            }
        }
    }
    r
}

/// Bad lines in bursts, replies never read; the server closes it after `max_errors`, and it
/// connects again.
fn run_slow_reader(sh: &Shared, i: usize) {
    let bad = format!(
        "{{\"faps\": {{\"no_such_fap_{}\": 1}}}}\n",
        "x".repeat(200 + i)
    );
    let burst = bad.repeat(10);
    while Instant::now() < sh.deadline {
        let Ok(mut s) = sh.connect(true) else {
            std::thread::sleep(Duration::from_millis(10));
            continue;
        };
        sh.connections[0].fetch_add(1, Ordering::Relaxed);
        while Instant::now() < sh.deadline {
            if s.write_all(burst.as_bytes()).is_err() {
                break;
            }
            std::thread::sleep(Duration::from_secs_f64(1.0 / sh.rate));
        }
    }
}

/// One connection's worth of garbage of kind `kind`, paced so the whole run stays within
/// two cores.
fn garbage_connection(sh: &Shared, s: &mut TcpStream, kind: u64, rng: &mut Rng) {
    let until = (Instant::now() + Duration::from_millis(300)).min(sh.deadline);
    let tick = Duration::from_millis(20);
    let mut first = true;
    while Instant::now() < until {
        let chunk: Vec<u8> = match kind {
            // Binary noise with the odd line end.
            0 => {
                let mut b = rng.bytes(1024);
                b.push(b'\n');
                b
            }
            // A JSON line and a `.fap` line longer than the server accepts.
            1 => {
                let mut b = b"{\"faps\": {\"open_jaw\": 1}, \"pad\": \"".to_vec();
                b.extend(std::iter::repeat_n(b'x', sh.max_line + 1024));
                b.extend_from_slice(b"\"}\n");
                b
            }
            2 => {
                let mut b = vec![b'0'; sh.max_line + 1024];
                b.push(b'\n');
                b
            }
            // A line that never ends, 64 KiB at a time (over 3 MiB/s per client), in the
            // `.fap` protocol and in the JSON one.
            3 => vec![b'1'; 64 * 1024],
            5 if first => {
                let mut b = b"{\"faps\": {\"".to_vec();
                b.resize(64 * 1024, b'y');
                b
            }
            5 => vec![b'y'; 64 * 1024],
            // Plausible lines with bad values.
            _ => [
                "{\"faps\": {\"open_jaw\": 1e30}}\n",
                "{\"faps\": {\"open_jaw\": \"wide\"}}\n",
                "{ not json at all\n",
                "{\"faps\": {\"3\": 1}, \"viseme\": [99, 99, 99]}\n",
                "{\"faps\": [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]}\n",
            ]
            .concat()
            .into_bytes(),
        };
        if s.write_all(&chunk).is_err() {
            return;
        }
        first = false;
        std::thread::sleep(tick);
    }
}

fn run_garbage(sh: &Arc<Shared>, i: usize) {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15 ^ (i as u64 + 1));
    let mut k = i as u64;
    while Instant::now() < sh.deadline {
        let Ok(mut s) = sh.connect(k % 2 == 0) else {
            std::thread::sleep(Duration::from_millis(10));
            continue;
        };
        sh.connections[1].fetch_add(1, Ordering::Relaxed);
        // Replies are read on the side and measured.
        let reader = s.try_clone().ok().map(|r| {
            let sh = sh.clone();
            std::thread::spawn(move || {
                let mut r = BufReader::new(r);
                let mut line = Vec::new();
                while matches!(r.read_until(b'\n', &mut line), Ok(n) if n > 0) {
                    if line.starts_with(b"error: ") {
                        sh.garbage_replies.fetch_add(1, Ordering::Relaxed);
                    }
                    sh.longest_reply
                        .fetch_max(line.len() as u64, Ordering::Relaxed);
                    line.clear();
                }
            })
        });
        // Kinds 2 and 3 are `.fap` text, 1, 4 and 5 JSON; noise (0) picks by its first byte.
        garbage_connection(sh, &mut s, k % 6, &mut rng);
        k += 1;
        let _ = s.shutdown(Shutdown::Both);
        drop(s);
        if let Some(h) = reader {
            let _ = h.join();
        }
    }
}

/// Connects and drops: at once, after half a JSON line, after half a `.fap` mask line.
fn run_vanisher(sh: &Shared, i: usize) {
    let mut k = i;
    let mask_half = "0 1 ".repeat(17);
    while Instant::now() < sh.deadline {
        if let Ok(mut s) = TcpStream::connect(sh.addr) {
            sh.connections[2].fetch_add(1, Ordering::Relaxed);
            let _ = match k % 3 {
                0 => Ok(()),
                1 => s.write_all(b"{\"faps\": {\"open_j"),
                _ => s.write_all(mask_half.as_bytes()),
            };
            drop(s);
        }
        k += 1;
        std::thread::sleep(Duration::from_millis(50));
    }
}

struct Consumed {
    recorded: Vec<u64>,
    mismatched: Vec<u64>,
    latencies: Vec<Duration>,
    foreign: u64,
    problems: Vec<String>,
}

/// Reads every event, checking each well-behaved sender's frames against what it sent,
/// until `finished` is set and the queue has been quiet for a moment.
fn consume(server: &SocketServer, sh: &Shared, senders: usize, finished: &AtomicBool) -> Consumed {
    let mut c = Consumed {
        recorded: vec![0; senders],
        mismatched: vec![0; senders],
        latencies: Vec::new(),
        foreign: 0,
        problems: Vec::new(),
    };
    let mut peers: HashMap<u64, SocketAddr> = HashMap::new();
    let mut owner: HashMap<u64, Option<usize>> = HashMap::new();
    let mut quiet_since: Option<Instant> = None;
    loop {
        match server.events().recv_timeout(Duration::from_millis(20)) {
            Ok(Event::Connected { client, peer }) => {
                quiet_since = None;
                peers.insert(client, peer);
            }
            Ok(Event::Disconnected { client }) => {
                quiet_since = None;
                peers.remove(&client);
                owner.remove(&client);
            }
            Ok(Event::Frame { client, frame, t }) => {
                let arrived = Instant::now();
                quiet_since = None;
                // A sender registers its address before it writes, so by its first frame
                // the registry knows it.
                let who = *owner.entry(client).or_insert_with(|| {
                    let peer = peers.get(&client)?;
                    sh.registry.lock().expect("registry").get(peer).copied()
                });
                let Some(i) = who else {
                    c.foreign += 1;
                    continue;
                };
                let n = c.recorded[i];
                let want = sender_frame(i, n);
                // JSON senders send a stream time, `.fap` senders none; the float is
                // compared with a tolerance as JSON parsing need not round-trip the last bit.
                let want_t = (Manner::of(i) == Manner::JsonSender).then(|| stream_time(n, sh.rate));
                let t_ok = match (t, want_t) {
                    (Some(a), Some(b)) => (a - b).abs() <= 1e-9 * b.abs().max(1.0),
                    (a, b) => a.is_none() && b.is_none(),
                };
                if frame == want && t_ok {
                    c.recorded[i] += 1;
                    if let Some(&at) = sh.sent_at[i].lock().expect("sent_at").get(n as usize) {
                        c.latencies.push(arrived.saturating_duration_since(at));
                    }
                } else {
                    c.mismatched[i] += 1;
                    if c.problems.len() < 5 {
                        c.problems.push(format!(
                            "sender {i}: expected frame {n} ({want:?}, t {want_t:?}), got {frame:?}, t {t:?}"
                        ));
                    }
                }
            }
            Err(_) => {
                if finished.load(Ordering::SeqCst) {
                    let since = *quiet_since.get_or_insert_with(Instant::now);
                    if since.elapsed() > Duration::from_millis(300) {
                        return c;
                    }
                }
            }
        }
    }
}

/// Starts `clients` load clients (manners by [`Manner::of`]) that run until `sh.deadline`;
/// each well-behaved sender's thread returns its result.
fn spawn_clients(
    sh: &Arc<Shared>,
    clients: usize,
) -> Result<Vec<JoinHandle<Option<SenderResult>>>, super::BenchError> {
    let spawn = |i: usize| -> std::io::Result<JoinHandle<Option<SenderResult>>> {
        let sh = sh.clone();
        std::thread::Builder::new()
            .name(format!("load-{i}"))
            .stack_size(256 * 1024)
            .spawn(move || {
                let m = Manner::of(i);
                match m {
                    Manner::JsonSender | Manner::FapSender => return Some(run_sender(&sh, i, m)),
                    Manner::SlowReader => run_slow_reader(&sh, i),
                    Manner::Garbage => run_garbage(&sh, i),
                    Manner::Vanisher => run_vanisher(&sh, i),
                }
                None
            })
    };
    (0..clients)
        .map(spawn)
        .collect::<Result<_, _>>()
        .map_err(|e| super::BenchError::Options(format!("socket load: {e}")))
}

/// What the load clients did against a server in another process (`faplay bench --soak`),
/// where what it recorded cannot be seen: only that no well-behaved sender was refused,
/// closed or answered.
#[derive(Debug, Clone)]
pub struct DriveReport {
    pub senders: Vec<SenderResult>,
    pub connections: HashMap<Manner, u64>,
    pub garbage_replies: u64,
}

impl DriveReport {
    /// Well-behaved senders that were closed or sent an error reply.
    pub fn failures(&self) -> Vec<String> {
        self.senders
            .iter()
            .enumerate()
            .filter(|(_, s)| s.write_failed.is_some() || s.reply_bytes > 0 || s.sent == 0)
            .map(|(i, s)| {
                format!(
                    "sender {i} ({:?}): {} frames sent, {} reply bytes, {}",
                    s.manner,
                    s.sent,
                    s.reply_bytes,
                    s.write_failed.as_deref().unwrap_or("not closed")
                )
            })
            .collect()
    }
}

/// Runs the load mix against the server at `addr` (with `token`, if it needs one) for
/// `options.duration`; `max_line` is the server's line limit (for the overlong lines).
pub fn drive_load(
    addr: SocketAddr,
    options: &LoadOptions,
    max_line: usize,
    token: Option<AuthToken>,
) -> Result<DriveReport, super::BenchError> {
    let sh = Arc::new(Shared::new(addr, options, max_line, token));
    let senders = spawn_clients(&sh, options.clients)?
        .into_iter()
        .map(|h| h.join().unwrap_or(None))
        .enumerate()
        .filter(|&(i, _)| Manner::of(i).is_sender())
        .map(|(i, r)| r.unwrap_or_else(|| SenderResult::panicked(i)))
        .collect();
    let connections = [Manner::SlowReader, Manner::Garbage, Manner::Vanisher]
        .into_iter()
        .map(|m| (m, sh.connections[manner_slot(m)].load(Ordering::Relaxed)))
        .collect();
    Ok(DriveReport {
        senders,
        connections,
        garbage_replies: sh.garbage_replies.load(Ordering::Relaxed),
    })
}

/// Runs the load against a fresh server with the default limits.
pub fn socket_load(options: &LoadOptions) -> Result<LoadReport, super::BenchError> {
    if options.clients == 0 || !(options.rate > 0.0 && options.rate.is_finite()) {
        return Err(super::BenchError::Options(
            "socket load: at least one client and a positive rate".into(),
        ));
    }
    let server_options = ServerOptions::default();
    let token = options
        .authenticated
        .then(|| AuthToken::new(LOAD_TOKEN, "LOAD_TOKEN").expect("a valid token"));
    let mut server = SocketServer::bind_with(
        SocketAddr::from(([127, 0, 0, 1], 0)),
        server_options,
        token.clone(),
    )
    .map_err(|e| super::BenchError::Options(e.to_string()))?;
    let rss_before = rss_kib();
    let start = Instant::now();
    let sh = Arc::new(Shared::new(
        server.local_addr(),
        options,
        server_options.max_line,
        token,
    ));

    let finished = Arc::new(AtomicBool::new(false));
    let peak = Arc::new(AtomicU64::new(rss_before.unwrap_or(0)));
    let sampler = {
        let (finished, peak) = (finished.clone(), peak.clone());
        std::thread::spawn(move || {
            while !finished.load(Ordering::SeqCst) {
                if let Some(k) = rss_kib() {
                    peak.fetch_max(k, Ordering::Relaxed);
                }
                std::thread::sleep(Duration::from_millis(10));
            }
        })
    };

    let handles = spawn_clients(&sh, options.clients)?;

    let consumer_done = AtomicBool::new(false);
    let consumed = std::thread::scope(|scope| {
        let consumer = scope.spawn(|| consume(&server, &sh, options.clients, &consumer_done));
        let results: Vec<Option<SenderResult>> = handles
            .into_iter()
            .map(|h| h.join().unwrap_or(None))
            .collect();
        consumer_done.store(true, Ordering::SeqCst);
        (results, consumer.join())
    });
    let (results, consumed) = consumed;
    let consumed = consumed
        .map_err(|_| super::BenchError::Options("socket load: consumer panicked".into()))?;
    let elapsed = start.elapsed();
    let stats = server.stats();
    server.shutdown();
    drop(server);
    finished.store(true, Ordering::SeqCst);
    let _ = sampler.join();
    let rss_after = rss_kib();

    let senders: Vec<SenderResult> = results
        .into_iter()
        .enumerate()
        .filter(|&(i, _)| Manner::of(i).is_sender())
        .map(|(i, r)| {
            let mut r = r.unwrap_or_else(|| SenderResult::panicked(i));
            r.recorded = consumed.recorded[i];
            r.mismatched = consumed.mismatched[i];
            r
        })
        .collect();
    let mut lat = consumed.latencies;
    lat.sort();
    let pick = |q: f64| {
        lat.get(((lat.len() as f64 - 1.0) * q).round() as usize)
            .copied()
            .unwrap_or_default()
    };
    let connections = [Manner::SlowReader, Manner::Garbage, Manner::Vanisher]
        .into_iter()
        .map(|m| (m, sh.connections[manner_slot(m)].load(Ordering::Relaxed)))
        .collect();
    Ok(LoadReport {
        options: *options,
        server: server_options,
        senders,
        connections,
        garbage_replies: sh.garbage_replies.load(Ordering::Relaxed),
        longest_reply: sh.longest_reply.load(Ordering::Relaxed) as usize,
        foreign_frames: consumed.foreign,
        stats,
        rss_before_kib: rss_before,
        rss_peak_kib: rss_before.map(|_| peak.load(Ordering::Relaxed)),
        rss_after_kib: rss_after,
        p50: pick(0.5),
        p99: pick(0.99),
        max: lat.last().copied().unwrap_or_default(),
        elapsed,
        problems: consumed.problems,
    })
}
