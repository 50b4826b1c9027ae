//! The workspace's one counting global allocator for the no-allocation tests: subt-core's
//! include it with `#[path = "support/counting_alloc.rs"] mod counting_alloc;`, subt-sim's
//! through `crates/subt-sim/tests/support/mod.rs`.
//!
//! Only the allocations of the thread inside [`counted`] are counted, so the test harness's
//! own threads cannot make a test flaky.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    // Both per thread: two tests of one binary counting at the same time on two threads
    // must not see each other's allocations (a global counter did, and made tests flaky).
    static ACTIVE: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn note() {
    if ACTIVE.try_with(|a| a.get()).unwrap_or(false) {
        let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Runs `f` and returns its value with the number of allocations (and reallocations) this
/// thread made inside it.
pub fn counted<T>(f: impl FnOnce() -> T) -> (T, usize) {
    let before = ALLOCATIONS.with(|n| n.get());
    ACTIVE.with(|a| a.set(true));
    let out = f();
    ACTIVE.with(|a| a.set(false));
    (out, ALLOCATIONS.with(|n| n.get()) - before)
}

#[allow(dead_code)] // each test binary uses what it needs
/// Whether the counter sees this thread's allocations at all (a self-check for a test whose
/// expectation is zero).
pub fn counter_is_live() -> bool {
    counted(|| std::hint::black_box(vec![0u8; 64])).1 > 0
}
