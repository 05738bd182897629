//! Warm re-solve time of the receding-horizon planner with each window
//! objective (`[rhc] objective`: `effort-to-go`, the default, and the
//! thesis's `soft-goal`), measured on the same runs, interleaved pass by
//! pass: the real planner (`horizon_receding::RecedingHorizon`, N = 16 over
//! 0.6 s, trapezoidal), replanning every 10 ms of simulated time from the
//! state of an RK4 plant that tracks the newest plan with computed-torque PD,
//! on Experiment 2 (2-link, horizontal) and on the vertical 2-link sweep
//! (data/experiments/vertical.toml, gravity). Each replan's wall time
//! (`Plan::solve_time`: update, warm start, solve) is pooled over the passes;
//! the first replan of each run (a cold start) is left out, and the
//! effort-to-go planner's whole-task guides are solved between replans, not
//! in them (the service solves them on a worker thread).
//! Run: cargo bench -p horizon-bench --bench window_objective [-- PASSES]

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use horizon_arm::{ArmState, Integrator};
use horizon_bench::percentile;
use horizon_receding::{ObstacleEstimate, Plan, PlanOutcome, PlannerSettings, RecedingHorizon};
use horizon_scenario::{Scenario, WindowObjective};

/// One closed-loop run; the warm replans' wall times (µs) and iterations.
fn run(s: &Scenario, objective: WindowObjective) -> (Vec<f64>, Vec<usize>) {
    let mut settings = PlannerSettings::from_scenario(s).expect("an experiment");
    settings.objective = objective;
    // A budget no replan reaches: iteration counts, not the load, end solves.
    settings.budget = Duration::from_secs(3600);
    // The whole-task guide is solved outside the timed replans, as the
    // planner service solves it on its worker thread.
    settings.guide_inline = false;
    let mut planner = RecedingHorizon::new(s, settings).expect("planner");
    let arm = s.arm.clone();
    let integ = Integrator::new(4);
    let cancel = AtomicBool::new(false);
    let mut state: ArmState = s.task.start;
    let mut plan: Option<Plan> = None;
    let (mut times, mut iters) = (Vec::new(), Vec::new());
    let steps = (s.task.duration + 0.5) / 1e-3;
    for k in 0..steps as usize {
        let t = k as f64 * 1e-3;
        if k % 10 == 0 {
            let est: Vec<ObstacleEstimate> =
                s.obstacles.iter().map(|o| ObstacleEstimate::sampled(o, t, 0.01)).collect();
            let outcome = planner.plan(t, &state, &est, &cancel);
            if let Some(req) = planner.take_guide_request() {
                planner.set_guide(req.solve());
            }
            if let PlanOutcome::Planned(p) = outcome {
                if k > 0 {
                    times.push(p.solve_time * 1e6);
                    iters.push(p.iterations);
                }
                plan = Some(p);
            }
        }
        let tau = match &plan {
            Some(p) => {
                let s_rel = (t - p.t0).clamp(0.0, *p.t.last().unwrap());
                let j = p.t.partition_point(|&tk| tk <= s_rel).clamp(1, p.t.len() - 1) - 1;
                let u = (s_rel - p.t[j]) / (p.t[j + 1] - p.t[j]);
                let lerp = |a: &horizon_arm::Joints, b: &horizon_arm::Joints| a * (1.0 - u) + b * u;
                let (q, qd, tau) =
                    (lerp(&p.q[j], &p.q[j + 1]), lerp(&p.qd[j], &p.qd[j + 1]), lerp(&p.tau[j], &p.tau[j + 1]));
                tau + arm.mass_matrix(&state.q) * ((q - state.q) * 400.0 + (qd - state.qd) * 40.0)
            }
            None => arm.gravity_torque(&state.q),
        };
        state = integ.step(&arm, &state, &arm.saturate(&tau), 1e-3);
    }
    (times, iters)
}

fn main() {
    let passes: usize = std::env::args().skip(1).find_map(|a| a.parse().ok()).unwrap_or(5);
    let data = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../data/experiments");
    for file in ["exp2.toml", "vertical.toml"] {
        let s = horizon_scenario::load(data.join(file)).expect("shipped experiment");
        let objectives = [WindowObjective::EffortToGo, WindowObjective::SoftGoal];
        let mut pooled: Vec<(Vec<f64>, Vec<usize>)> = vec![(Vec::new(), Vec::new()); 2];
        for _ in 0..passes {
            for (i, &o) in objectives.iter().enumerate() {
                let (t, it) = run(&s, o);
                pooled[i].0.extend(t);
                pooled[i].1.extend(it);
            }
        }
        let mut p50 = [0.0; 2];
        for (i, (times, iters)) in pooled.iter_mut().enumerate() {
            times.sort_by(|a, b| a.partial_cmp(b).unwrap());
            iters.sort();
            p50[i] = percentile(times, 50.0);
            println!(
                "{file} {:<13} {} warm replans: p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs; iterations p50 {} max {}",
                objectives[i].name(),
                times.len(),
                p50[i],
                percentile(times, 99.0),
                times[times.len() - 1],
                iters[iters.len() / 2],
                iters[iters.len() - 1]
            );
        }
        println!("{file} p50 effort-to-go / soft-goal: {:.2}", p50[0] / p50[1]);
    }
}
