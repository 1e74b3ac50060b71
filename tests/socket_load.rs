//! The socket server under load in CI: 100 clients on loopback for 2 s (well-behaved JSON and
//! `.fap` senders at 60 Hz, slow readers, garbage, vanishers). Every well-behaved sender's
//! frames are recorded exactly and in order, replies stay bounded, and resident memory stays
//! under the stated bound. `faplay bench socket-load` runs the 30 s version.
mod common;
#[path = "../testkit/mod.rs"]
mod testkit;

use faplay::player::{Event, ServerOptions, SocketServer};
use std::io::{Read, Write};
use std::net::{Shutdown, TcpStream};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};
use testkit::{LoadOptions, Manner, rss_kib, socket_load};

/// Both tests measure the whole process's RSS: they take turns.
static RSS: Mutex<()> = Mutex::new(());

#[test]
fn a_hundred_mixed_clients_leave_every_well_behaved_sender_served_exactly() {
    let _turn = RSS.lock().unwrap_or_else(|e| e.into_inner());
    let options = LoadOptions::quick();
    let report = socket_load(&options).unwrap();
    println!("{report}");
    let failures = report.failures();
    assert!(failures.is_empty(), "{failures:#?}\n{report}");
    // The run exercised what it claims to: senders of both protocols sent at about 60 Hz,
    // and every kind of misbehaviour connected and was answered.
    let senders = (0..options.clients)
        .filter(|&i| Manner::of(i).is_sender())
        .count();
    assert_eq!(report.senders.len(), senders);
    let expected = options.rate * options.duration.as_secs_f64();
    for s in &report.senders {
        assert!(
            s.sent as f64 >= 0.5 * expected,
            "{:?} sent only {} of about {expected}",
            s.manner,
            s.sent
        );
    }
    for m in [Manner::SlowReader, Manner::Garbage, Manner::Vanisher] {
        assert!(report.connections[&m] > 0, "{m:?} never connected");
    }
    assert!(report.garbage_replies > 0, "garbage got no error replies");
    assert!(
        report.stats.closed_for_errors > 0,
        "no slow reader was closed"
    );
    assert!(report.rss_peak_kib.is_some(), "no /proc/self/status");
}

/// 48 MiB without a line end, in each protocol, then a good frame on the same connection:
/// the server holds at most one capped line (64 KiB) of it, answers one error, and records
/// the frame after it. Without the cap the buffer would grow by the whole 48 MiB.
#[test]
fn a_line_that_never_ends_holds_bounded_memory_and_the_connection_goes_on() {
    let _turn = RSS.lock().unwrap_or_else(|e| e.into_inner());
    const ENDLESS: usize = 48 << 20;
    const BOUND_KIB: u64 = 16 * 1024;
    let mask_jaw: String = (1..=68)
        .map(|i| if i == 3 { "1" } else { "0" })
        .collect::<Vec<_>>()
        .join(" ");
    let cases = [
        (
            "JSON",
            b"{\"faps\": {\"".to_vec(),
            "{\"faps\": {\"open_jaw\": 5}}\n".to_string(),
        ),
        (".fap", b"1 1 1 ".to_vec(), format!("{mask_jaw}\n0 5\n")),
    ];
    for (protocol, prefix, good) in cases {
        let server =
            SocketServer::bind("127.0.0.1:0".parse().unwrap(), ServerOptions::default()).unwrap();
        let addr = server.local_addr();
        let before = rss_kib().unwrap();
        let peak = AtomicU64::new(before);
        let done = AtomicBool::new(false);
        let (replies, events) = std::thread::scope(|scope| {
            scope.spawn(|| {
                while !done.load(Ordering::SeqCst) {
                    peak.fetch_max(rss_kib().unwrap(), Ordering::Relaxed);
                    std::thread::sleep(Duration::from_millis(5));
                }
            });
            let client = scope.spawn(|| {
                let mut s = TcpStream::connect(addr).unwrap();
                s.write_all(&prefix).unwrap();
                let chunk = vec![b'7'; 1 << 20];
                for _ in 0..ENDLESS >> 20 {
                    s.write_all(&chunk).unwrap();
                }
                s.write_all(b"\n").unwrap();
                s.write_all(good.as_bytes()).unwrap();
                s.shutdown(Shutdown::Write).unwrap();
                s.set_read_timeout(Some(Duration::from_secs(60))).unwrap();
                let mut text = String::new();
                let _ = s.read_to_string(&mut text);
                text
            });
            let mut events = Vec::new();
            let deadline = Instant::now() + Duration::from_secs(120);
            while !events
                .iter()
                .any(|e| matches!(e, Event::Disconnected { .. }))
                && Instant::now() < deadline
            {
                if let Ok(e) = server.events().recv_timeout(Duration::from_millis(50)) {
                    events.push(e);
                }
            }
            let replies = client.join().unwrap();
            done.store(true, Ordering::SeqCst);
            (replies, events)
        });
        let growth = peak.load(Ordering::Relaxed).saturating_sub(before);
        assert!(
            growth <= BOUND_KIB,
            "{protocol}: RSS grew by {growth} KiB for an endless line (bound {BOUND_KIB} KiB)"
        );
        let errors: Vec<&str> = replies.lines().collect();
        assert!(
            errors.len() == 1 && errors[0].starts_with("error: ") && errors[0].contains("long"),
            "{protocol}: {errors:?}"
        );
        let frames: Vec<_> = events
            .iter()
            .filter_map(|e| match e {
                Event::Frame { frame, .. } => Some(frame.value(3)),
                _ => None,
            })
            .collect();
        assert_eq!(frames, vec![Some(5.0)], "{protocol}");
    }
}

/// `faplay bench socket-load SECONDS` prints the table and exits 0 when the server held;
/// a duration that is no duration is a usage error.
#[test]
fn bench_socket_load_prints_the_table() {
    let out = common::faplay()
        .args(["bench", "socket-load", "1"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for want in [
        "socket under load (100 clients",
        "JsonSender (well-behaved)",
        "FapSender (well-behaved)",
        "p99",
        "RSS",
        "every requirement held",
    ] {
        assert!(text.contains(want), "{want:?} missing from\n{text}");
    }
    let out = common::faplay()
        .args(["bench", "socket-load", "0"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("seconds must be in [1, 3600]"));
}

/// A client that never reads while its replies pile up: once the kernel's buffers are full
/// the server's reply times out (200 ms), the client is muted (its later replies dropped, not
/// queued), and the server keeps reading it and serving another client meanwhile. With the
/// default 100-error limit this is out of reach on loopback (100 × 256 bytes fit the socket
/// buffers), so the limit is lifted here.
#[test]
fn a_reader_that_never_reads_is_muted_once_its_buffers_fill() {
    let _turn = RSS.lock().unwrap_or_else(|e| e.into_inner());
    const LINES: u64 = 100_000;
    let server = SocketServer::bind(
        "127.0.0.1:0".parse().unwrap(),
        ServerOptions {
            max_errors: usize::MAX,
            ..Default::default()
        },
    )
    .unwrap();
    let addr = server.local_addr();
    let before = rss_kib().unwrap();
    let spammer = std::thread::spawn(move || {
        let mut s = TcpStream::connect(addr).unwrap();
        let line = format!("{{\"faps\": {{\"no_such_fap_{}\": 1}}}}\n", "z".repeat(200));
        let burst = line.repeat(1000);
        for _ in 0..LINES / 1000 {
            s.write_all(burst.as_bytes()).unwrap();
        }
        s.shutdown(Shutdown::Write).unwrap();
        // Only now read: the server closes after the last line.
        let mut sink = Vec::new();
        let _ = s.read_to_end(&mut sink);
    });
    // Meanwhile a well-behaved client is served.
    let deadline = Instant::now() + Duration::from_secs(120);
    let mut good = TcpStream::connect(addr).unwrap();
    good.write_all(b"{\"faps\": {\"open_jaw\": 11}}\n").unwrap();
    let sent = Instant::now();
    let mut served = None;
    while served.is_none() && Instant::now() < deadline {
        if let Ok(Event::Frame { frame, .. }) =
            server.events().recv_timeout(Duration::from_millis(50))
        {
            if frame.value(3) == Some(11.0) {
                served = Some(sent.elapsed());
            }
        }
    }
    spammer.join().unwrap();
    while server.stats().errors < LINES && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(20));
    }
    let stats = server.stats();
    let growth = rss_kib().unwrap().saturating_sub(before);
    println!("{stats:?}, RSS +{growth} KiB, good frame after {served:?}");
    let served = served.expect("the good client's frame arrived");
    assert!(served < Duration::from_secs(5), "served after {served:?}");
    assert_eq!(stats.errors, LINES, "{stats:?}");
    assert!(stats.replies_dropped > 0, "never muted: {stats:?}");
    assert_eq!(stats.replies + stats.replies_dropped, LINES, "{stats:?}");
    assert!(growth < 16 * 1024, "RSS grew by {growth} KiB");
}

/// The same mix behind a token: every client but the vanishers opens with the auth line.
/// Every well-behaved sender is still recorded exactly, and the vanishers (who never show the
/// token) are turned away at the auth line instead of being served.
#[test]
fn behind_a_token_the_mix_is_served_exactly_and_strangers_are_refused() {
    let _turn = RSS.lock().unwrap_or_else(|e| e.into_inner());
    let options = LoadOptions {
        authenticated: true,
        ..LoadOptions::quick()
    };
    let report = socket_load(&options).unwrap();
    println!("{report}");
    let failures = report.failures();
    assert!(failures.is_empty(), "{failures:#?}\n{report}");
    assert!(report.stats.unauthenticated >= report.connections[&Manner::Vanisher] / 2);
    assert!(
        report.stats.closed_for_errors > 0,
        "slow readers got past the token"
    );
}
