//! The counter must see allocations (or every "zero allocations" test built on
//! it would pass vacuously) and must not see other threads'.
#[global_allocator]
static ALLOC: horizon_alloc_count::CountingAlloc = horizon_alloc_count::CountingAlloc;

use horizon_alloc_count::{count, phase_total, set_phase};

#[test]
fn counts_this_threads_allocations() {
    let (v, n) = count(|| {
        let mut v: Vec<u64> = Vec::with_capacity(4);
        v.extend([1, 2, 3, 4, 5]); // realloc
        std::hint::black_box(Box::new(7u8));
        v
    });
    assert_eq!(v.len(), 5);
    assert_eq!(n, 3, "with_capacity + growth realloc + Box");
    let (_, n) = count(|| std::hint::black_box(1 + 1));
    assert_eq!(n, 0);
}

#[test]
fn ignores_other_threads_and_nests() {
    let (_, n) = count(|| {
        std::thread::scope(|s| {
            s.spawn(|| {
                for _ in 0..100 {
                    std::hint::black_box(vec![0u8; 64]);
                }
            });
        });
    });
    // Spawning a thread allocates on this thread (a handful), the 100 vectors
    // of the other thread are not counted.
    assert!(n < 50, "counted another thread's allocations: {n}");
    let (inner, outer) = count(|| count(|| std::hint::black_box(Box::new(1u32))).1);
    assert_eq!((inner, outer), (1, 1));
}

#[test]
fn phases_accumulate_process_wide() {
    let before = phase_total(3);
    set_phase(3);
    std::hint::black_box(Box::new([0u8; 32]));
    std::hint::black_box(Box::new([0u8; 32]));
    set_phase(0);
    std::hint::black_box(Box::new([0u8; 32]));
    assert_eq!(phase_total(3) - before, 2);
}
