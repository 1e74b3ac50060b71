//! A global allocator that tracks the peak of live heap bytes per thread, for tests that bound
//! what a hostile input may allocate. `tests/integration.rs` includes it, so it is the
//! allocator of that whole binary; the per-thread peaks keep its other tests out of the count.

use std::{
    alloc::{GlobalAlloc, Layout, System},
    cell::Cell,
};

pub struct Counting;

// Per thread, so that tests running beside each other do not add to each other's peak (a
// shared counter let a neighbour's million-entry VRML fail a 1 MiB bound). The code under
// test allocates on the calling thread only; bytes freed here that another thread allocated
// make `LIVE` smaller, never the peak of what `f` added larger. Const-initialised cells need
// no allocation and no destructor, so the allocator may touch them at any time.
thread_local! {
    static LIVE: Cell<isize> = const { Cell::new(0) };
    static PEAK: Cell<isize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = LIVE.try_with(|live| {
            let now = live.get() + layout.size() as isize;
            live.set(now);
            let _ = PEAK.try_with(|peak| peak.set(peak.get().max(now)));
        });
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        let _ = LIVE.try_with(|live| live.set(live.get() - layout.size() as isize));
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

/// Runs `f` and returns its result with the peak of heap bytes it added on this thread.
pub fn peak_during<T>(f: impl FnOnce() -> T) -> (T, usize) {
    let before = LIVE.with(Cell::get);
    PEAK.with(|peak| peak.set(before));
    let out = f();
    (out, (PEAK.with(Cell::get) - before).max(0) as usize)
}
