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
//!
//! ## The real-time block pool
//!
//! A library we do not own may still allocate on the hot path (iceoryx2 0.10
//! boxes one small reference count per loaned sample). A thread that calls
//! [`use_pool`]`(true)` has its small allocations (≤ [`POOL_BLOCK`] bytes,
//! alignment ≤ 64) served from a static pool of [`POOL_BLOCKS`] fixed blocks
//! instead of `malloc`: a lock-free claim of one bit in an atomic bitmap, no
//! system call, no lock, bounded time, memory that exists (and is locked by
//! `mlockall`) before the loop starts. Freeing a pool block from any thread
//! returns it. When the pool is exhausted the allocation falls back to the
//! system heap and is counted as a heap allocation like any other, so a leak
//! or a burst shows up in the figures rather than being hidden. Pool
//! allocations are counted separately ([`pool_phase_total`]).
#![warn(missing_docs)]
#![forbid(unsafe_op_in_unsafe_fn)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::{Cell, UnsafeCell};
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
    static POOLED: Cell<bool> = const { Cell::new(false) };
}
static TOTALS: [AtomicU64; PHASES] = [const { AtomicU64::new(0) }; PHASES];
static POOL_TOTALS: [AtomicU64; PHASES] = [const { AtomicU64::new(0) }; PHASES];

/// Bytes per pool block.
pub const POOL_BLOCK: usize = 256;
/// Blocks in the pool (one bit each in a 64-bit bitmap).
pub const POOL_BLOCKS: usize = 64;
// The free bitmap is one `AtomicU64` that starts all ones and
// `pool_in_use` counts its zero bits: that is right for exactly 64 blocks.
const _: () = assert!(POOL_BLOCKS == u64::BITS as usize, "the pool's free bitmap is one u64");

#[repr(C, align(64))]
struct Block(UnsafeCell<[u8; POOL_BLOCK]>);

struct Pool {
    blocks: [Block; POOL_BLOCKS],
    /// Bit i set = block i free.
    free: AtomicU64,
}

// SAFETY: a block is only ever written by the one owner that claimed its bit
// (claims and releases are atomic), so sharing the pool between threads is
// sound.
unsafe impl Sync for Pool {}

static POOL: Pool =
    Pool { blocks: [const { Block(UnsafeCell::new([0; POOL_BLOCK])) }; POOL_BLOCKS], free: AtomicU64::new(u64::MAX) };

impl Pool {
    fn base(&self) -> usize {
        self.blocks.as_ptr() as usize
    }
    fn contains(&self, p: *mut u8) -> bool {
        let a = p as usize;
        a >= self.base() && a < self.base() + POOL_BLOCKS * POOL_BLOCK
    }
    fn take(&self) -> Option<*mut u8> {
        let mut f = self.free.load(Ordering::Relaxed);
        while f != 0 {
            let i = f.trailing_zeros() as usize;
            match self.free.compare_exchange_weak(f, f & !(1u64 << i), Ordering::Acquire, Ordering::Relaxed) {
                Ok(_) => return Some(self.blocks[i].0.get().cast::<u8>()),
                Err(now) => f = now,
            }
        }
        None
    }
    fn give(&self, p: *mut u8) {
        let i = (p as usize - self.base()) / POOL_BLOCK;
        self.free.fetch_or(1u64 << i, Ordering::Release);
    }
}

#[inline]
fn pooled(l: &Layout) -> bool {
    l.size() <= POOL_BLOCK && l.align() <= 64 && POOLED.try_with(|p| p.get()).unwrap_or(false)
}

#[inline]
fn note_pool() {
    let _ = PHASE.try_with(|p| {
        let p = p.get();
        if p != 0 {
            POOL_TOTALS[p].fetch_add(1, Ordering::Relaxed);
        }
    });
}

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
        if pooled(&l) {
            if let Some(p) = POOL.take() {
                note_pool();
                return p;
            }
        }
        note();
        // SAFETY: forwarded unchanged; the caller upholds `alloc`'s contract.
        unsafe { System.alloc(l) }
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        if pooled(&l) {
            if let Some(p) = POOL.take() {
                note_pool();
                // SAFETY: the block is ours and POOL_BLOCK ≥ l.size() bytes long.
                unsafe { p.write_bytes(0, l.size()) };
                return p;
            }
        }
        note();
        // SAFETY: as above.
        unsafe { System.alloc_zeroed(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        if POOL.contains(p) {
            POOL.give(p);
            return;
        }
        // SAFETY: `p` came from `System` through this allocator.
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        if POOL.contains(p) {
            if n <= POOL_BLOCK {
                return p; // the block already holds n bytes
            }
            // SAFETY: a valid layout of n bytes with l's alignment (the
            // caller's contract for realloc).
            let q = unsafe { self.alloc(Layout::from_size_align_unchecked(n, l.align())) };
            if !q.is_null() {
                // SAFETY: both regions are valid for l.size() < n bytes and distinct.
                unsafe { std::ptr::copy_nonoverlapping(p, q, l.size()) };
                POOL.give(p);
            }
            return q;
        }
        note();
        // SAFETY: `p` came from `System` through this allocator.
        unsafe { System.realloc(p, l, n) }
    }
}

/// Runs `f` and returns its result with the number of heap allocations
/// (alloc, alloc_zeroed, realloc) this thread made meanwhile (pool
/// allocations are not heap allocations and are not counted here). Nests: an inner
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

/// Heap allocations attributed to phase `p` so far, over all threads.
pub fn phase_total(p: usize) -> u64 {
    TOTALS[p].load(Ordering::Relaxed)
}

/// Allocations of phase `p` served by the block pool (no heap, no lock).
pub fn pool_phase_total(p: usize) -> u64 {
    POOL_TOTALS[p].load(Ordering::Relaxed)
}

/// Serve this thread's small allocations from the block pool (`true`) or
/// from the system heap (`false`, the default). Meant for a real-time loop
/// thread after its setup; everything else keeps using the heap, so the
/// pool's 64 blocks stay free for the loop.
pub fn use_pool(on: bool) {
    POOLED.with(|p| p.set(on));
}

/// Pool blocks currently handed out.
pub fn pool_in_use() -> usize {
    POOL_BLOCKS - POOL.free.load(Ordering::Relaxed).count_ones() as usize
}
