//! [`TvLqr::compute`] allocates nothing after [`TvLqr::new`]: a counting
//! global allocator is armed while gains are computed along real plans
//! (and along a bad one that is refused).
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use horizon_planner::{ObstacleEstimate, PlanOutcome, PlannerSettings, RecedingHorizon, TvLqr};

struct Counting;
thread_local! {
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
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        if ARMED.with(|a| a.get()) {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc_zeroed(l) }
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
fn gains_are_computed_without_allocating() {
    let file = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../data/experiments/gains.toml");
    let s = horizon_scenario::load(file).unwrap();
    let mut planner = RecedingHorizon::new(&s, PlannerSettings::from_scenario(&s).unwrap()).unwrap();
    let obstacles: Vec<ObstacleEstimate> =
        s.obstacles.iter().map(|o| ObstacleEstimate::fixed(o.position(0.0), o.radius)).collect();
    let PlanOutcome::Planned(plan) = planner.plan(0.0, &s.task.start, &obstacles, &AtomicBool::new(false)) else {
        panic!("the first plan of the gains experiment solves")
    };
    let mut lqr = TvLqr::new(&s.arm, s.rhc.unwrap().controller.lqr, 128);
    let mut bad_t = plan.t.clone();
    bad_t[3] = bad_t[2];
    ALLOCS.store(0, Ordering::SeqCst);
    ARMED.with(|a| a.set(true));
    let mut steps = 0;
    for _ in 0..20 {
        steps += lqr.compute(&plan.t, &plan.q, &plan.qd, &plan.tau).unwrap();
    }
    let refused = lqr.compute(&bad_t, &plan.q, &plan.qd, &plan.tau).is_err();
    ARMED.with(|a| a.set(false));
    assert_eq!(ALLOCS.load(Ordering::SeqCst), 0, "heap allocations in TvLqr::compute");
    assert!(refused);
    assert!(steps > 20 * (plan.t.len() - 1));
}
