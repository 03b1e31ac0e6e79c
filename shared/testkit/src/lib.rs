//! padnav-testkit — what the workspace's tests share (a dev-dependency only, never in a
//! product): the counting global allocator of the "the 100 Hz step allocates nothing" tests,
//! and the flight-software boundary checks: in the sources ([`boundary`]) and in the crate
//! graph ([`graph`]).
//!
//! ```ignore
//! #[global_allocator]
//! static GLOBAL: padnav_testkit::CountingAlloc = padnav_testkit::CountingAlloc;
//! let before = padnav_testkit::allocs();
//! step();
//! assert_eq!(padnav_testkit::allocs() - before, 0);
//! ```
//!
//! The count is per thread: the test harness's main thread allocates when it parks waiting
//! for a slow test, and a process-wide counter saw 4 of those in about one run in ten on a
//! loaded machine.

pub mod boundary;
pub mod graph;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// The system allocator, counting every allocation and reallocation of the calling thread.
pub struct CountingAlloc;

thread_local! {
    static ALLOCS: Cell<u64> = const { Cell::new(0) };
}

// SAFETY: every call is forwarded unchanged to the system allocator; the count is a
// thread-local cell that never allocates (`try_with`: nothing counted during the thread's
// teardown).
unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(p, l, n) }
    }
}

/// Allocations (and reallocations) of this thread so far.
pub fn allocs() -> u64 {
    ALLOCS.with(|c| c.get())
}
