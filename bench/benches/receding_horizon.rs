//! Warm receding-horizon re-solve on Experiment 2 (data/experiments/exp2.toml):
//! 2-link, trapezoidal, N = 16 over a 0.6 s horizon, soft terminal goal, the
//! experiment's obstacle moving between solves, the plant advanced 20 ms per
//! step along the plan, warm start from the shifted solution and multipliers.
//! Prints p50 / p99 / max of the per-re-solve times of a 100-step run
//! (repeated, all re-solves pooled; without and with clearance rows for all
//! links) besides criterion's mean (default transcription; `HORIZON_ALL_LINKS=1`
//! for all links).
//! The solver's warm re-solve alone (`horizon_bench::WarmResolveLoop`, which
//! says how that differs from the planner's replan; the planner's own
//! replans are timed by the `window_objective` bench).
//! Run: cargo bench -p horizon-bench --bench receding_horizon

use criterion::{criterion_group, criterion_main, Criterion};
use horizon_bench::{percentile, rh_settings, WarmResolveLoop};
use std::time::Duration;

const STEPS: usize = 100;

fn receding(c: &mut Criterion) {
    // Per-re-solve distribution first: the default transcription (passive
    // links dropped; rebuilt when the passive set changes), then with rows for
    // every link (`TranscribeOptions::all_links`: no rebuilds, larger NLP).
    for all_links in [false, true] {
        let mut times = Vec::new();
        let mut iters = Vec::new();
        let mut rebuilds = 0;
        for _ in 0..5 {
            let mut rh = WarmResolveLoop::new_with(rh_settings(), 0.02, all_links);
            for k in 0..STEPS {
                let (t, info) = rh.step();
                assert!(info.status.is_success(), "step {k}: {:?}", info.status);
                times.push(t.as_secs_f64() * 1e6);
                iters.push(info.iterations);
            }
            rebuilds += rh.rebuilds;
        }
        times.sort_by(|a, b| a.partial_cmp(b).unwrap());
        iters.sort();
        println!(
            "receding_horizon (all_links {all_links}): {} warm re-solves: p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs, mean {:.1} µs; iterations p50 {} max {}; rebuilds {rebuilds}",
            times.len(),
            percentile(&times, 50.0),
            percentile(&times, 99.0),
            times[times.len() - 1],
            times.iter().sum::<f64>() / times.len() as f64,
            iters[iters.len() / 2],
            iters[iters.len() - 1]
        );
    }

    // Criterion: mean time of one warm re-solve (the advance is not timed).
    let mut g = c.benchmark_group("receding_horizon");
    g.bench_function("warm_resolve_2link_N16", |b| {
        b.iter_custom(|n| {
            let mut total = Duration::ZERO;
            let mut rh = WarmResolveLoop::new(rh_settings(), 0.02);
            for k in 0..n {
                if k > 0 && k % STEPS as u64 == 0 {
                    rh = WarmResolveLoop::new(rh_settings(), 0.02);
                }
                total += rh.step().0;
            }
            total
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(3));
    targets = receding
}
criterion_main!(benches);
