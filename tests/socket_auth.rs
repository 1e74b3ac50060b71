//! Authenticated live input (issue 18): with a token, a client whose first line does not carry
//! it gets one `error:` line and is closed, and nothing it sent reaches the face; one that
//! shows it is recorded exactly. Listening beyond loopback needs a token or `--insecure`.
use crate::common;

use faplay::fap::{FapFrame, FapHeader, write_frame, write_header};
use faplay::player::{AuthToken, Event, ServerOptions, SocketServer};
use std::net::SocketAddr;
use std::time::{Duration, Instant};

const TOKEN: &str = "correct-horse-battery-staple-42";

fn token() -> AuthToken {
    AuthToken::new(TOKEN, "test").unwrap()
}

fn server(idle_timeout: Duration) -> SocketServer {
    SocketServer::bind_authenticated(
        "127.0.0.1:0".parse().unwrap(),
        ServerOptions {
            idle_timeout,
            ..Default::default()
        },
        token(),
    )
    .unwrap()
}

fn exchange(addr: SocketAddr, bytes: &[u8], close: bool) -> String {
    common::socket_client::exchange(addr, bytes, close, Duration::from_secs(20))
}

/// A `.fap` header for `frames` frames at 25 fps.
fn fap_header(out: &mut Vec<u8>, frames: u64) {
    let header = FapHeader {
        version: "2.1".into(),
        name: "x".into(),
        fps: 25.0,
        frame_count: frames,
    };
    write_header(out, &header, frames).unwrap();
}

fn frame(n: i64, jaw: f32) -> FapFrame {
    let mut f = FapFrame::new(n);
    f.set_value(3, jaw);
    f.set_value(48, n as f32);
    f
}

fn events_for(server: &SocketServer, wait: Duration) -> Vec<Event> {
    let mut got = Vec::new();
    let until = Instant::now() + wait;
    while Instant::now() < until {
        if let Ok(e) = server.events().recv_timeout(Duration::from_millis(20)) {
            got.push(e);
        }
    }
    got
}

#[test]
fn unauthenticated_clients_get_one_error_line_and_reach_nothing() {
    let server = server(Duration::from_millis(500));
    let addr = server.local_addr();
    let json_frames = "{\"faps\": {\"open_jaw\": 500}}\n".repeat(50);
    let mut fap = Vec::new();
    fap_header(&mut fap, 3);
    for n in 0..3 {
        write_frame(&mut fap, &frame(n, 700.0)).unwrap();
    }
    let cases: Vec<(&str, Vec<u8>, bool)> = vec![
        (
            "frames without an auth line",
            json_frames.clone().into_bytes(),
            true,
        ),
        (".fap text without an auth line", fap.clone(), true),
        (
            "a wrong token (JSON)",
            format!("{{\"auth\": \"{}x\"}}\n{json_frames}", TOKEN).into_bytes(),
            true,
        ),
        (
            "a wrong token (.fap)",
            [format!("# auth {}\n", &TOKEN[1..]).as_bytes(), &fap].concat(),
            true,
        ),
        (
            "the token's prefix",
            format!("# auth {}\n", &TOKEN[..TOKEN.len() - 1]).into_bytes(),
            true,
        ),
        (
            "the token in another field",
            format!("{{\"token\": \"{TOKEN}\"}}\n{json_frames}").into_bytes(),
            true,
        ),
        (
            "the token on the second line",
            format!("# hello\n# auth {TOKEN}\n{json_frames}").into_bytes(),
            true,
        ),
        ("nothing, then closing", Vec::new(), true),
        (
            "half an auth line, left open",
            b"# auth corr".to_vec(),
            false,
        ),
        ("silence, left open", Vec::new(), false),
        ("an overlong first line", vec![b'#'; 64 * 1024], true),
    ];
    for (case, bytes, close) in &cases {
        let reply = exchange(addr, bytes, *close);
        let lines: Vec<&str> = reply.lines().collect();
        assert_eq!(lines.len(), 1, "{case}: {reply:?}");
        assert!(
            lines[0].starts_with("error: authentication"),
            "{case}: {reply:?}"
        );
        assert!(!reply.contains(TOKEN), "{case}: the reply echoes the token");
    }
    let events = events_for(&server, Duration::from_millis(300));
    assert!(events.is_empty(), "{events:?}");
    let stats = server.stats();
    assert_eq!(stats.unauthenticated, cases.len() as u64, "{stats:?}");
    assert_eq!(stats.frames, 0);
    // The silent client was bounded by the idle timeout, with a message saying so.
    let reply = exchange(addr, b"", false);
    assert!(reply.contains("no auth line in 0.5 s"), "{reply}");
}

#[test]
fn authenticated_clients_are_recorded_exactly_in_both_protocols() {
    let server = server(Duration::from_secs(10));
    let addr = server.local_addr();
    let t = token();
    // JSON lines, with a bad line after the auth line: its reply numbers it line 3.
    let mut json = t.json_line();
    for n in 0..20 {
        json.push_str(&format!(
            "{{\"faps\": {{\"open_jaw\": {}, \"48\": {n}}}}}\n",
            10 * n
        ));
        if n == 0 {
            json.push_str("{\"faps\": {\"open_jaw\": \"wide\"}}\n");
        }
    }
    let reply = exchange(addr, json.as_bytes(), true);
    assert!(reply.starts_with("error: line 3:"), "{reply}");
    assert_eq!(reply.lines().count(), 1, "{reply}");
    // `.fap` text after its auth comment, numbered as a `.fap` reader numbers it.
    let mut fap = t.fap_line().into_bytes();
    fap_header(&mut fap, 20);
    let sent: Vec<FapFrame> = (0..20).map(|n| frame(n, 30.0 * n as f32)).collect();
    sent.iter().for_each(|f| write_frame(&mut fap, f).unwrap());
    assert_eq!(exchange(addr, &fap, true), "");

    let events = events_for(&server, Duration::from_millis(500));
    let mut by_client: std::collections::BTreeMap<u64, Vec<FapFrame>> = Default::default();
    let mut connected = 0;
    for e in &events {
        match e {
            Event::Connected { .. } => connected += 1,
            Event::Frame { client, frame, .. } => {
                by_client.entry(*client).or_default().push(frame.clone())
            }
            Event::Disconnected { .. } => {}
        }
    }
    assert_eq!(connected, 2);
    let clients: Vec<&Vec<FapFrame>> = by_client.values().collect();
    assert_eq!(clients.len(), 2, "{events:?}");
    let want_json: Vec<FapFrame> = (0..20)
        .map(|n| {
            let mut f = FapFrame::new(n);
            f.set_value(3, 10.0 * n as f32);
            f.set_value(48, n as f32);
            f
        })
        .collect();
    assert_eq!(clients[0], &want_json);
    assert_eq!(clients[1], &sent);
    assert_eq!(server.stats().unauthenticated, 0);
}

#[test]
fn a_token_server_bounds_the_auth_line_even_without_an_idle_timeout() {
    // Idle timeout 0 ("never") still leaves a client that shows no token 10 s at most;
    // an authenticated client may then pause for good.
    let server = server(Duration::ZERO);
    let addr = server.local_addr();
    let start = Instant::now();
    let reply = exchange(addr, b"", false);
    assert!(
        reply.starts_with("error: authentication required"),
        "{reply}"
    );
    assert!(start.elapsed() < Duration::from_secs(15));
}

fn token_file(name: &str, text: &str) -> std::path::PathBuf {
    let p = common::scratch(name).join("token");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn render_listen_records_exactly_what_send_sends_with_the_token_and_nothing_else() {
    let stream = common::repo("fap_streams/song/basic_emotion.fap");
    let tf = token_file("auth-cli-token", &format!("{TOKEN}\n"));
    let live = common::scratch("auth-cli-live");
    let (child, addr) = common::spawn_listening(&[
        "render",
        "--listen",
        "127.0.0.1:0",
        "--token-file",
        tf.to_str().unwrap(),
        "-o",
        live.to_str().unwrap(),
        "--size",
        "64x64",
        "--frames",
        "13",
    ]);
    // A stranger first: a whole stream of wide-open jaws, no token.
    let intruder = "{\"faps\": {\"open_jaw\": 1000, \"head_yaw\": 5000}}\n".repeat(100);
    let reply = exchange(addr, intruder.as_bytes(), true);
    assert!(reply.starts_with("error: authentication"), "{reply}");
    // `send` without the token is refused and says so.
    let (code, _, err) = common::faplay_output(&[
        "send",
        stream.to_str().unwrap(),
        "--to",
        &addr.to_string(),
        "--fps",
        "200",
    ]);
    assert_eq!(code, 6, "{err}");
    assert!(
        err.contains("refused the stream: error: authentication"),
        "{err}"
    );
    common::faplay_ok(&[
        "send",
        stream.to_str().unwrap(),
        "--to",
        &addr.to_string(),
        "--fps",
        "200",
        "--token-file",
        tf.to_str().unwrap(),
    ]);
    assert_eq!(common::wait_exit(child, Duration::from_secs(120)), 0);
    // Exactly the file's frames: none of the stranger's wide-open jaws got in.
    common::assert_same_as_file_render(&stream, &live, &common::scratch("auth-cli-file"), 13);
}

#[test]
fn the_token_can_come_from_the_environment() {
    let stream = common::repo("fap_streams/song/basic_emotion.fap");
    let live = common::scratch("auth-env-live");
    let mut command = common::faplay();
    command
        .args(["render", "--listen", "127.0.0.1:0", "-o"])
        .arg(&live)
        .args(["--size", "32x32", "--frames", "13"])
        .env(faplay::player::TOKEN_ENV, TOKEN);
    let (child, addr) = common::spawn_listening_command(command);
    let reply = exchange(addr, b"{\"faps\": {\"open_jaw\": 1}}\n", true);
    assert!(reply.starts_with("error: authentication"), "{reply}");
    let out = common::faplay()
        .args(["send"])
        .arg(&stream)
        .args(["--to", &addr.to_string(), "--fps", "200"])
        .env(faplay::player::TOKEN_ENV, TOKEN)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(common::wait_exit(child, Duration::from_secs(120)), 0);
    assert_eq!(faplay::player::existing_frames(&live), 13);
}

#[test]
fn listening_beyond_loopback_needs_a_token_or_insecure() {
    let dir = common::scratch("auth-open");
    let d = dir.to_str().unwrap();
    let (code, _, err) = common::faplay_output(&["render", "--listen", "0.0.0.0:0", "-o", d]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("anyone who can reach the port") && err.contains("--insecure"),
        "{err}"
    );
    // With --insecure it listens (and, no client coming, stops when idle).
    let (child, _) = common::spawn_listening(&[
        "render",
        "--listen",
        "0.0.0.0:0",
        "--insecure",
        "--idle",
        "0.3",
        "-o",
        d,
    ]);
    assert_eq!(common::wait_exit(child, Duration::from_secs(60)), 0);
    // With a token it listens too.
    let tf = token_file("auth-open-token", TOKEN);
    let (child, _) = common::spawn_listening(&[
        "render",
        "--listen",
        "0.0.0.0:0",
        "--token-file",
        tf.to_str().unwrap(),
        "--idle",
        "0.3",
        "-o",
        d,
        "--force",
    ]);
    assert_eq!(common::wait_exit(child, Duration::from_secs(60)), 0);
}

#[test]
fn a_weak_or_missing_token_file_is_refused_before_listening() {
    let dir = common::scratch("auth-weak");
    let d = dir.to_str().unwrap();
    let weak = token_file("auth-weak-token", "secret\n");
    let (code, _, err) = common::faplay_output(&[
        "render",
        "--listen",
        "127.0.0.1:0",
        "--token-file",
        weak.to_str().unwrap(),
        "-o",
        d,
    ]);
    assert_eq!(code, 3, "{err}");
    assert!(err.contains("at least 16"), "{err}");
    let (code, _, err) = common::faplay_output(&[
        "send",
        common::repo("fap_streams/song/basic_emotion.fap")
            .to_str()
            .unwrap(),
        "--to",
        "127.0.0.1:9",
        "--token-file",
        "/no/such/token",
    ]);
    assert_eq!(code, 3, "{err}");
    assert!(err.contains("/no/such/token"), "{err}");
}
