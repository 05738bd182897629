//! How one solve scales: (a) N = 16 … 256 nodes, trapezoidal, 2-link (S4's
//! point-to-point task, nodes-only clearance, one solve from the
//! straight-line guess, Solver::new excluded); (b) n = 2 … 8 links on a
//! uniform arm (gravity on, fixed N = 16, the same kind of task with no
//! obstacle). Prints the ratio per doubling of N.
//! Run: cargo bench -p horizon-bench --bench scaling

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use horizon_arm::ArmState;
use horizon_bench::{joints, scaling_problem_2link, uniform_arm};
use horizon_nlp::{Settings, Solver, Start};
use horizon_ocp::{guess, transcribe, CheckPlan, Method, Ocp};
use horizon_scenario::Goal;
use std::hint::black_box;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

fn settings() -> Settings {
    Settings { tolerance: 1e-6, ..Default::default() }
}

fn scaling(c: &mut Criterion) {
    let cancel = AtomicBool::new(false);
    let mut g = c.benchmark_group("scaling_nodes_2link_trapezoidal");
    let mut rows = Vec::new();
    for nodes in [16usize, 32, 64, 128, 256] {
        let (_ocp, mut tr, x0) = scaling_problem_2link(nodes);
        let mut solver = Solver::new(&tr, settings()).unwrap();
        let info = solver.solve(&mut tr, &Start::Cold(&x0), &cancel);
        assert!(info.status.is_success(), "N={nodes}: {:?}", info.status);
        let t = Instant::now();
        let reps = 5;
        for _ in 0..reps {
            solver.solve(&mut tr, &Start::Cold(&x0), &cancel);
        }
        rows.push((nodes, t.elapsed().as_secs_f64() / reps as f64, info.iterations));
        g.bench_with_input(BenchmarkId::from_parameter(nodes), &nodes, |b, _| {
            b.iter(|| solver.solve(&mut tr, &Start::Cold(black_box(&x0)), &cancel))
        });
    }
    g.finish();
    println!("\nscaling in N (2-link trapezoidal, cold solve, mean of 5):");
    for (k, &(n, t, it)) in rows.iter().enumerate() {
        let ratio = if k > 0 { format!("{:.2}", t / rows[k - 1].1) } else { "-".into() };
        println!(
            "  N={n:>3}: {:>9.3} ms  iters {it:>3}  ratio/doubling {ratio}  per-iter {:.1} µs",
            t * 1e3,
            t * 1e6 / it as f64
        );
    }

    let mut g = c.benchmark_group("scaling_links_N16_trapezoidal");
    let mut rows = Vec::new();
    for n in 2usize..=8 {
        let arm = uniform_arm(n);
        let start = ArmState::new(joints(n, 0.0), joints(n, 0.0));
        let mut goal_q = joints(n, 0.0);
        for i in 0..n {
            goal_q[i] = 0.5 / n as f64 * (i as f64 + 1.0);
        }
        let goal = Goal { q: Some(goal_q), qd: Some(joints(n, 0.0)) };
        let ocp = Ocp::from_parts(arm, start, goal, None, 1.0, 0.0, None, Vec::new(), 0.0, 1.0);
        let nodes = 16;
        let mut tr = transcribe(&ocp, Method::Trapezoidal, nodes, &CheckPlan::nodes_only(nodes - 1), true).unwrap();
        let x0 = guess::straight_line(&tr, &ocp);
        let mut solver = Solver::new(&tr, settings()).unwrap();
        let info = solver.solve(&mut tr, &Start::Cold(&x0), &cancel);
        assert!(info.status.is_success(), "n={n}: {:?}", info.status);
        let t = Instant::now();
        let reps = 5;
        for _ in 0..reps {
            solver.solve(&mut tr, &Start::Cold(&x0), &cancel);
        }
        rows.push((n, t.elapsed().as_secs_f64() / reps as f64, info.iterations));
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| solver.solve(&mut tr, &Start::Cold(black_box(&x0)), &cancel))
        });
    }
    g.finish();
    println!("\nscaling in links (uniform arm, gravity, N=16 trapezoidal, cold solve, mean of 5):");
    for &(n, t, it) in &rows {
        println!("  n={n}: {:>9.3} ms  iters {it:>3}  per-iter {:.1} µs", t * 1e3, t * 1e6 / it as f64);
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(2));
    targets = scaling
}
criterion_main!(benches);
