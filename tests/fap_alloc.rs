//! A header's frame count must not size any allocation: a 4-billion-frame claim would
//! otherwise abort the process. Own test binary, because it installs a counting allocator.

use std::{
    alloc::{GlobalAlloc, Layout, System},
    sync::atomic::{AtomicUsize, Ordering::Relaxed},
};

use faplay::fap::decode_all;

struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let live = LIVE.fetch_add(layout.size(), Relaxed) + layout.size();
        PEAK.fetch_max(live, Relaxed);
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size(), Relaxed);
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

#[test]
fn header_claiming_4_billion_frames_allocates_nothing_for_them() {
    let text = std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/fap/huge_count.fap"
    ))
    .unwrap();
    let before = LIVE.load(Relaxed);
    PEAK.store(before, Relaxed);
    let s = decode_all(&text[..], "huge_count.fap").unwrap();
    let peak = PEAK.load(Relaxed) - before;
    assert_eq!(s.frames.len(), 2);
    assert_eq!(s.header.unwrap().frame_count, 4_000_000_000);
    // Two frames, a line buffer and a warning: a few KiB. One byte per claimed frame is 4 GB.
    assert!(peak < 64 * 1024, "decoding peaked at {peak} bytes");
}
