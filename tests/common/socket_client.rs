//! One client of the live socket, for the socket tests: connect, send, read until closed.

use faplay::player::{ServerOptions, SocketServer};
use std::io::{Read, Write};
use std::net::{Shutdown, SocketAddr, TcpStream};
use std::time::Duration;

/// A server on an ephemeral loopback port.
pub fn loopback_server(options: ServerOptions) -> SocketServer {
    SocketServer::bind("127.0.0.1:0".parse().unwrap(), options).unwrap()
}

/// Sends `bytes` on a fresh connection (a reset is ignored: the server may close first),
/// half-closes when `close`, and returns everything the server sent until it closed, waiting
/// at most `limit` for each read.
pub fn exchange(addr: SocketAddr, bytes: &[u8], close: bool, limit: Duration) -> String {
    let mut s = TcpStream::connect(addr).unwrap();
    let _ = s.write_all(bytes);
    if close {
        let _ = s.shutdown(Shutdown::Write);
    }
    read_until_closed(&mut s, limit)
}

/// Reads what the server sends until it closes the connection (each read bounded by `limit`).
pub fn read_until_closed(s: &mut TcpStream, limit: Duration) -> String {
    s.set_read_timeout(Some(limit)).unwrap();
    let mut bytes = Vec::new();
    let _ = s.read_to_end(&mut bytes);
    String::from_utf8_lossy(&bytes).into_owned()
}
