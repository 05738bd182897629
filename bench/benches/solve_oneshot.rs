//! One-shot solves of the thesis scenarios S1-S6 by every method at the
//! scenario's own N (data/scenarios/*.toml via horizon_scenario::load), with
//! the scenario's `[solver]` settings (tolerance 1e-6, adaptive clearance
//! with its refinement rounds): the whole `solve_scenario` call, report
//! included (group `solve_scenario`).
//!
//! Group `plan`: the same solves as `solve_scenario` through `plan_scenario`,
//! the pipeline without the report's analysis (dense trajectory, replay,
//! clearance summaries): like for like with the IPOPT baseline's timing,
//! which covers its `solver(...)` call only.
//!
//! Group `baseline_set`: trapezoidal and Hermite-Simpson with exactly the
//! CasADi + IPOPT baseline's constraint set (bench/baseline/casadi_ocp.py):
//! 3 fixed check points per interval (s = ¼, ½, ¾), no refinement, one
//! interior-point solve (report included). horizon still drops rows of
//! passive links (the baseline keeps them; they are never active).
//!
//! Group `nodes_only`: trapezoidal and Hermite-Simpson with clearance rows
//! at the nodes only (the thesis's problem; `casadi_ocp.py --checks 0` is
//! the same NLP for IPOPT), one solve from the straight line.
//!
//! After criterion's figures a table of rounds, iterations and the solver's
//! own time (Report::solve_time) is printed.
//! Run: cargo bench -p horizon-bench --bench solve_oneshot

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use horizon_bench::scenario;
use horizon_ocp::{plan_scenario, solve_scenario, ClearanceMode, Method, SolveOptions};
use std::hint::black_box;
use std::time::Duration;

const SCENARIOS: [&str; 6] = ["s1", "s2", "s3", "s4", "s5", "s6"];

fn row(table: &mut Vec<String>, what: &str, name: &str, r: &horizon_ocp::Report) {
    table.push(format!(
        "{what:<14} {name} {:<15} N={:>2} {:?} iters={:>3} rounds={} checks={} vars={} cons={} J={:.5} cont_h={:.1e} pipeline={:>9.2?} solver={:>9.2?} per-round={:>9.2?}",
        r.method_name(),
        r.nodes,
        r.status,
        r.iterations,
        r.rounds,
        r.check_points,
        r.num_vars,
        r.num_cons,
        r.objective,
        r.continuous_clearance,
        r.pipeline_time,
        r.solve_time,
        r.solve_time / r.rounds.max(1) as u32
    ));
}

/// What a group times: the whole `solve_scenario` call or `plan_scenario`
/// (no report).
#[derive(Clone, Copy)]
enum Timed {
    Report,
    Plan,
}

/// One criterion group: every scenario × `methods`, with the scenario's own
/// settings changed by `configure`; one untimed run per case goes into `table`.
fn group(
    c: &mut Criterion,
    table: &mut Vec<String>,
    name: &str,
    timed: Timed,
    methods: &[Method],
    configure: fn(&mut SolveOptions),
) {
    let mut g = c.benchmark_group(name);
    for sc in SCENARIOS {
        let s = scenario(sc);
        for &method in methods {
            let mut opts = SolveOptions::from_section(&s.solver);
            opts.method = method;
            configure(&mut opts);
            let r = solve_scenario(&s, &opts).expect("solve");
            row(table, name, sc, &r);
            g.bench_with_input(BenchmarkId::new(sc, method.name()), &opts, |b, o| match timed {
                Timed::Report => b.iter(|| solve_scenario(black_box(&s), o).expect("solve")),
                Timed::Plan => b.iter(|| plan_scenario(black_box(&s), o).expect("plan").objective),
            });
        }
    }
    g.finish();
}

fn oneshot(c: &mut Criterion) {
    let mut table = Vec::new();
    let collocation = [Method::Trapezoidal, Method::HermiteSimpson];
    group(c, &mut table, "solve_scenario", Timed::Report, &Method::ALL, |_| {});
    group(c, &mut table, "plan", Timed::Plan, &collocation, |_| {});
    group(c, &mut table, "baseline_set", Timed::Report, &collocation, |o| {
        o.clearance.mode = ClearanceMode::Fixed(3);
        o.clearance.refine_rounds = 0;
    });
    // The thesis's problem exactly (clearance at the nodes only, one solve):
    // the same NLP as `casadi_ocp.py --checks 0`, for a like-for-like speed
    // comparison (the default mode above solves a harder problem than any
    // IPOPT run of the baseline: clearance along the whole trajectory).
    group(c, &mut table, "nodes_only", Timed::Report, &collocation, |o| o.clearance.mode = ClearanceMode::NodesOnly);
    println!("\nrounds, iterations and solver time per case (one run, Report::solve_time):");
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
