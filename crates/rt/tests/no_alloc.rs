//! Recording into the fixed-range histograms and running the deadline loop
//! must not touch the heap.

#[global_allocator]
static ALLOC: horizon_alloc_count::CountingAlloc = horizon_alloc_count::CountingAlloc;

#[test]
fn recording_and_ticking_do_not_allocate() {
    use horizon_rt::*;
    let mut hop = Latency::new("hop");
    let mut lp = DeadlineLoop::new(MS / 4, 20 * US, OverrunPolicy::SkipMissed, monotonic_ns() + MS);
    let ((), allocations) = horizon_alloc_count::count(|| {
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
    });
    assert_eq!(allocations, 0, "allocations in the loop");
    assert_eq!(hop.count(), 8000 + 40);
    assert_eq!(lp.stats.ticks, 40);
}
