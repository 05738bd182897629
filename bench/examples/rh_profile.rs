//! Profile of the warm receding-horizon re-solve (not a benchmark):
//! per-step wall time, iterations and where the time goes.
//! Run: cargo run --release -p horizon-bench --example rh_profile [steps]
use horizon_bench::{percentile, rh_settings, RecedingHorizon};

fn main() {
    let steps: usize = std::env::args().nth(1).and_then(|v| v.parse().ok()).unwrap_or(50);
    let verbose = std::env::var("RH_VERBOSE").is_ok();
    let mut rh = RecedingHorizon::new(rh_settings(), 0.02);
    eprintln!("vars {} cons {} kkt nnz {:?}", rh.solver.num_vars(), rh.solver.num_cons(), rh.solver.kkt_nonzeros());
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
