//! A counting global allocator, shared by every "no allocation on the hot
//! path" test and by the controller service's own run-time report.
//!
//! Counting is per thread and opt-in: a thread counts only while it has set a
//! phase, so libtest's worker threads (or a service's I/O threads) allocating
//! meanwhile never pollute a figure. Install it once per test binary or
//! service:
//!
//! ```
//! #[global_allocator]
//! static ALLOC: horizon_alloc_count::CountingAlloc = horizon_alloc_count::CountingAlloc;
//!
//! fn main() {
//!     let mut buf = vec![0.0f64; 16]; // setup may allocate
//!     let ((), allocations) = horizon_alloc_count::count(|| buf.iter_mut().for_each(|x| *x += 1.0));
//!     assert_eq!(allocations, 0); // the hot path must not
//!     let (_v, allocations) = horizon_alloc_count::count(|| vec![1u8; 16]);
//!     assert_eq!(allocations, 1);
//! }
//! ```
//!
//! Two ways to read it:
//! * [`count`]: allocations made by *this thread* during a closure (a
//!   thread-local tally, so tests running in parallel never see each other's);
//! * [`set_phase`] / [`phase_total`]: a process-wide tally per phase (up to
//!   [`PHASES`] − 1 labelled phases), for a loop that wants to split, say,
//!   IPC allocations from control-law allocations and report both at the end.
//!
//! Deallocations are not counted: freeing on the hot path would need an
//! allocation first, which is counted.
#![forbid(unsafe_op_in_unsafe_fn)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};

/// Number of phase slots; phase 0 means "not counting".
pub const PHASES: usize = 4;

/// The allocator: forwards to [`System`] and counts allocations of threads
/// that have a phase set.
pub struct CountingAlloc;

thread_local! {
    // `const` initialisers: no lazy init (which could itself allocate) and no
    // destructor, so they are safe to touch from inside the allocator.
    static PHASE: Cell<usize> = const { Cell::new(0) };
    static ARMED: Cell<bool> = const { Cell::new(false) };
    static THREAD_COUNT: Cell<u64> = const { Cell::new(0) };
}
static TOTALS: [AtomicU64; PHASES] = [const { AtomicU64::new(0) }; PHASES];

#[inline]
fn note() {
    // `try_with`: during thread teardown the slots may be gone; never panic
    // inside the allocator.
    let _ = ARMED.try_with(|a| {
        if a.get() {
            let _ = THREAD_COUNT.try_with(|c| c.set(c.get() + 1));
        }
    });
    let _ = PHASE.try_with(|p| {
        let p = p.get();
        if p != 0 {
            TOTALS[p].fetch_add(1, Ordering::Relaxed);
        }
    });
}

unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        note();
        // SAFETY: forwarded unchanged; the caller upholds `alloc`'s contract.
        unsafe { System.alloc(l) }
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        note();
        // SAFETY: as above.
        unsafe { System.alloc_zeroed(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        // SAFETY: `p` came from `System` through this allocator.
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        note();
        // SAFETY: `p` came from `System` through this allocator.
        unsafe { System.realloc(p, l, n) }
    }
}

/// Runs `f` and returns its result with the number of heap allocations
/// (alloc, alloc_zeroed, realloc) this thread made meanwhile. Nests: an inner
/// `count` does not reset the outer one's tally.
pub fn count<R>(f: impl FnOnce() -> R) -> (R, u64) {
    let was_armed = ARMED.with(|a| a.replace(true));
    let before = THREAD_COUNT.with(|c| c.get());
    let r = f();
    let after = THREAD_COUNT.with(|c| c.get());
    ARMED.with(|a| a.set(was_armed));
    (r, after - before)
}

/// Attributes this thread's following allocations to phase `p`
/// (0 = stop counting). Panics if `p >= PHASES` (a programming error, caught
/// at setup, never on the hot path with a constant).
#[inline]
pub fn set_phase(p: usize) {
    assert!(p < PHASES, "allocation phase {p} out of range 0..{PHASES}");
    PHASE.with(|c| c.set(p));
}

/// Allocations attributed to phase `p` so far, over all threads.
pub fn phase_total(p: usize) -> u64 {
    TOTALS[p].load(Ordering::Relaxed)
}
