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
    let id = Identity { service: "teltest", names: names.clone(), start_ns: now, epoch_ns: now, loop_core: None };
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
    assert!(horizon_messages::leftover_nodes(&names).is_empty(), "the telemetry node is gone after stop");
    assert!(horizon_messages::leftover_services(&names).is_empty());
}
