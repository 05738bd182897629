//! Cost of the arm model's hot functions, n = 2..8.
//! Run: cargo bench -p horizon-bench --bench arm_model

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use horizon_arm::{ArmState, Integrator, Obstacle};
use horizon_bench::{joints, uniform_arm};
use std::hint::black_box;

fn arm_model(c: &mut Criterion) {
    let mut g = c.benchmark_group("arm");
    for n in [2usize, 3, 5, 8] {
        let arm = uniform_arm(n);
        let (q, qd, tau) = (joints(n, 0.3), joints(n, 0.7), joints(n, 1.1));
        g.bench_with_input(BenchmarkId::new("inverse_dynamics", n), &n, |b, _| {
            b.iter(|| arm.inverse_dynamics(black_box(&q), black_box(&qd), black_box(&tau)))
        });
        g.bench_with_input(BenchmarkId::new("forward_dynamics", n), &n, |b, _| {
            b.iter(|| arm.forward_dynamics(black_box(&q), black_box(&qd), black_box(&tau)))
        });
        g.bench_with_input(BenchmarkId::new("forward_dynamics_derivatives", n), &n, |b, _| {
            b.iter(|| arm.forward_dynamics_derivatives(black_box(&q), black_box(&qd), black_box(&tau)))
        });
        let obstacle = Obstacle::point(0.4, 0.1);
        g.bench_with_input(BenchmarkId::new("clearance_gradient_all_links", n), &n, |b, _| {
            b.iter(|| (0..n).map(|l| arm.link_clearance_gradient(black_box(&q), l, &obstacle).0).sum::<f64>())
        });
        let integ = Integrator::new(4);
        let s = ArmState::new(q, qd);
        g.bench_with_input(BenchmarkId::new("rk4_1ms_4_substeps", n), &n, |b, _| {
            b.iter(|| integ.step(&arm, black_box(&s), black_box(&tau), 1e-3))
        });
    }
    g.finish();
}

criterion_group!(benches, arm_model);
criterion_main!(benches);
