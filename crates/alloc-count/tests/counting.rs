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

#[test]
fn pool_serves_small_allocations_without_the_heap_and_falls_back_when_full() {
    use horizon_alloc_count::{pool_in_use, pool_phase_total, use_pool, POOL_BLOCK, POOL_BLOCKS};
    // Pool tests share one static pool: run them in one test.
    let before_pool = pool_phase_total(2);
    set_phase(2);
    use_pool(true);
    let (b, heap) = count(|| Box::new([7u8; 48]));
    assert_eq!(heap, 0, "a pooled small allocation touched the heap");
    assert_eq!(*b, [7u8; 48]);
    assert_eq!(pool_phase_total(2) - before_pool, 1);
    let in_use = pool_in_use();
    assert!(in_use >= 1);
    drop(b);
    assert_eq!(pool_in_use(), in_use - 1, "freeing did not return the block");
    // Zeroed and grown allocations.
    let (v, heap) = count(|| {
        let mut v = vec![0u64; 8]; // alloc_zeroed, 64 B
        v.extend([1u64; 8]); // grows to 128 B: realloc inside the block
        v
    });
    assert_eq!(heap, 0);
    assert_eq!(v.iter().sum::<u64>(), 8);
    let (big, heap) = count(|| vec![1u8; POOL_BLOCK + 1]);
    assert_eq!(heap, 1, "too large for a block: heap");
    drop((v, big));
    // Exhaustion: the rest spill to the heap and are counted.
    let free = POOL_BLOCKS - pool_in_use();
    let (boxes, heap) = count(|| (0..free + 3).map(|k| Box::new(k as u64)).collect::<Vec<_>>());
    // The Vec's own buffer (8·(free+3) bytes) may or may not fit a block.
    assert!((3..=4).contains(&heap), "spilled {heap}");
    assert_eq!(boxes.len(), free + 3);
    assert!(boxes.iter().enumerate().all(|(k, b)| **b == k as u64));
    use_pool(false);
    set_phase(0);
    drop(boxes);
    assert_eq!(pool_in_use(), 0, "blocks leaked");
    // Off again: the heap serves.
    let (_b, heap) = count(|| Box::new(1u8));
    assert_eq!(heap, 1);
}
