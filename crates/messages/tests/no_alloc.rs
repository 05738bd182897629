//! Heap use of the iceoryx2 plumbing once the ports exist: draining a
//! subscriber to the newest sample must not allocate at all; publishing
//! (loan_uninit + write_payload + send) costs iceoryx2 0.10 exactly one small
//! allocation per loan (the reference-counted `ChunkMutSharedState` it boxes
//! for every loaned sample, freed again at `send`) and nothing else. This test
//! pins both, so an iceoryx2 upgrade that changes either is noticed, and
//! checks that horizon-alloc-count's real-time block pool absorbs that one
//! allocation, so a pooled loop thread publishes without touching the heap.

use horizon_messages::*;

#[global_allocator]
static ALLOC: horizon_alloc_count::CountingAlloc = horizon_alloc_count::CountingAlloc;

use horizon_alloc_count::count;

#[test]
fn drain_never_allocates_and_publish_at_most_once() {
    let names = ServiceNames::new(&ServiceNames::unique_run_id("noalloc")).unwrap();
    let node = node("noalloc", &names).unwrap();
    let svc = open_service::<JointState>(&node, &names, Qos::LATEST_VALUE).unwrap();
    let publ = publisher(&svc).unwrap();
    let sub = subscriber(&svc, Qos::LATEST_VALUE).unwrap();
    // Warm up: first connections are set up lazily.
    for k in 1..=3 {
        publish(&publ, JointState { header: Header::source(k), ..Default::default() });
        let _ = drain_latest(&sub);
    }
    let (sample, a_loan) = count(|| publ.loan_uninit().unwrap());
    let sample = sample.write_payload(JointState::default());
    let (_, a_send) = count(|| sample.send().unwrap());
    assert!(a_loan <= 1, "loan_uninit allocated {a_loan} times");
    assert_eq!(a_send, 0, "send allocated");
    let (_, a_pub) = count(|| {
        for k in 4..1004 {
            assert!(publish(&publ, JointState { header: Header::source(k), ..Default::default() }));
        }
    });
    let (_, a_recv) = count(|| {
        for k in 1004..2004 {
            publish(&publ, JointState { header: Header::source(k), ..Default::default() });
            let (s, _) = drain_latest(&sub);
            assert_eq!(s.map(|s| s.header.seq), Some(k));
        }
    });
    let (_, a_empty) = count(|| {
        for _ in 0..1000 {
            assert!(drain_latest(&sub).0.is_none());
        }
    });
    eprintln!("allocations: publish {a_pub}, publish+drain {a_recv}, empty drain {a_empty}");
    assert!(a_pub <= 1000, "more than one allocation per publish: {a_pub}");
    assert!(a_recv <= 1000, "receiving allocated: {a_recv} for 1000 publish+drain");
    assert_eq!(a_empty, 0, "draining an empty subscriber allocated");

    // With the real-time block pool on (what the controller's loop thread
    // does), that one allocation per loan comes from the pool: no heap at all,
    // and every block is back after each send.
    horizon_alloc_count::use_pool(true);
    let (_, heap) = count(|| {
        for k in 2004..3004 {
            assert!(publish(&publ, JointState { header: Header::source(k), ..Default::default() }));
            let (s, _) = drain_latest(&sub);
            assert_eq!(s.map(|s| s.header.seq), Some(k));
        }
    });
    let in_use = horizon_alloc_count::pool_in_use();
    horizon_alloc_count::use_pool(false);
    assert_eq!(heap, 0, "pooled publish+drain touched the heap {heap} times");
    assert_eq!(in_use, 0, "pool blocks still held after send");
}
