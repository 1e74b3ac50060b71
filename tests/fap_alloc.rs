//! A header's frame count must not size any allocation: a 4-billion-frame claim would
//! otherwise abort the process. Measured with the counting allocator's peak on this thread.

use crate::counting_alloc;

use faplay::fap::decode_all;

#[test]
fn header_claiming_4_billion_frames_allocates_nothing_for_them() {
    let text = std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/fap/huge_count.fap"
    ))
    .unwrap();
    let (s, peak) =
        counting_alloc::peak_during(|| decode_all(&text[..], "huge_count.fap").unwrap());
    assert_eq!(s.frames.len(), 2);
    assert_eq!(s.header.unwrap().frame_count, 4_000_000_000);
    // Two frames, a line buffer and a warning: a few KiB. One byte per claimed frame is 4 GB.
    assert!(peak < 64 * 1024, "decoding peaked at {peak} bytes");
}

#[test]
fn regression_a_neighbouring_tests_allocations_counted_in_the_peak() {
    // The counter was shared by all threads: hostile_files' million-entry VRML, running
    // beside a 1 MiB bound, failed it on CI. The peak must count this thread's bytes, all of
    // them, and none of another thread's.
    let (held, peak) = counting_alloc::peak_during(|| vec![1u8; 3 << 20]);
    assert!(peak >= 3 << 20, "{peak} bytes for 3 MiB");
    let (go, went) = (std::sync::Barrier::new(2), std::sync::Barrier::new(2));
    std::thread::scope(|s| {
        s.spawn(|| {
            go.wait();
            let big = vec![1u8; 64 << 20];
            went.wait();
            drop(big);
        });
        let ((), peak) = counting_alloc::peak_during(|| {
            go.wait();
            went.wait();
        });
        assert!(
            peak < 1 << 20,
            "another thread's 64 MiB counted: {peak} bytes"
        );
    });
    drop(held);
}
