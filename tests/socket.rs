//! Live input over loopback: the same images as from the file, many clients at once, every
//! kind of bad input answered while the server keeps serving, clean shutdown.
use crate::common;

use common::socket_client::{loopback_server, read_until_closed};
use faplay::player::{Event, ServerOptions, SocketServer};
use std::io::{Read, Write};
use std::net::{Shutdown, SocketAddr, TcpStream};
use std::process::Child;
use std::time::{Duration, Instant};

/// Starts `faplay render --listen 0 …` and returns it with the address it printed.
fn start_listener(dir: &std::path::Path, extra: &[&str]) -> (Child, SocketAddr) {
    let mut args = vec![
        "render",
        "--listen",
        "127.0.0.1:0",
        "-o",
        dir.to_str().unwrap(),
        "--size",
        "64x64",
    ];
    args.extend_from_slice(extra);
    common::spawn_listening(&args)
}

fn wait(child: Child, limit: Duration) -> i32 {
    common::wait_exit(child, limit)
}

#[test]
fn a_stream_sent_over_loopback_records_the_frames_render_makes_from_the_file() {
    let stream = common::repo("fap_streams/song/basic_emotion.fap");
    let live = common::scratch("socket-live");
    let (child, addr) = start_listener(&live, &["--frames", "13"]);
    common::faplay_ok(&[
        "send",
        stream.to_str().unwrap(),
        "--to",
        &addr.to_string(),
        "--fps",
        "200",
    ]);
    assert_eq!(wait(child, Duration::from_secs(120)), 0);
    common::assert_same_as_file_render(&stream, &live, &common::scratch("socket-file"), 13);
}

#[test]
fn sigterm_writes_every_frame_already_received() {
    let dir = common::scratch("socket-sigterm");
    let (child, addr) = start_listener(&dir, &[]);
    let mut s = TcpStream::connect(addr).unwrap();
    for i in 0..5 {
        writeln!(s, "{{\"faps\": {{\"open_jaw\": {}}}}}", 100 * i).unwrap();
    }
    s.flush().unwrap();
    // Let the frames arrive, then terminate while the client is still connected.
    let deadline = Instant::now() + Duration::from_secs(60);
    while faplay::player::existing_frames(&dir) < 5 && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(50));
    }
    let ok = std::process::Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
    assert_eq!(
        wait(child, Duration::from_secs(30)),
        0,
        "SIGTERM is a clean stop"
    );
    assert_eq!(faplay::player::existing_frames(&dir), 5);
    let leftovers = std::fs::read_dir(&dir)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .contains("partial")
        })
        .count();
    assert_eq!(leftovers, 0, "no half-written files");
}

#[test]
fn idle_stops_a_recorder_that_no_client_visits() {
    let dir = common::scratch("socket-idle");
    let (child, _addr) = start_listener(&dir, &["--idle", "0.3"]);
    assert_eq!(wait(child, Duration::from_secs(60)), 0);
    assert_eq!(faplay::player::existing_frames(&dir), 0);
}

fn server() -> SocketServer {
    loopback_server(ServerOptions {
        max_line: 4096,
        ..Default::default()
    })
}

/// Collects events until `frames` frames arrived (or a timeout).
fn collect(server: &SocketServer, frames: usize) -> Vec<Event> {
    let mut got = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(20);
    while got
        .iter()
        .filter(|e| matches!(e, Event::Frame { .. }))
        .count()
        < frames
        && Instant::now() < deadline
    {
        if let Ok(e) = server.events().recv_timeout(Duration::from_millis(50)) {
            got.push(e);
        }
    }
    got
}

#[test]
fn concurrent_clients_each_arrive_complete_and_in_order() {
    let server = server();
    let addr = server.local_addr();
    let clients: Vec<_> = (0..8)
        .map(|c| {
            std::thread::spawn(move || {
                let mut s = TcpStream::connect(addr).unwrap();
                for i in 0..50 {
                    writeln!(s, "{{\"faps\": {{\"{}\": {}}}}}", 3 + c, i).unwrap();
                }
            })
        })
        .collect();
    clients.into_iter().for_each(|h| h.join().unwrap());
    let events = collect(&server, 400);
    let mut per_client: std::collections::HashMap<u64, Vec<f32>> = Default::default();
    for e in &events {
        if let Event::Frame { client, frame, .. } = e {
            let fap = frame.mask.iter().next().unwrap();
            per_client
                .entry(*client)
                .or_default()
                .push(frame.values[fap as usize - 1]);
        }
    }
    assert_eq!(per_client.len(), 8);
    for v in per_client.values() {
        assert_eq!(v, &(0..50).map(|i| i as f32).collect::<Vec<_>>());
    }
}

/// Sends `bytes` on a fresh connection, half-closes, returns the server's reply lines.
fn exchange(addr: SocketAddr, bytes: &[u8]) -> Vec<String> {
    common::socket_client::exchange(addr, bytes, true, Duration::from_secs(10))
        .lines()
        .map(str::to_string)
        .collect()
}

#[test]
fn bad_input_gets_an_error_line_and_the_server_keeps_serving() {
    let server = server();
    let addr = server.local_addr();
    let mask_one = |fap: usize| {
        (1..=68)
            .map(|i| if i == fap { "1" } else { "0" })
            .collect::<Vec<_>>()
            .join(" ")
    };
    let long = format!(
        "{{\"faps\": {{\"open_jaw\": 1}}, \"pad\": \"{}\"}}\n",
        "x".repeat(10_000)
    );
    let cases: Vec<(Vec<u8>, &str)> = vec![
        (
            b"{\"faps\": {\"smile\": 3}}\n".to_vec(),
            "unknown FAP \"smile\"",
        ),
        (b"{\"faps\": {\"open_jaw\": 1e9}}\n".to_vec(), "beyond"),
        (b"{ not json\n".to_vec(), "not JSON"),
        (long.into_bytes(), "longer than 4096 bytes"),
        (
            format!("{}\n0 NaN\n", mask_one(3)).into_bytes(),
            "not finite",
        ),
        (format!("{}\n0 99999\n", mask_one(3)).into_bytes(), "beyond"),
        (
            format!("{}\n0 1 2\n", mask_one(3)).into_bytes(),
            "expected 1",
        ),
        (b"\x00\xff\x13garbage\x01\n\x7f\n".to_vec(), "error"),
        (format!("{}\n", mask_one(3)).into_bytes(), "truncated"),
    ];
    for (bytes, want) in &cases {
        // A well-behaved client alongside each bad one is still served.
        let good = std::thread::spawn(move || exchange(addr, b"{\"faps\": {\"open_jaw\": 5}}\n"));
        let replies = exchange(addr, bytes);
        assert!(
            replies
                .iter()
                .any(|l| l.starts_with("error: ") && l.contains(want)),
            "{want:?}: {replies:?}"
        );
        assert!(
            good.join().unwrap().is_empty(),
            "the good client got no errors"
        );
    }
    // The good clients' frames all arrived, the bad ones' none.
    let events = collect(&server, cases.len());
    let frames: Vec<f32> = events
        .iter()
        .filter_map(|e| match e {
            Event::Frame { frame, .. } => frame.value(3),
            _ => None,
        })
        .collect();
    assert!(
        frames.iter().filter(|&&v| v == 5.0).count() == cases.len(),
        "{frames:?}"
    );
    // A bad line does not end the connection: the next good line still counts.
    let replies = exchange(
        addr,
        b"{\"faps\": {\"nope\": 1}}\n{\"faps\": {\"open_jaw\": 7}}\n",
    );
    assert_eq!(replies.len(), 1);
    assert!(
        collect(&server, 1)
            .iter()
            .any(|e| matches!(e, Event::Frame { frame, .. } if frame.value(3) == Some(7.0)))
    );
}

#[test]
fn a_client_that_never_reads_its_replies_harms_no_one() {
    let server = server();
    let addr = server.local_addr();
    // Thousands of bad lines, replies never read: the server mutes it and eventually closes it.
    let spammer = std::thread::spawn(move || {
        let mut s = TcpStream::connect(addr).unwrap();
        let line = b"{\"faps\": {\"smile\": 1}}\n".repeat(200);
        for _ in 0..50 {
            if s.write_all(&line).is_err() {
                break;
            }
        }
    });
    let replies = exchange(addr, b"{\"faps\": {\"open_jaw\": 9}}\n");
    assert!(replies.is_empty());
    assert!(
        collect(&server, 1)
            .iter()
            .any(|e| matches!(e, Event::Frame { frame, .. } if frame.value(3) == Some(9.0)))
    );
    spammer.join().unwrap();
}

/// Regression: an error reply quoted the offending input whole, so a 10 kB unknown FAP name
/// came back as a 3 kB reply (as long as the line, for every bad line). Replies are now cut
/// at `MAX_REPLY` bytes.
#[test]
fn a_reply_quoting_a_huge_fap_name_is_cut_to_max_reply() {
    let server = server();
    let name = "n".repeat(3000);
    let replies = exchange(
        server.local_addr(),
        format!(
            "{{\"faps\": {{\"{name}\": 1}}}}\n{{\"faps\": {{\"3\": \"{}\"}}}}\n",
            "é".repeat(500)
        )
        .as_bytes(),
    );
    assert_eq!(replies.len(), 2, "{replies:?}");
    for r in &replies {
        assert!(r.starts_with("error: ") && r.ends_with(" …"), "{r}");
        assert!(
            r.len() + 1 <= faplay::player::MAX_REPLY,
            "{} bytes",
            r.len() + 1
        );
    }
    assert!(replies[0].contains("unknown FAP \"nnnn"));
}

/// Ctrl-C is SIGINT (the SIGTERM test above covers `kill`). The interrupt comes while most
/// of the 120 frames are still queued for rendering: the server has read them all (it closed
/// the connection after the last), so all 120 are written.
#[test]
fn ctrl_c_writes_every_frame_received_even_those_still_queued() {
    let dir = common::scratch("socket-sigint");
    let (child, addr) = start_listener(&dir, &[]);
    let mut s = TcpStream::connect(addr).unwrap();
    let lines: String = (0..120)
        .map(|i| format!("{{\"faps\": {{\"open_jaw\": {}}}}}\n", 10 * i))
        .collect();
    s.write_all(lines.as_bytes()).unwrap();
    s.shutdown(Shutdown::Write).unwrap();
    // The server closes once it has read (and queued) every line.
    s.set_read_timeout(Some(Duration::from_secs(60))).unwrap();
    let mut replies = String::new();
    s.read_to_string(&mut replies).unwrap();
    assert_eq!(replies, "", "no errors");
    let before = faplay::player::existing_frames(&dir);
    println!("{before} of 120 frames on disk at the interrupt");
    let ok = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
    assert_eq!(
        wait(child, Duration::from_secs(120)),
        0,
        "Ctrl-C is a clean stop"
    );
    assert_eq!(
        faplay::player::existing_frames(&dir),
        120,
        "{before} were on disk at the interrupt"
    );
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| !faplay::player::is_frame_name(n))
        .collect();
    assert!(names.is_empty(), "only frames in the folder: {names:?}");
}

#[test]
fn render_listen_never_writes_into_a_folder_holding_frames_without_force() {
    let dir = common::scratch("socket-refuse");
    let frame = dir.join("000000.png");
    std::fs::write(&frame, b"an earlier take").unwrap();
    let out = common::faplay()
        .args([
            "render",
            "--listen",
            "127.0.0.1:0",
            "-o",
            dir.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("already holds 1 frames") && err.contains("--force"),
        "{err}"
    );
    assert_eq!(std::fs::read(&frame).unwrap(), b"an earlier take");
}

fn server_with_idle_timeout(idle_timeout: Duration) -> SocketServer {
    loopback_server(ServerOptions {
        idle_timeout,
        ..Default::default()
    })
}

/// Silent, one byte (either protocol's first byte) and a trickle that never completes a line:
/// each is told why and closed once `idle_timeout` passes without a complete line or frame.
#[test]
fn a_client_that_completes_nothing_is_told_and_closed_after_the_idle_timeout() {
    const IDLE: Duration = Duration::from_millis(300);
    let server = server_with_idle_timeout(IDLE);
    let addr = server.local_addr();
    let drain = server.events().clone();
    std::thread::spawn(move || for _ in drain {});
    let cases: [(&str, &[u8]); 4] = [
        ("silent", b""),
        ("one JSON byte", b"{"),
        ("one .fap byte", b"0"),
        ("trickle", b"1 "),
    ];
    for (what, first) in cases {
        let mut s = TcpStream::connect(addr).unwrap();
        let start = Instant::now();
        s.write_all(first).unwrap();
        if what == "trickle" {
            // A byte every 50 ms, far quicker than the timeout, but never a line end.
            while start.elapsed() < 3 * IDLE && s.write_all(b"0 ").is_ok() {
                std::thread::sleep(Duration::from_millis(50));
            }
        }
        let reply = read_until_closed(&mut s, Duration::from_secs(10));
        let took = start.elapsed();
        assert!(
            reply.starts_with("error: idle") && reply.contains("0.3 s"),
            "{what}: {reply:?}"
        );
        assert!(
            took >= IDLE && took < Duration::from_secs(5),
            "{what}: closed after {took:?}"
        );
    }
    assert_eq!(server.stats().closed_idle, cases.len() as u64);
}

/// 300 connections that send nothing or one byte take every slot (256) and more, yet a
/// well-behaved client that retries when told `server full` is served once the idle timeout
/// frees a slot, and every frame it sends arrives, in order, though it sends them over longer
/// than the timeout.
#[test]
fn silent_connections_cannot_lock_out_a_client_that_retries_when_the_server_is_full() {
    const SILENT: usize = 300;
    const FRAMES: usize = 10;
    const IDLE: Duration = Duration::from_millis(500);
    const GAP: Duration = Duration::from_millis(100);
    let server = server_with_idle_timeout(IDLE);
    let addr = server.local_addr();
    let max_clients = ServerOptions::default().max_clients;
    let mut events = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(20);
    // Accepted or refused so far. Connecting is paced to stay within the listen backlog (128):
    // a connection beyond it waits a second for a SYN-ACK retry, long after the first ones
    // timed out, and the slots would never all be held at once.
    let accounted = || {
        let s = server.stats();
        s.connections + s.refused
    };
    let mut wait_until_accounted = |n: usize| {
        while accounted() < n as u64 && Instant::now() < deadline {
            if let Ok(e) = server.events().recv_timeout(Duration::from_millis(1)) {
                events.push(e);
            }
        }
    };
    let opened = Instant::now();
    let mut silent = Vec::new();
    for i in 0..SILENT {
        wait_until_accounted(i.saturating_sub(32));
        let mut s = TcpStream::connect(addr).unwrap();
        match i % 3 {
            0 => {}
            1 => s.write_all(b"{").unwrap(),
            _ => s.write_all(b"1").unwrap(),
        }
        silent.push(s);
    }
    wait_until_accounted(SILENT);
    let setup = opened.elapsed();
    let client = std::thread::spawn(move || {
        let mut refusals = 0;
        for _attempt in 0..200 {
            let Ok(mut s) = TcpStream::connect(addr) else {
                std::thread::sleep(Duration::from_millis(20));
                continue;
            };
            // A refusal comes at once; silence means this connection is being served.
            s.set_read_timeout(Some(Duration::from_millis(50))).unwrap();
            let mut first = [0u8; 64];
            if let Ok(n) = s.read(&mut first) {
                let text = String::from_utf8_lossy(&first[..n]);
                assert!(n == 0 || text.contains("server full"), "{text:?}");
                refusals += 1;
                std::thread::sleep(Duration::from_millis(20));
                continue;
            }
            let mut sent = true;
            for i in 0..FRAMES {
                let line = format!("{{\"faps\": {{\"open_jaw\": {i}}}}}\n");
                sent &= s.write_all(line.as_bytes()).is_ok();
                std::thread::sleep(GAP);
            }
            let _ = s.shutdown(Shutdown::Write);
            let reply = read_until_closed(&mut s, Duration::from_secs(10));
            if reply.contains("server full") {
                // Refused after all, later than the probe waited.
                refusals += 1;
                continue;
            }
            assert!(sent && reply.is_empty(), "served, yet {reply:?}");
            return refusals;
        }
        panic!("never served in 200 attempts");
    });
    while !(client.is_finished()
        && events
            .iter()
            .filter(|e| matches!(e, Event::Frame { .. }))
            .count()
            >= FRAMES)
        && Instant::now() < deadline
    {
        if let Ok(e) = server.events().recv_timeout(Duration::from_millis(20)) {
            events.push(e);
        }
    }
    let refusals = client.join().unwrap();
    let mut per_client: std::collections::HashMap<u64, Vec<f32>> = Default::default();
    for e in &events {
        if let Event::Frame { client, frame, .. } = e {
            per_client
                .entry(*client)
                .or_default()
                .push(frame.value(3).unwrap());
        }
    }
    let sent: Vec<f32> = (0..FRAMES).map(|i| i as f32).collect();
    assert_eq!(per_client.into_values().collect::<Vec<_>>(), vec![sent]);
    // The lock-out really happened: the slots were still held when the client first tried
    // (unless setting up took so long that the first silent ones had already timed out).
    if setup < IDLE / 2 {
        assert!(refusals > 0, "never told `server full` (setup {setup:?})");
    } else {
        println!("setup took {setup:?}: the client may have found a slot freed already");
    }
    // Every silent connection was closed by the server: idle or refused, never held.
    for (i, s) in silent.iter_mut().enumerate() {
        let reply = read_until_closed(s, Duration::from_secs(5));
        assert!(
            reply.starts_with("error: idle") || reply.starts_with("error: server full"),
            "silent connection {i}: {reply:?}"
        );
    }
    let stats = server.stats();
    println!("{stats:?}, {refusals} refusals, setup {setup:?}");
    assert!(stats.connections > max_clients as u64, "{stats:?}");
    assert_eq!(stats.closed_idle, stats.connections - 1, "{stats:?}");
}

/// Found by the one-hour soak: while the player stopped taking frames (a 90 s stall), the
/// readers blocked on the full queue, and once it drained each well-behaved sender was closed as
/// idle, though it was the server that had not read. Blocked time is not the client's.
#[test]
fn regression_a_sender_held_back_by_a_full_queue_is_not_closed_as_idle() {
    let server = SocketServer::bind(
        "127.0.0.1:0".parse().unwrap(),
        ServerOptions {
            queue: 1,
            idle_timeout: Duration::from_millis(300),
            ..Default::default()
        },
    )
    .unwrap();
    let mut s = TcpStream::connect(server.local_addr()).unwrap();
    for i in 0..5 {
        writeln!(s, "{{\"faps\": {{\"open_jaw\": {i}}}}}").unwrap();
    }
    // Nobody takes frames for 3 idle timeouts.
    std::thread::sleep(Duration::from_millis(1000));
    let events = collect(&server, 5);
    let frames = events
        .iter()
        .filter(|e| matches!(e, Event::Frame { .. }))
        .count();
    assert_eq!(frames, 5, "{events:?}");
    s.set_read_timeout(Some(Duration::from_millis(100)))
        .unwrap();
    let mut reply = String::new();
    let _ = s.read_to_string(&mut reply);
    assert!(!reply.contains("idle"), "{reply}");
}
