//! [`TvLqr::compute`] allocates nothing after [`TvLqr::new`]: a counting
//! global allocator is armed while gains are computed along real plans
//! (and along a bad one that is refused).
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use horizon_receding::{ObstacleEstimate, PlanOutcome, PlannerSettings, RecedingHorizon, TvLqr};

#[global_allocator]
static ALLOC: horizon_alloc_count::CountingAlloc = horizon_alloc_count::CountingAlloc;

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
    let ((steps, refused), allocations) = horizon_alloc_count::count(|| {
        let mut steps = 0;
        for _ in 0..20 {
            steps += lqr.compute(&plan.t, &plan.q, &plan.qd, &plan.tau).unwrap();
        }
        (steps, lqr.compute(&bad_t, &plan.q, &plan.qd, &plan.tau).is_err())
    });
    assert_eq!(allocations, 0, "heap allocations in TvLqr::compute");
    assert!(refused);
    assert!(steps > 20 * (plan.t.len() - 1));
}
