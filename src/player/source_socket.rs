//! FAP frames over TCP. Each connection's first byte picks its protocol: `{` starts JSON
//! lines (`fap::decode_json_line`), anything else is the `.fap` text form (optional header,
//! then a mask line and a value line per frame, so `cat x.fap | nc HOST PORT` works).
//!
//! Threads: one accepts, one reads per client. Frames go to the player on one bounded
//! channel; a reader blocks while it is full, so a fast sender is slowed by TCP back-pressure
//! instead of growing memory, and nothing is dropped. A bad line gets `error: <reason>` back
//! to that client only; replies have a write timeout, and a client that never reads them
//! stops getting them (they are dropped), so it harms no one else.
//!
//! With a token ([`SocketServer::bind_authenticated`]) a client's first line must carry it
//! (`{"auth": "TOKEN"}` or `# auth TOKEN`, see `auth_token.rs`) within the idle timeout; one
//! that does not is sent one `error:` line and closed before the player hears of it: no
//! `Connected` event, no frame.
//!
//! A client must keep completing lines (JSON) or frames (`.fap`): one that completes none for
//! [`ServerOptions::idle_timeout`] is told why and closed, so silent or trickling connections
//! cannot hold the `max_clients` slots forever.
//!
//! Memory per client is bounded whatever it sends: the socket's read buffer, one line of at
//! most [`ServerOptions::max_line`] bytes (the `.fap` decoder caps its own at
//! [`crate::fap::MAX_LINE_LEN`]), and one reply of at most [`MAX_REPLY`] bytes at a time.

use super::auth_token::{AuthForm, AuthToken, MAX_TOKEN_LEN, parse_auth_line};
use crate::fap::{FapDecoder, FapFrame, decode_json_line};
use crate::mpeg4;
use crossbeam_channel::{Receiver, SendTimeoutError, Sender, bounded};
use std::cell::Cell;
use std::io::{self, BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream, ToSocketAddrs};
use std::rc::Rc;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// What the server tells the player.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    Connected {
        client: u64,
        peer: SocketAddr,
    },
    /// A frame, in arrival order per client; `t` is the JSON protocol's stream time.
    Frame {
        client: u64,
        frame: FapFrame,
        t: Option<f64>,
    },
    Disconnected {
        client: u64,
    },
}

/// Longest error reply line: a reason quoting the client's input (an unknown 60 kB FAP name)
/// is cut here, so a reply never costs more than this however long the offending line was.
pub const MAX_REPLY: usize = 256;

/// Counts since the server started, all clients together (for load tests and the bench).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ServerStats {
    /// Connections served (not counting those refused as `server full`).
    pub connections: u64,
    /// Connections refused because `max_clients` were being served.
    pub refused: u64,
    /// Frames passed to the player.
    pub frames: u64,
    /// Bad lines or frames (each one answered unless that client was muted).
    pub errors: u64,
    /// Error replies written.
    pub replies: u64,
    /// Error replies dropped because the client was not reading them.
    pub replies_dropped: u64,
    /// Clients disconnected for sending `max_errors` errors.
    pub closed_for_errors: u64,
    /// Clients disconnected for completing no line or frame in `idle_timeout`.
    pub closed_idle: u64,
    /// Clients closed for a missing, malformed or wrong auth line (counted in no other field
    /// but `connections`).
    pub unauthenticated: u64,
}

#[derive(Default)]
struct Counters {
    connections: AtomicU64,
    refused: AtomicU64,
    frames: AtomicU64,
    errors: AtomicU64,
    replies: AtomicU64,
    replies_dropped: AtomicU64,
    closed_for_errors: AtomicU64,
    closed_idle: AtomicU64,
    unauthenticated: AtomicU64,
}

impl Counters {
    fn add(counter: &AtomicU64) {
        counter.fetch_add(1, Ordering::Relaxed);
    }

    fn snapshot(&self) -> ServerStats {
        let get = |c: &AtomicU64| c.load(Ordering::Relaxed);
        ServerStats {
            connections: get(&self.connections),
            refused: get(&self.refused),
            frames: get(&self.frames),
            errors: get(&self.errors),
            replies: get(&self.replies),
            replies_dropped: get(&self.replies_dropped),
            closed_for_errors: get(&self.closed_for_errors),
            closed_idle: get(&self.closed_idle),
            unauthenticated: get(&self.unauthenticated),
        }
    }
}

/// Limits that keep one client from harming the others.
#[derive(Debug, Clone, Copy)]
pub struct ServerOptions {
    /// Connections served at once; more are told `error: server full` and closed.
    pub max_clients: usize,
    /// Longest line accepted (longer lines are an error, read and discarded in bounded memory).
    pub max_line: usize,
    /// Frames waiting for the player, all clients together.
    pub queue: usize,
    /// A reply that cannot be written in this time is dropped, and the client gets no more.
    pub reply_timeout: Duration,
    /// Errors after which a client is disconnected.
    pub max_errors: usize,
    /// A client that completes no line (JSON) or frame (`.fap`) for this long is sent
    /// `error: idle …` and closed, whether it sent nothing, one byte, or trickles a line that
    /// never ends. [`Duration::ZERO`] means never (a trusted sender that may pause for good).
    ///
    /// The default, [`DEFAULT_IDLE_TIMEOUT`] (10 s), is hundreds of frame intervals for any
    /// live stream (40 ms at 25 fps; even a 1 fps sender completes ten frames in it), so no
    /// working sender comes near it, while a dead or silent peer frees its slot within
    /// seconds: 256 connections opened and left silent lock others out for 10 s, not for good.
    /// Someone typing JSON lines by hand (`nc HOST PORT`) may want it longer.
    pub idle_timeout: Duration,
}

/// [`ServerOptions::idle_timeout`]'s default; see there for why 10 s.
pub const DEFAULT_IDLE_TIMEOUT: Duration = Duration::from_secs(10);

impl Default for ServerOptions {
    fn default() -> Self {
        ServerOptions {
            max_clients: 256,
            max_line: crate::fap::MAX_LINE_LEN,
            queue: 256,
            reply_timeout: Duration::from_millis(200),
            max_errors: 100,
            idle_timeout: DEFAULT_IDLE_TIMEOUT,
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum SocketError {
    #[error("--listen {addr:?}: {message}")]
    Address { addr: String, message: String },
    #[error("cannot listen on {addr}: {source}")]
    Bind { addr: SocketAddr, source: io::Error },
    #[error("cannot connect to {addr}: {source}")]
    Connect { addr: SocketAddr, source: io::Error },
    #[error("{addr}: {source}")]
    Io { addr: SocketAddr, source: io::Error },
    /// The server turned the sender away (its reply, e.g. a failed authentication).
    #[error("{addr}: the server refused the stream: {reply}")]
    Refused { addr: SocketAddr, reply: String },
}

impl crate::exit::ExitCode for SocketError {
    fn exit_code(&self) -> i32 {
        match self {
            // A malformed address is a bad argument, not a network failure.
            SocketError::Address { .. } => crate::exit::USAGE,
            _ => crate::exit::NETWORK,
        }
    }
}

/// `5000` → 127.0.0.1:5000; `HOST:PORT` as given (listening beyond loopback is explicit).
pub fn parse_listen_addr(text: &str) -> Result<SocketAddr, SocketError> {
    let err = |message: String| SocketError::Address {
        addr: text.to_string(),
        message,
    };
    let t = text.trim();
    if let Ok(port) = t.parse::<u16>() {
        return Ok(SocketAddr::from(([127, 0, 0, 1], port)));
    }
    t.to_socket_addrs()
        .map_err(|e| err(format!("expected PORT or HOST:PORT ({e})")))?
        .next()
        .ok_or_else(|| err("the host resolves to no address".into()))
}

/// A listening server; dropping it (or [`SocketServer::shutdown`]) stops every thread.
pub struct SocketServer {
    addr: SocketAddr,
    events: Receiver<Event>,
    stop: Arc<AtomicBool>,
    accept: Option<JoinHandle<()>>,
    counters: Arc<Counters>,
}

impl SocketServer {
    /// A server any client may drive (check [`super::check_listen`] before binding beyond
    /// loopback).
    pub fn bind(addr: SocketAddr, options: ServerOptions) -> Result<SocketServer, SocketError> {
        Self::bind_with(addr, options, None)
    }

    /// A server only clients whose first line carries `token` may drive.
    pub fn bind_authenticated(
        addr: SocketAddr,
        options: ServerOptions,
        token: AuthToken,
    ) -> Result<SocketServer, SocketError> {
        Self::bind_with(addr, options, Some(token))
    }

    pub fn bind_with(
        addr: SocketAddr,
        options: ServerOptions,
        token: Option<AuthToken>,
    ) -> Result<SocketServer, SocketError> {
        let listener =
            TcpListener::bind(addr).map_err(|source| SocketError::Bind { addr, source })?;
        let addr = listener
            .local_addr()
            .map_err(|source| SocketError::Io { addr, source })?;
        // Non-blocking accept so the loop can notice `stop`.
        listener
            .set_nonblocking(true)
            .map_err(|source| SocketError::Io { addr, source })?;
        let (tx, events) = bounded(options.queue.max(1));
        let stop = Arc::new(AtomicBool::new(false));
        let counters = Arc::new(Counters::default());
        let accept = {
            let (stop, counters) = (stop.clone(), counters.clone());
            std::thread::Builder::new()
                .name("faplay-accept".into())
                .spawn(move || accept_loop(listener, tx, stop, counters, options, token))
                .map_err(|source| SocketError::Io { addr, source })?
        };
        Ok(SocketServer {
            addr,
            events,
            stop,
            accept: Some(accept),
            counters,
        })
    }

    /// What the server has done so far.
    pub fn stats(&self) -> ServerStats {
        self.counters.snapshot()
    }

    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    pub fn events(&self) -> &Receiver<Event> {
        &self.events
    }

    /// Stops accepting and reading; frames already queued stay readable from `events`.
    pub fn shutdown(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(h) = self.accept.take() {
            let _ = h.join();
        }
    }
}

impl Drop for SocketServer {
    fn drop(&mut self) {
        self.shutdown();
    }
}

fn accept_loop(
    listener: TcpListener,
    tx: Sender<Event>,
    stop: Arc<AtomicBool>,
    counters: Arc<Counters>,
    options: ServerOptions,
    token: Option<AuthToken>,
) {
    let token = token.map(Arc::new);
    let active = Arc::new(AtomicUsize::new(0));
    let mut readers: Vec<JoinHandle<()>> = Vec::new();
    let mut next_id = 0u64;
    while !stop.load(Ordering::SeqCst) {
        match listener.accept() {
            Ok((mut stream, peer)) => {
                let _ = stream.set_nonblocking(false);
                if active.load(Ordering::SeqCst) >= options.max_clients {
                    Counters::add(&counters.refused);
                    let _ = stream.set_write_timeout(Some(options.reply_timeout));
                    let _ = writeln!(
                        stream,
                        "error: server full ({} clients)",
                        options.max_clients
                    );
                    continue;
                }
                next_id += 1;
                Counters::add(&counters.connections);
                let (tx, stop, active) = (tx.clone(), stop.clone(), active.clone());
                let (counters, token) = (counters.clone(), token.clone());
                active.fetch_add(1, Ordering::SeqCst);
                let client = next_id;
                let spawned = std::thread::Builder::new()
                    .name(format!("faplay-client-{client}"))
                    .spawn(move || {
                        let auth = token.as_deref();
                        serve_client(client, peer, stream, &tx, &stop, &counters, options, auth);
                        active.fetch_sub(1, Ordering::SeqCst);
                    });
                match spawned {
                    Ok(h) => readers.push(h),
                    Err(_) => {
                        // Could not start a thread (resource limits): the connection is dropped.
                    }
                }
                readers.retain(|h| !h.is_finished());
            }
            Err(e) if e.kind() == io::ErrorKind::WouldBlock => {
                std::thread::sleep(Duration::from_millis(5))
            }
            Err(_) => std::thread::sleep(Duration::from_millis(20)),
        }
    }
    for h in readers {
        let _ = h.join();
    }
}

/// When one connection last completed a line or frame: its protocol loop marks progress, its
/// reader fails once `timeout` has passed without any.
struct Idle {
    /// `None`: never.
    timeout: Cell<Option<Duration>>,
    last: Cell<Instant>,
    expired: Cell<bool>,
}

impl Idle {
    fn new(timeout: Duration) -> Rc<Idle> {
        Rc::new(Idle {
            timeout: Cell::new((!timeout.is_zero()).then_some(timeout)),
            last: Cell::new(Instant::now()),
            expired: Cell::new(false),
        })
    }

    /// A line or frame was completed (good or bad).
    fn progress(&self) {
        self.last.set(Instant::now());
    }

    /// From now on, `timeout` (zero: never).
    fn set_timeout(&self, timeout: Duration) {
        self.timeout.set((!timeout.is_zero()).then_some(timeout));
    }

    fn check(&self) -> io::Result<()> {
        match self.timeout.get() {
            Some(t) if self.last.get().elapsed() >= t => {
                self.expired.set(true);
                Err(io::Error::new(io::ErrorKind::TimedOut, "idle timeout"))
            }
            _ => Ok(()),
        }
    }

    /// The socket's read timeout: the poll interval for `stop` and the idle deadline.
    fn poll(&self) -> Duration {
        let poll = Duration::from_millis(100);
        self.timeout
            .get()
            .map_or(poll, |t| t.min(poll))
            .max(Duration::from_millis(1))
    }
}

/// A socket reader that gives up (end of input) once `stop` is set, polling a read timeout,
/// and fails once the connection has been idle too long: checked before every read, so a
/// client trickling bytes that never complete a line is caught as well as a silent one.
struct StopAwareReader {
    stream: TcpStream,
    stop: Arc<AtomicBool>,
    idle: Rc<Idle>,
}

impl Read for StopAwareReader {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        loop {
            self.idle.check()?;
            match self.stream.read(buf) {
                Err(e)
                    if matches!(
                        e.kind(),
                        io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                    ) =>
                {
                    if self.stop.load(Ordering::SeqCst) {
                        return Ok(0);
                    }
                }
                other => return other,
            }
        }
    }
}

/// Error replies for one client, dropped once the client stops reading them.
struct Replies {
    stream: TcpStream,
    muted: bool,
    errors: usize,
    counters: Arc<Counters>,
}

impl Replies {
    /// Answers a bad line or frame.
    fn error(&mut self, reason: &str) {
        self.errors += 1;
        Counters::add(&self.counters.errors);
        self.send(reason);
    }

    /// Writes `error: <reason>` unless muted (best effort, within `reply_timeout`).
    fn send(&mut self, reason: &str) {
        if self.muted {
            Counters::add(&self.counters.replies_dropped);
            return;
        }
        let line = reply_line(reason);
        if self.stream.write_all(line.as_bytes()).is_err() {
            self.muted = true;
            Counters::add(&self.counters.replies_dropped);
        } else {
            Counters::add(&self.counters.replies);
        }
    }
}

/// `error: <reason>\n` on one line, at most [`MAX_REPLY`] bytes (cut at a character boundary).
fn reply_line(reason: &str) -> String {
    const PREFIX: &str = "error: ";
    const CUT: &str = " …";
    let mut line = String::with_capacity(MAX_REPLY);
    line.push_str(PREFIX);
    let room = MAX_REPLY - PREFIX.len() - 1;
    let mut chars = reason
        .chars()
        .map(|c| if c == '\n' || c == '\r' { ' ' } else { c });
    for c in chars.by_ref() {
        if line.len() + c.len_utf8() > PREFIX.len() + room {
            // Back off far enough for the cut mark.
            while line.len() + CUT.len() > PREFIX.len() + room {
                line.pop();
            }
            line.push_str(CUT);
            break;
        }
        line.push(c);
    }
    line.push('\n');
    line
}

#[allow(clippy::too_many_arguments)]
fn serve_client(
    client: u64,
    peer: SocketAddr,
    stream: TcpStream,
    tx: &Sender<Event>,
    stop: &Arc<AtomicBool>,
    counters: &Arc<Counters>,
    options: ServerOptions,
    token: Option<&AuthToken>,
) {
    // A token server never waits for good on a client that has not shown it: without an idle
    // timeout of its own, the default bounds the auth line.
    let auth_timeout = match (token, options.idle_timeout.is_zero()) {
        (Some(_), true) => DEFAULT_IDLE_TIMEOUT,
        _ => options.idle_timeout,
    };
    let idle = Idle::new(auth_timeout);
    let _ = stream.set_read_timeout(Some(idle.poll()));
    let Ok(write_half) = stream.try_clone() else {
        return;
    };
    let _ = write_half.set_write_timeout(Some(options.reply_timeout));
    let mut replies = Replies {
        stream: write_half,
        muted: false,
        errors: 0,
        counters: counters.clone(),
    };
    let mut reader = BufReader::new(StopAwareReader {
        stream,
        stop: stop.clone(),
        idle: idle.clone(),
    });
    // The auth line (either form) is replayed to a `.fap` decoder as the comment it is in
    // `.fap` text, and counted by the JSON reader, so replies number lines as the client sent.
    let mut replay = Vec::new();
    let mut json_lines_before = 0;
    if let Some(token) = token {
        match authenticate(&mut reader, token, &idle) {
            Ok(_) => {
                json_lines_before = 1;
                replay = token.fap_line().into_bytes();
            }
            Err(reason) => {
                Counters::add(&counters.unauthenticated);
                replies.send(&reason);
                close_after_reply(reader.get_mut());
                return;
            }
        }
        idle.progress();
        idle.set_timeout(options.idle_timeout);
    }
    let send = |event: Event| -> bool {
        let is_frame = matches!(event, Event::Frame { .. });
        let mut event = event;
        loop {
            match tx.send_timeout(event, Duration::from_millis(100)) {
                Ok(()) => {
                    if is_frame {
                        Counters::add(&counters.frames);
                        // Time spent blocked on a full queue is the player's, not the client's:
                        // without this a sender held back by back-pressure for the idle timeout
                        // was closed as idle (found by the one-hour soak).
                        idle.progress();
                    }
                    return true;
                }
                Err(SendTimeoutError::Timeout(e)) if !stop.load(Ordering::SeqCst) => event = e,
                Err(_) => return false,
            }
        }
    };
    if !send(Event::Connected { client, peer }) {
        return;
    }
    let first = match reader.fill_buf() {
        Ok(b) => b.first().copied(),
        Err(_) => None,
    };
    let name = format!("tcp:{peer}");
    match first {
        None => {}
        Some(b'{') => serve_json(
            client,
            &mut reader,
            json_lines_before,
            &idle,
            &mut replies,
            &send,
            options,
        ),
        Some(_) => serve_fap_text(
            client,
            io::Cursor::new(replay).chain(reader),
            &name,
            &idle,
            &mut replies,
            &send,
            options,
        ),
    }
    if idle.expired.get() {
        Counters::add(&counters.closed_idle);
        replies.send(&format!(
            "idle: no complete line or frame in {} s; closing the connection",
            options.idle_timeout.as_secs_f64()
        ));
    }
    let _ = send(Event::Disconnected { client });
}

/// Reads the first line and checks the token it offers; `Err` is the reply.
fn authenticate(
    reader: &mut BufReader<StopAwareReader>,
    token: &AuthToken,
    idle: &Idle,
) -> Result<AuthForm, String> {
    const EXPECTED: &str =
        "the first line must be {\"auth\": \"TOKEN\"} (JSON lines) or # auth TOKEN (.fap text)";
    let mut line = Vec::new();
    // The longest auth line is the JSON form around the longest token, with some spaces.
    match read_bounded_line(reader, &mut line, MAX_TOKEN_LEN + 64) {
        Ok(LineRead::Line) => {}
        Ok(LineRead::TooLong) => return Err(format!("authentication failed: {EXPECTED}")),
        Ok(LineRead::End) => return Err(format!("authentication required: {EXPECTED}")),
        Err(_) if idle.expired.get() => {
            return Err(format!(
                "authentication required: no auth line in {} s; {EXPECTED}",
                idle.timeout.get().unwrap_or_default().as_secs_f64()
            ));
        }
        Err(e) => return Err(format!("authentication failed: {e}")),
    }
    match parse_auth_line(&line) {
        None => Err(format!("authentication failed: {EXPECTED}")),
        Some((form, offered)) if token.matches(offered.as_bytes()) => Ok(form),
        Some(_) => Err("authentication failed: wrong token".into()),
    }
}

/// Lets a reply reach a client that is still sending: closing with unread input makes the
/// kernel reset the connection, which can discard the reply before the client reads it. So
/// half-close, then read and drop what is in flight for a moment (bounded in time and bytes).
fn close_after_reply(stream: &mut StopAwareReader) {
    let _ = stream.stream.shutdown(std::net::Shutdown::Write);
    let until = Instant::now() + Duration::from_millis(200);
    let mut sink = [0u8; 4096];
    let mut left = 256 * 1024usize;
    let _ = stream
        .stream
        .set_read_timeout(Some(Duration::from_millis(20)));
    while Instant::now() < until && left > 0 {
        match stream.stream.read(&mut sink) {
            Ok(0) => break,
            Ok(n) => left = left.saturating_sub(n),
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                ) => {}
            Err(_) => break,
        }
    }
}

fn too_many(replies: &mut Replies, options: &ServerOptions) -> bool {
    if replies.errors >= options.max_errors {
        replies.error(&format!(
            "{} errors; closing the connection",
            replies.errors
        ));
        Counters::add(&replies.counters.closed_for_errors);
        return true;
    }
    false
}

fn serve_fap_text(
    client: u64,
    reader: impl BufRead,
    name: &str,
    idle: &Idle,
    replies: &mut Replies,
    send: &dyn Fn(Event) -> bool,
    options: ServerOptions,
) {
    let mut decoder = FapDecoder::new(reader, name.to_string());
    loop {
        let next = decoder.next_frame();
        if !matches!(&next, Err(e) if matches!(e.kind, crate::fap::FapErrorKind::Io(_))) {
            idle.progress();
        }
        match next {
            Ok(Some(frame)) => match check_range(&frame) {
                Ok(()) => {
                    if !send(Event::Frame {
                        client,
                        frame,
                        t: None,
                    }) {
                        return;
                    }
                }
                Err(reason) => replies.error(&format!("line {}: {reason}", decoder.line())),
            },
            Ok(None) => return,
            Err(e) => {
                let go_on = decoder.resume_after(&e);
                if !matches!(e.kind, crate::fap::FapErrorKind::Io(_)) {
                    // `tcp:PEER:LINE: message` without the peer: the client knows who it is.
                    replies.error(&format!("line {}: {}", e.line, e.kind));
                }
                if !go_on {
                    return;
                }
            }
        }
        if too_many(replies, &options) {
            return;
        }
    }
}

/// `lines_before`: lines already read (the auth line), so replies number lines as sent.
fn serve_json(
    client: u64,
    reader: &mut BufReader<StopAwareReader>,
    lines_before: usize,
    idle: &Idle,
    replies: &mut Replies,
    send: &dyn Fn(Event) -> bool,
    options: ServerOptions,
) {
    let mut line = Vec::new();
    let mut number = 0i64;
    let mut line_no = lines_before;
    loop {
        line_no += 1;
        match read_bounded_line(reader, &mut line, options.max_line) {
            Ok(LineRead::End) => return,
            Ok(LineRead::TooLong) => {
                idle.progress();
                replies.error(&format!(
                    "line {line_no}: longer than {} bytes",
                    options.max_line
                ))
            }
            Ok(LineRead::Line) => {
                let text = String::from_utf8_lossy(&line);
                // Blank lines are no progress: they cannot keep a connection open.
                if text.trim().is_empty() {
                    continue;
                }
                idle.progress();
                match decode_json_line(&text, number) {
                    Ok(j) => {
                        number += 1;
                        if !send(Event::Frame {
                            client,
                            frame: j.frame,
                            t: j.t,
                        }) {
                            return;
                        }
                    }
                    Err(reason) => replies.error(&format!("line {line_no}: {reason}")),
                }
            }
            Err(_) => return,
        }
        if too_many(replies, &options) {
            return;
        }
    }
}

enum LineRead {
    Line,
    TooLong,
    End,
}

/// Reads one `\n`-terminated line into `buf` (without the line end), never holding more than
/// `max` bytes: a longer line is consumed and reported.
fn read_bounded_line(
    reader: &mut impl BufRead,
    buf: &mut Vec<u8>,
    max: usize,
) -> io::Result<LineRead> {
    buf.clear();
    let mut too_long = false;
    let mut any = false;
    loop {
        let chunk = reader.fill_buf()?;
        if chunk.is_empty() {
            return Ok(if !any {
                LineRead::End
            } else if too_long {
                LineRead::TooLong
            } else {
                LineRead::Line
            });
        }
        any = true;
        let (take, newline) = match chunk.iter().position(|&b| b == b'\n') {
            Some(i) => (i, true),
            None => (chunk.len(), false),
        };
        if !too_long && buf.len() + take <= max {
            buf.extend_from_slice(&chunk[..take]);
        } else {
            too_long = true;
            buf.clear();
        }
        reader.consume(take + newline as usize);
        if newline {
            if buf.last() == Some(&b'\r') {
                buf.pop();
            }
            return Ok(if too_long {
                LineRead::TooLong
            } else {
                LineRead::Line
            });
        }
    }
}

/// Live values must stay within 4 × the standard's coding range (`mpeg4::live_bound`).
fn check_range(frame: &FapFrame) -> Result<(), String> {
    for fap in frame.mask.iter().filter(|&f| f > 2) {
        let v = frame.values[fap as usize - 1];
        let bound = mpeg4::live_bound(fap).unwrap_or(f32::INFINITY);
        if v.abs() > bound {
            return Err(format!(
                "FAP {fap} ({}) = {v} is beyond ±{bound} (4 × the standard's coding range)",
                mpeg4::FAPS[fap as usize - 1].name
            ));
        }
    }
    Ok(())
}
