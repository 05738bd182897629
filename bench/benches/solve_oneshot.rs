//! One-shot solves of the thesis scenarios S1-S6 by every method at the
//! scenario's own N (data/scenarios/*.toml via horizon_scenario::load), with
//! the scenario's `[solver]` settings (tolerance 1e-6, adaptive clearance
//! with its refinement rounds): the whole `solve_scenario` call, report
//! included. After criterion's figures a table of the solver's own time per
//! round (Report::solve_time / rounds) is printed.
//! Run: cargo bench -p horizon-bench --bench solve_oneshot

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use horizon_bench::scenario;
use horizon_ocp::{solve_scenario, Method, SolveOptions};
use std::hint::black_box;
use std::time::Duration;

fn oneshot(c: &mut Criterion) {
    let mut g = c.benchmark_group("solve_scenario");
    let mut table = Vec::new();
    for name in ["s1", "s2", "s3", "s4", "s5", "s6"] {
        let s = scenario(name);
        for method in Method::ALL {
            let mut opts = SolveOptions::from_section(&s.solver);
            opts.method = method;
            let r = solve_scenario(&s, &opts).expect("solve");
            table.push(format!(
                "{name} {:<15} N={:>2} {:?} iters={:>3} rounds={} vars={} cons={} solver={:>9.2?} per-round={:>9.2?}",
                method.name(),
                r.nodes,
                r.status,
                r.iterations,
                r.rounds,
                r.num_vars,
                r.num_cons,
                r.solve_time,
                r.solve_time / r.rounds as u32
            ));
            g.bench_with_input(BenchmarkId::new(name, method.name()), &opts, |b, o| {
                b.iter(|| solve_scenario(black_box(&s), o).expect("solve"))
            });
        }
    }
    g.finish();
    println!("\nsolver time per scenario x method (one run, Report::solve_time):");
    for l in table {
        println!("  {l}");
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(2));
    targets = oneshot
}
criterion_main!(benches);
