//! Measures the cost of the time-varying LQR gains ([`TvLqr::compute`]) on
//! the first plan of an experiment (default: data/experiments/gains.toml):
//! `cargo run --release -p horizon-planner --example gains_cost [EXPERIMENT] [REPEATS]`
//! (`LQR_STEP=0.01` overrides the experiment's `lqr_step`).
//! Prints the wall time per computation (min, p50, p90 over REPEATS, default
//! 2000) with the node count, the Riccati sub-steps and the solve time of
//! the plan for comparison.

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use horizon_receding::{ObstacleEstimate, PlanOutcome, PlannerSettings, RecedingHorizon, TvLqr};

fn main() {
    let mut args = std::env::args().skip(1);
    let file = args
        .next()
        .unwrap_or_else(|| concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/experiments/gains.toml").to_string());
    let repeats: usize = args.next().map(|s| s.parse().expect("REPEATS: a whole number")).unwrap_or(2000);
    let s = horizon_scenario::load(&file).unwrap_or_else(|e| panic!("{e}"));
    let mut planner = RecedingHorizon::new(&s, PlannerSettings::from_scenario(&s).unwrap()).unwrap();
    let obstacles: Vec<ObstacleEstimate> =
        s.obstacles.iter().map(|o| ObstacleEstimate::fixed(o.position(0.0), o.radius)).collect();
    let PlanOutcome::Planned(plan) = planner.plan(0.0, &s.task.start, &obstacles, &AtomicBool::new(false)) else {
        panic!("the first plan did not solve")
    };
    let mut lqr_weights = s.rhc.map(|r| r.controller.lqr).unwrap_or_default();
    if let Ok(step) = std::env::var("LQR_STEP") {
        lqr_weights.step = step.parse().expect("LQR_STEP: seconds");
    }
    let mut lqr = TvLqr::new(&s.arm, lqr_weights, 128);
    let mut times = Vec::with_capacity(repeats);
    let mut steps = 0;
    for _ in 0..repeats {
        let t = Instant::now();
        steps = lqr.compute(&plan.t, &plan.q, &plan.qd, &plan.tau).expect("gains");
        times.push(t.elapsed().as_secs_f64() * 1e6);
    }
    times.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let q = |p: f64| times[((times.len() - 1) as f64 * p) as usize];
    println!(
        "{file}: n = {}, {} nodes, {steps} Riccati sub-steps (lqr_step {} s): gains min {:.1} µs, p50 {:.1} µs, p90 {:.1} µs over {repeats}; the plan's solve took {:.1} µs",
        s.arm.n(),
        plan.t.len(),
        lqr_weights.step,
        q(0.0),
        q(0.5),
        q(0.9),
        plan.solve_time * 1e6
    );
}
