//! `faplay send`: a `.fap` file paced at its frame rate to a listening faplay.

use super::auth_token::AuthToken;
use super::source_socket::SocketError;
use crate::fap::{FapStream, write_frame, write_header};
use std::io::{BufRead, BufReader, Write};
use std::net::{Shutdown, SocketAddr, TcpStream};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// What a send did: frames written and the server's `error:` replies.
#[derive(Debug, Clone, Default)]
pub struct SendReport {
    pub frames: usize,
    pub replies: Vec<String>,
}

/// Sends `stream` to `addr`, frame k at `k / fps` seconds after the start (monotonic clock,
/// no drift), forever with `looped` until `stop` is set. `fps` `None`: the header's rate.
/// With `token`, the first line is its `# auth TOKEN` line.
pub fn send_stream(
    stream: &FapStream,
    addr: SocketAddr,
    fps: Option<f32>,
    looped: bool,
    token: Option<&AuthToken>,
    stop: &AtomicBool,
) -> Result<SendReport, SocketError> {
    let io = |source| SocketError::Io { addr, source };
    let socket =
        TcpStream::connect(addr).map_err(|source| SocketError::Connect { addr, source })?;
    let _ = socket.set_nodelay(true);
    let replies = Arc::new(std::sync::Mutex::new(Vec::new()));
    let reader = {
        let socket = socket.try_clone().map_err(io)?;
        let replies = replies.clone();
        std::thread::spawn(move || {
            for line in BufReader::new(socket).lines().map_while(Result::ok) {
                if let Ok(mut r) = replies.lock() {
                    if r.len() < 1000 {
                        r.push(line);
                    }
                }
            }
        })
    };
    let rate = fps
        .or(stream.header.as_ref().map(|h| h.fps))
        .filter(|f| f.is_finite() && *f > 0.0)
        .unwrap_or(25.0);
    let header = stream.header.clone().unwrap_or(crate::fap::FapHeader {
        version: "2.1".into(),
        name: "faplay-send".into(),
        fps: rate,
        frame_count: stream.frames.len() as u64,
    });
    let mut out = std::io::BufWriter::new(&socket);
    if let Some(token) = token {
        out.write_all(token.fap_line().as_bytes()).map_err(io)?;
    }
    let count = if looped {
        0
    } else {
        stream.frames.len() as u64
    };
    write_header(
        &mut out,
        &crate::fap::FapHeader {
            fps: rate,
            ..header
        },
        count,
    )
    .map_err(io)?;
    let start = Instant::now();
    let mut sent = 0usize;
    let written = (|| -> std::io::Result<()> {
        'outer: loop {
            for frame in &stream.frames {
                if stop.load(Ordering::SeqCst) {
                    break 'outer;
                }
                let due = start + Duration::from_secs_f64(sent as f64 / rate as f64);
                let now = Instant::now();
                if due > now {
                    out.flush()?;
                    std::thread::sleep(due - now);
                }
                write_frame(&mut out, frame)?;
                sent += 1;
            }
            if !looped || stream.frames.is_empty() {
                break;
            }
        }
        out.flush()
    })();
    drop(out);
    // Half-close, then wait for the server's last replies until it closes its side.
    let _ = socket.shutdown(Shutdown::Write);
    let _ = socket.set_read_timeout(Some(Duration::from_secs(2)));
    let _ = reader.join();
    let replies = replies.lock().map(|r| r.clone()).unwrap_or_default();
    // A server that closed on us said why in its last reply; an auth failure accepted nothing.
    let refused = replies
        .iter()
        .find(|r| r.starts_with("error: authentication"))
        .or(written.as_ref().err().and(replies.last()));
    if let Some(reply) = refused {
        return Err(SocketError::Refused {
            addr,
            reply: reply.clone(),
        });
    }
    written.map_err(io)?;
    Ok(SendReport {
        frames: sent,
        replies,
    })
}
