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

/// The companion cuts its lateness into windows the owner takes
/// without allocating, and the windows never hold more than the run.
#[test]
fn the_companion_hands_its_lateness_windows_over() {
    let period = 1_000_000;
    let mut c = horizon_rt::FloorCompanion::spawn(
        horizon_rt::RtConfig::default(),
        period,
        50_000,
        horizon_rt::monotonic_ns() + period,
    )
    .unwrap();
    let mut w = c.take_windows().expect("windows once");
    assert!(c.take_windows().is_none());
    let spares: Vec<_> = (0..8).map(|_| horizon_rt::Latency::histogram()).collect();
    let mut spares = spares.into_iter();
    let mut got = Vec::new();
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(20);
    while got.len() < 2 && std::time::Instant::now() < deadline {
        std::thread::sleep(std::time::Duration::from_millis(300));
        let fresh = spares.next().unwrap_or_else(horizon_rt::Latency::histogram);
        let (h, allocations) = horizon_alloc_count::count(|| w.exchange(fresh));
        assert_eq!(allocations, 0, "exchange allocated");
        if let Some(h) = h.filter(|h| !h.is_empty()) {
            got.push(h);
        }
    }
    let (stats, _) = c.stop().unwrap();
    assert_eq!(got.len(), 2, "two windows within 20 s");
    let windowed: u64 = got.iter().map(|h| h.len()).sum();
    assert!(windowed <= stats.lateness.count(), "{windowed} in windows of {} ticks", stats.lateness.count());
    // About a second each (ticks may be skipped on a loaded machine).
    assert!(got.iter().all(|h| h.len() <= 1_100), "{:?}", got.iter().map(|h| h.len()).collect::<Vec<_>>());
}
