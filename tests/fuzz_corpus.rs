//! Replays every saved fuzz corpus (`fuzz/corpus/<target>/`) through the same entry points
//! the `cargo fuzz` targets call, plus a fixed set of mutations of each file (byte changes,
//! truncations, duplicated and dropped lines, numbers swapped for hostile ones), on stable
//! Rust. Each run must not panic and must stay under an allocation bound (the counting
//! allocator's peak on this thread).

use std::{
    cell::Cell,
    panic::{AssertUnwindSafe, catch_unwind},
    path::Path,
    sync::Once,
};

use faplay::fuzz_entry::TARGETS;

use crate::common;
use crate::counting_alloc;

/// The bound the README states: 32 MiB plus 64 bytes per input byte (a parsed mesh or token
/// list is a small multiple of its text). A header or index claiming billions must not size
/// anything.
fn allocation_bound(input_len: usize) -> usize {
    32 * 1024 * 1024 + 64 * input_len
}

/// Mutated runs per target, shared among its corpus files.
const MUTATIONS_PER_TARGET: usize = 400;

/// Deterministic variants of one seed, each with a label for the failure message.
fn mutations(seed: &[u8]) -> Vec<(String, Vec<u8>)> {
    let n = seed.len();
    let mut out = vec![("as saved".to_string(), seed.to_vec())];
    if n == 0 {
        return out;
    }
    for (k, b) in [b'{', b'[', b'}', b'-', b'9', b'\n', 0xff, b'"']
        .into_iter()
        .enumerate()
    {
        let at = (k * 7919 + n / 3) % n;
        let mut v = seed.to_vec();
        v[at] = b;
        out.push((format!("byte {at} set to {b:#04x}"), v));
    }
    for k in 1..=4 {
        let at = n * k / 5;
        out.push((format!("truncated at {at}"), seed[..at].to_vec()));
    }
    let lines: Vec<&[u8]> = seed.split_inclusive(|&b| b == b'\n').collect();
    for k in [0, lines.len() / 2, lines.len().saturating_sub(1)] {
        let mut dup = Vec::with_capacity(n + lines[k].len());
        let mut drop = Vec::with_capacity(n);
        for (i, l) in lines.iter().enumerate() {
            dup.extend_from_slice(l);
            if i == k {
                dup.extend_from_slice(l);
            } else {
                drop.extend_from_slice(l);
            }
        }
        out.push((format!("line {} duplicated", k + 1), dup));
        out.push((format!("line {} dropped", k + 1), drop));
    }
    // Numbers that claim too much or are not numbers at all, in place of the k-th number.
    let numbers = number_spans(seed);
    for (j, hostile) in ["4294967295", "-1", "nan", "1e39", "18446744073709551616"]
        .iter()
        .enumerate()
    {
        if numbers.is_empty() {
            break;
        }
        let (s, e) = numbers[(j * 31 + numbers.len() / 2) % numbers.len()];
        let mut v = seed[..s].to_vec();
        v.extend_from_slice(hostile.as_bytes());
        v.extend_from_slice(&seed[e..]);
        out.push((format!("number at {s} replaced by {hostile}"), v));
    }
    out
}

/// Byte ranges of runs of ASCII digits.
fn number_spans(data: &[u8]) -> Vec<(usize, usize)> {
    let mut spans = Vec::new();
    let mut start = None;
    for (i, b) in data.iter().enumerate() {
        match (b.is_ascii_digit(), start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                spans.push((s, i));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        spans.push((s, data.len()));
    }
    spans
}

thread_local! {
    static QUIET: Cell<bool> = const { Cell::new(false) };
}

/// While alive, a panic on this thread prints nothing. The hook is the whole process's, and
/// other tests of this binary run beside this one: their panics print as before.
struct QuietPanics;

impl QuietPanics {
    fn on_this_thread() -> QuietPanics {
        static HOOK: Once = Once::new();
        HOOK.call_once(|| {
            let previous = std::panic::take_hook();
            std::panic::set_hook(Box::new(move |info| {
                if !QUIET.try_with(Cell::get).unwrap_or(false) {
                    previous(info)
                }
            }));
        });
        QUIET.with(|q| q.set(true));
        QuietPanics
    }
}

impl Drop for QuietPanics {
    fn drop(&mut self) {
        let _ = QUIET.try_with(|q| q.set(false));
    }
}

#[test]
fn every_corpus_file_and_its_mutations_load_without_panic_or_huge_allocation() {
    // A panic inside a target is caught and reported with its input; keep stderr readable.
    let _quiet = QuietPanics::on_this_thread();
    let mut failures = Vec::new();
    let mut runs = 0;
    for (name, run) in TARGETS {
        let dir = common::repo(&format!("fuzz/corpus/{name}"));
        let mut files: Vec<_> = std::fs::read_dir(&dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .map(|e| e.unwrap().path())
            .collect();
        files.sort();
        assert!(!files.is_empty(), "{}: empty corpus", dir.display());
        // Every file as saved, and mutations spread over the files up to a budget, so the
        // test stays a few seconds however large `cargo fuzz cmin` leaves a corpus.
        let per_file = (MUTATIONS_PER_TARGET / files.len()).max(1);
        for (i, file) in files.iter().enumerate() {
            let seed = std::fs::read(file).unwrap();
            let all = mutations(&seed);
            let step = (all.len() / per_file).max(1);
            let chosen = all
                .into_iter()
                .enumerate()
                .filter(|(j, _)| *j == 0 || (j + i) % step == 0)
                .map(|(_, m)| m);
            for (what, input) in chosen {
                runs += 1;
                let (result, peak) =
                    counting_alloc::peak_during(|| catch_unwind(AssertUnwindSafe(|| run(&input))));
                let at = format!("{name}: {} ({what})", short(file));
                if let Err(p) = result {
                    let msg = p
                        .downcast_ref::<String>()
                        .cloned()
                        .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                        .unwrap_or_default();
                    failures.push(format!("{at}: panicked: {msg}"));
                } else if peak > allocation_bound(input.len()) {
                    failures.push(format!(
                        "{at}: peaked at {peak} bytes for {} input bytes",
                        input.len()
                    ));
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {runs} runs failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

fn short(p: &Path) -> String {
    p.file_name().unwrap().to_string_lossy().into_owned()
}
