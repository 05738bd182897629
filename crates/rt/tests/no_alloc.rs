//! Recording into the fixed-range histograms and running the deadline loop
//! must not touch the heap.
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};

struct Counting;
thread_local! {
    // Only the armed thread counts: libtest's own threads may allocate meanwhile.
    static ARMED: Cell<bool> = const { Cell::new(false) };
}
static ALLOCS: AtomicU64 = AtomicU64::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        if ARMED.with(|a| a.get()) {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        if ARMED.with(|a| a.get()) {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.realloc(p, l, n) }
    }
}
#[global_allocator]
static A: Counting = Counting;

#[test]
fn recording_and_ticking_do_not_allocate() {
    use horizon_rt::*;
    let mut hop = Latency::new("hop");
    let mut lp = DeadlineLoop::new(MS / 4, 20 * US, OverrunPolicy::SkipMissed, monotonic_ns() + MS);
    ARMED.with(|a| a.set(true));
    for v in [0u64, 1, 7, 1_000, 123_456, 9_999_999, u64::MAX / 2, u64::MAX] {
        for _ in 0..1000 {
            hop.record(v);
        }
    }
    for _ in 0..40 {
        let t = lp.wait();
        hop.record_since(t.deadline_ns, t.woke_ns);
        lp.finish(&t);
    }
    ARMED.with(|a| a.set(false));
    assert_eq!(ALLOCS.load(Ordering::SeqCst), 0, "allocations in the loop");
    assert_eq!(hop.count(), 8000 + 40);
    assert_eq!(lp.stats.ticks, 40);
}
