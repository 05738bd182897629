//! The deadline loop, the floor loops, the OS settings' report, the
//! histograms' interval log and the bounded poll, run on this machine.

use horizon_rt::*;

#[test]
fn skip_missed_rephases_and_counts() {
    let p = MS;
    let mut lp = DeadlineLoop::new(p, 50 * US, OverrunPolicy::SkipMissed, monotonic_ns() + p);
    let t = lp.wait();
    assert!(t.woke_ns >= t.deadline_ns);
    // Work for 3.5 periods: the next three deadlines are missed.
    while monotonic_ns() < t.deadline_ns + 3 * p + p / 2 {}
    let skipped = lp.finish(&t);
    assert!(skipped >= 3, "skipped {skipped}");
    assert_eq!(lp.stats.overruns, 1);
    assert!(lp.next_deadline_ns() > monotonic_ns());
    assert_eq!((lp.next_deadline_ns() - t.deadline_ns) % p, 0, "stays on the grid");
}

#[test]
fn catch_up_keeps_the_schedule() {
    let p = MS;
    let mut lp = DeadlineLoop::new(p, 50 * US, OverrunPolicy::CatchUp, monotonic_ns() + p);
    let t = lp.wait();
    while monotonic_ns() < t.deadline_ns + 2 * p + p / 2 {}
    assert_eq!(lp.finish(&t), 0);
    assert_eq!(lp.next_deadline_ns(), t.deadline_ns + p);
    let t2 = lp.wait();
    assert_eq!(t2.index, t.index + 1);
    assert_eq!(lp.stats.skipped, 0);
}

#[test]
fn floor_loop_runs_every_tick() {
    let s = floor_loop(MS, 50 * US, 50);
    assert!(s.ticks >= 1 && s.ticks <= 50);
    assert_eq!(s.lateness.count(), s.ticks);
    // Every tick that slept has a bare-sleep lateness; with no work the
    // loop sleeps in every tick unless a stall ate the whole period.
    assert!(
        s.sleep_lateness.count() >= 1 && s.sleep_lateness.count() <= s.ticks,
        "{} of {}",
        s.sleep_lateness.count(),
        s.ticks
    );
}

#[test]
fn floor_companion_runs_beside_and_stops() {
    let t0 = monotonic_ns();
    let c = FloorCompanion::spawn(RtConfig::default(), MS, 50 * US, t0 + MS / 2).unwrap();
    std::thread::sleep(std::time::Duration::from_millis(200));
    let (s, _report) = c.stop().expect("companion thread panicked");
    let elapsed_ms = (monotonic_ns() - t0) / MS;
    assert!(s.ticks >= 1, "the companion never ticked in 200 ms");
    assert!(s.ticks + s.skipped <= elapsed_ms + 2, "{} ticks + {} skipped in {elapsed_ms} ms", s.ticks, s.skipped);
    assert_eq!(s.lateness.count(), s.ticks);
}

#[test]
fn keep_awake_starts_and_stops() {
    let k = KeepAwake::spawn(None).unwrap();
    std::thread::sleep(std::time::Duration::from_millis(20));
    let g = k.stop().expect("keep-awake thread panicked");
    assert_eq!(g.requested["policy"], "SCHED_IDLE");
    assert!(!g.detail.is_empty());
}

#[test]
fn grid_deadlines() {
    assert_eq!(first_deadline_on_grid(1000, 10, 500), 1000);
    assert_eq!(first_deadline_on_grid(1000, 10, 1000), 1000);
    assert_eq!(first_deadline_on_grid(1000, 10, 1001), 1010);
    assert_eq!(first_deadline_on_grid(1000, 10, 1010), 1010);
}

#[test]
fn report_never_aborts() {
    // Request things that may or may not be granted here; it must not panic.
    let r = apply(&RtConfig { core: Some(0), priority: None, lock_memory: false, prefault_stack: 64 * 1024 });
    let j = r.to_json();
    assert!(j["affinity"]["detail"].is_string());
    assert!(r.prefault_stack.granted);
}

#[test]
fn hlog_round_trips() {
    use hdrhistogram::serialization::interval_log::{IntervalLogIterator, LogEntry};
    let mut a = Latency::new("hop_state");
    for v in [1_000u64, 2_000, 3_000] {
        a.record(v);
    }
    let dir = std::env::temp_dir().join(format!("horizon-rt-hlog-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("x.hlog");
    write_hlog(&path, 1.0, &[&a]).unwrap();
    let text = std::fs::read(&path).unwrap();
    let n = IntervalLogIterator::new(&text)
        .filter(|e| matches!(e, Ok(LogEntry::Interval(h)) if h.tag().map(|t| t.as_str()) == Some("hop_state")))
        .count();
    assert_eq!(n, 1);
    std::fs::remove_dir_all(&dir).unwrap();
}
#[test]
fn spin_poll_is_bounded_and_takes_early_values() {
    let t0 = monotonic_ns();
    let (v, now) = spin_poll::<u32>(t0 + 200 * US, || None);
    assert!(v.is_none());
    assert!(now >= t0 + 200 * US);
    // A value already there is taken even with a deadline in the past.
    let (v, _) = spin_poll(0, || Some(7));
    assert_eq!(v, Some(7));
    let mut calls = 0;
    let (v, _) = spin_poll(monotonic_ns() + 50 * MS, || {
        calls += 1;
        if calls == 3 {
            Some(calls)
        } else {
            None
        }
    });
    assert_eq!(v, Some(3));
}
