//! Profile of the warm receding-horizon re-solve (not a benchmark):
//! per-step wall time, iterations and where the time goes.
//! Run: cargo run --release -p horizon-bench --example rh_profile [steps]
//! (`HORIZON_ALL_LINKS=1`: clearance rows for every link, no rebuilds.)
//!
//! `rh_profile planner [experiment] [seconds]` instead runs the planner
//! (`horizon_receding::RecedingHorizon`, rebuilds and cold starts included) in
//! closed loop on simulated time — 1 kHz plant with a computed-torque tracker,
//! a replan every 10 ms — once per `AllLinks` policy (never, always, after the
//! first change), and
//! prints the distribution of `plan` call times and the planner's counters
//! (`HORIZON_ALL_LINKS=never|always|after`: only that policy; `HORIZON_BUDGET_MS`: solve
//! budget, e.g. 100000 under valgrind).
use horizon_bench::{percentile, rh_settings, WarmResolveLoop};
use horizon_receding::AllLinks;

fn main() {
    let arg = std::env::args().nth(1);
    if arg.as_deref() == Some("planner") {
        let exp = std::env::args().nth(2).unwrap_or_else(|| "exp2".into());
        let secs: f64 = std::env::args().nth(3).and_then(|v| v.parse().ok()).unwrap_or(5.0);
        // HORIZON_ALL_LINKS=never / always / after runs only that policy (e.g. under callgrind).
        let only = std::env::var("HORIZON_ALL_LINKS").ok();
        for (name, policy) in
            [("never", AllLinks::Never), ("always", AllLinks::Always), ("after", AllLinks::AfterFirstChange)]
        {
            if only.as_deref().is_none_or(|o| o == name) {
                planner_loop(&exp, secs, policy);
            }
        }
        return;
    }
    let steps: usize = arg.and_then(|v| v.parse().ok()).unwrap_or(50);
    let verbose = std::env::var("RH_VERBOSE").is_ok();
    let mut rh = WarmResolveLoop::new(rh_settings(), 0.02);
    eprintln!(
        "vars {} cons {} kkt nnz {:?} all_links {}",
        rh.solver.num_vars(),
        rh.solver.num_cons(),
        rh.solver.kkt_nonzeros(),
        rh.all_links
    );
    let mut times = Vec::new();
    let (mut ev, mut fa, mut so, mut it) = (0.0, 0.0, 0.0, 0usize);
    for k in 0..steps {
        let (t, info) = rh.step();
        let us = t.as_secs_f64() * 1e6;
        times.push(us);
        ev += info.timings.evaluation.as_secs_f64() * 1e6;
        fa += info.timings.factorization.as_secs_f64() * 1e6;
        so += info.timings.kkt_solve.as_secs_f64() * 1e6;
        it += info.iterations;
        if verbose {
            eprintln!(
                "step {k:3}: {us:8.1} µs {:?} it={} fact={} eval={:.0} fact={:.0} solve={:.0} evals={:?}",
                info.status,
                info.iterations,
                info.factorizations,
                info.timings.evaluation.as_secs_f64() * 1e6,
                info.timings.factorization.as_secs_f64() * 1e6,
                info.timings.kkt_solve.as_secs_f64() * 1e6,
                info.evaluations
            );
        }
        assert!(info.status.is_success(), "step {k}: {:?}", info.status);
    }
    let total: f64 = times.iter().sum();
    times.sort_by(|a, b| a.partial_cmp(b).unwrap());
    println!(
        "re-solves {steps}: p50 {:.0} µs p99 {:.0} µs max {:.0} µs mean {:.0} µs | mean iters {:.1} | share eval {:.0}% fact {:.0}% solve {:.0}% | rebuilds {}",
        percentile(&times, 50.0),
        percentile(&times, 99.0),
        times[times.len() - 1],
        total / steps as f64,
        it as f64 / steps as f64,
        100.0 * ev / total,
        100.0 * fa / total,
        100.0 * so / total,
        rh.rebuilds
    );
}

/// The planner in closed loop (as `crates/receding/tests/closed_loop.rs`).
fn planner_loop(exp: &str, secs: f64, all_links: AllLinks) {
    use horizon_arm::{Integrator, Joints};
    use horizon_receding::{ObstacleEstimate, Plan, PlanOutcome, PlannerSettings, RecedingHorizon};
    use std::sync::atomic::AtomicBool;
    use std::time::Instant;

    let path = horizon_bench::data_dir().join("experiments").join(format!("{exp}.toml"));
    let s = horizon_scenario::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut settings = PlannerSettings::from_scenario(&s).unwrap();
    settings.all_links = all_links;
    // HORIZON_BUDGET_MS overrides the 50 ms solve budget (valgrind is ~50× slower).
    if let Some(ms) = std::env::var("HORIZON_BUDGET_MS").ok().and_then(|v| v.parse().ok()) {
        settings.budget = std::time::Duration::from_millis(ms);
    }
    // HORIZON_BARRIER=adaptive-warm|adaptive|monotone: the solver's barrier rule.
    if let Ok(b) = std::env::var("HORIZON_BARRIER") {
        settings.barrier = match b.as_str() {
            "monotone" => horizon_nlp::Barrier::Monotone,
            "adaptive" => horizon_nlp::Barrier::Adaptive,
            "adaptive-warm" => horizon_nlp::Barrier::AdaptiveWarm,
            other => panic!("HORIZON_BARRIER: expected monotone, adaptive or adaptive-warm, got {other:?}"),
        };
    }
    let mut planner = RecedingHorizon::new(&s, settings).unwrap();
    let (nv, nc) = planner.size();
    let arm = s.arm.clone();
    let cancel = AtomicBool::new(false);
    let integ = Integrator::new(4);
    let mut state = s.task.start;
    let mut plan: Option<Plan> = None;
    let mut times = Vec::new();
    let mut iters = Vec::new();
    let mut min_clearance = f64::INFINITY;
    let estimates = |t: f64| -> Vec<ObstacleEstimate> {
        s.obstacles.iter().map(|o| ObstacleEstimate::sampled(o, t, 0.01)).collect()
    };
    let steps = (secs / 1e-3).round() as usize;
    for k in 0..steps {
        let t = k as f64 * 1e-3;
        if k % 10 == 0 {
            let est = estimates(t);
            let t0 = Instant::now();
            let out = planner.plan(t, &state, &est, &cancel);
            times.push(t0.elapsed().as_secs_f64() * 1e6);
            match out {
                PlanOutcome::Planned(p) => {
                    iters.push(p.iterations);
                    plan = Some(p);
                }
                PlanOutcome::Preempted { .. } => unreachable!("nothing raises the flag"),
                PlanOutcome::Failed { status, .. } => eprintln!("t={t:.3}: replan failed: {status:?}"),
            }
        }
        let tau = match &plan {
            Some(p) if t - p.t0 <= 0.3 => {
                let sp = (t - p.t0).clamp(0.0, *p.t.last().unwrap());
                let j = p.t.partition_point(|&tk| tk <= sp).clamp(1, p.t.len() - 1) - 1;
                let h = p.t[j + 1] - p.t[j];
                let u = (sp - p.t[j]) / h;
                let (h00, h10, h01, h11) = (
                    2.0 * u.powi(3) - 3.0 * u * u + 1.0,
                    u.powi(3) - 2.0 * u * u + u,
                    -2.0 * u.powi(3) + 3.0 * u * u,
                    u.powi(3) - u * u,
                );
                let q_ref: Joints = p.q[j] * h00 + p.qd[j] * (h10 * h) + p.q[j + 1] * h01 + p.qd[j + 1] * (h11 * h);
                let qd_ref = p.qd[j] * (1.0 - u) + p.qd[j + 1] * u;
                let tau_ref = p.tau[j] * (1.0 - u) + p.tau[j + 1] * u;
                tau_ref + arm.mass_matrix(&state.q) * ((q_ref - state.q) * 400.0 + (qd_ref - state.qd) * 40.0)
            }
            _ => arm.mass_matrix(&state.q) * (-state.qd * 20.0) + arm.gravity_torque(&state.q),
        };
        state = integ.step(&arm, &state, &arm.saturate(&tau), 1e-3);
        min_clearance = min_clearance.min(arm.clearance(&state.q, &s.obstacles_at(t + 1e-3)).value);
    }
    let st = planner.stats();
    let mean = times.iter().sum::<f64>() / times.len() as f64;
    times.sort_by(|a, b| a.partial_cmp(b).unwrap());
    iters.sort();
    println!(
        "planner {exp} all_links={all_links:?} ({nv} vars, {nc} cons at start): {} plans, wall p50 {:.0} µs p90 {:.0} µs p99 {:.0} µs max {:.0} µs mean {:.0} µs | iterations p50 {} p99 {} max {} | rebuilds {} cold starts {} failed {} escapes {} retries {} relaxed {} | min clearance {:.3}",
        times.len(),
        percentile(&times, 50.0),
        percentile(&times, 90.0),
        percentile(&times, 99.0),
        times[times.len() - 1],
        mean,
        iters[iters.len() / 2],
        iters[(iters.len() * 99).div_ceil(100) - 1],
        iters[iters.len() - 1],
        st.rebuilds,
        st.cold_starts,
        st.failed,
        st.escapes,
        st.retries,
        st.relaxed,
        min_clearance
    );
}
