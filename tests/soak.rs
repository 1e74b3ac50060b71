//! The CI soak: `faplay render --listen` (with a token) under the load mix for 60 s, sampled
//! from /proc every 2 s, recording two images a second. After the 10 s warm-up its RSS stays within the stated bound and its
//! file descriptors and threads within one or two per client of idle. The one-hour run is
//! `faplay bench --soak 3600` (its curve is in the README).
mod common;
#[path = "../testkit/mod.rs"]
mod testkit;

use std::time::Duration;
use testkit::{SoakOptions, soak};

#[test]
fn sixty_seconds_of_mixed_clients_leave_memory_fds_and_threads_flat() {
    if !common::require_tool("ffmpeg") {
        return;
    }
    // Two images a second (about 120 at 128²): the recording under load is part of what
    // must stay flat. Lavapipe 22.3 kept about 6 MB per image until face.wgsl stopped
    // branching on a uniform (README, "Memory of a long render"), which this bound would
    // catch at the second sample; tests/render_memory.rs bounds rendering alone.
    let options = SoakOptions {
        every: Duration::from_secs(2),
        fps: 2.0,
        ..SoakOptions::new(Duration::from_secs(60), env!("CARGO_BIN_EXE_faplay").into())
    };
    let report = soak(&options).unwrap();
    println!("{report}");
    assert!(report.failures().is_empty(), "{report}");
    // It measured what it claims: samples across the run, senders that sent, misbehaving
    // clients that connected (and vanishers turned away at the auth line).
    assert!(
        report.samples.len() >= 25,
        "{} samples",
        report.samples.len()
    );
    assert!(report.settled().len() >= 20);
    for s in &report.load.senders {
        assert!(s.sent as f64 >= 0.5 * 25.0 * 60.0, "{s:?}");
    }
    for (m, n) in &report.load.connections {
        assert!(*n > 0, "{m:?} never connected");
    }
    assert!(report.load.garbage_replies > 0);
}
