//! The loop's side of the telemetry makes no heap allocation (counted on
//! the loop thread by horizon-alloc-count), and what it hands over arrives
//! on the status topic as the reader reads it.

use std::time::Duration;

use horizon_messages::ServiceNames;
use horizon_rt::{monotonic_ns, Latency};

use super::{read, Identity, Link, WINDOW_NS};

#[global_allocator]
static ALLOC: horizon_alloc_count::CountingAlloc = horizon_alloc_count::CountingAlloc;

#[test]
fn handing_windows_over_makes_no_heap_allocation_and_the_reader_gets_them() {
    let set = ServiceNames::unique_run_id("telemetry");
    let names = ServiceNames::new(&set).unwrap();
    let (mut a, mut b) = (Latency::new("a"), Latency::new("b"));
    let now = monotonic_ns();
    let log_dir = std::env::temp_dir().join(format!("horizon-status-log-{set}"));
    let id = Identity {
        service: "teltest",
        names: names.clone(),
        start_ns: now,
        epoch_ns: now,
        loop_core: None,
        status_log: Some(log_dir.clone()),
    };
    let mut link = Link::register(id, now, |w| {
        w.series(&mut a);
        w.series(&mut b);
    });
    let reader = std::thread::spawn(move || read(&set, &["teltest", "absent"], Duration::from_secs(5)).unwrap());
    let mut k = 0;
    while !reader.is_finished() || k < 20 {
        k += 1;
        let t = now + k * WINDOW_NS;
        let ((), allocations) = horizon_alloc_count::count(|| {
            for v in 1..=100 {
                a.record(v * 1_000);
                b.record(v * 2_000);
            }
            assert!(link.due(t));
            link.hand_over(t, k, 0, |w| {
                w.series(&mut a);
                w.series(&mut b);
                w.counters.published = k;
            });
        });
        assert_eq!(allocations, 0, "window {k}: heap allocations on the loop's side");
        std::thread::sleep(Duration::from_millis(30));
        assert!(k < 2_000, "the reader got nothing");
    }
    let got = reader.join().unwrap();
    link.stop();
    let s = got.services[0].status.expect("the status arrived");
    assert!(got.services[1].status.is_none(), "no status of a service that does not exist");
    assert_eq!(s.pid, std::process::id());
    assert_eq!(s.service_name(), "teltest");
    assert_eq!(s.series().len(), 2);
    let (sa, sb) = (&s.series()[0], &s.series()[1]);
    assert_eq!(horizon_messages::service_status::name_str(&sa.name), "a");
    // Every window holds whole batches of 100 (more than one when a swap
    // waited for the telemetry thread), and the run holds them all.
    assert!(sa.window.count > 0 && sa.window.count % 100 == 0, "{sa:?}");
    assert!(sa.run.count >= sa.window.count && sa.run.count % 100 == 0, "{sa:?}");
    assert_eq!(sa.run.count, sb.run.count);
    assert!(sa.window.max_ns >= 99_000 && sa.window.max_ns <= 101_000, "{sa:?}");
    assert!(sb.run.p50_ns > sa.run.p50_ns);
    assert_eq!(s.counters.ticks, s.counters.published);
    assert!(s.window_end_ns > s.window_start_ns);
    // The interval log holds every window handed over, series by series.
    let log = log_dir.join(format!("teltest.{}.hlog", std::process::id()));
    let intervals = horizon_rt::read_hlog_intervals(&log).unwrap();
    let logged = |tag: &str| intervals.iter().filter(|i| i.tag == tag).map(|i| i.hist.len()).sum::<u64>();
    assert!(
        logged("a") >= sa.run.count && logged("a") % 100 == 0,
        "{} logged, {} in the run",
        logged("a"),
        sa.run.count
    );
    assert_eq!(logged("a"), logged("b"));
    assert!(intervals.windows(2).all(|w| w[0].start_s <= w[1].start_s), "windows in time order");
    assert!(
        intervals.iter().all(|i| i.length_s > 0.0 && i.hist.max() <= 201_000),
        "{:?}",
        intervals.iter().map(|i| (i.length_s, i.hist.max())).collect::<Vec<_>>()
    );
    let _ = std::fs::remove_dir_all(&log_dir);
    assert!(horizon_messages::leftover_nodes(&names).is_empty(), "the telemetry node is gone after stop");
    assert!(horizon_messages::leftover_services(&names).is_empty());
}
