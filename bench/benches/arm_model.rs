//! Cost of the arm model's hot functions, n = 2..8: the RNEA-based model
//! (`arm/…`) and the closed-form kernels the planner uses (`planar/…`:
//! `horizon_arm::PlanarDynamics` value / Jacobian / Hessian of λᵀID, and
//! `horizon_arm::clearance::link_clearance_derivatives` for every link, with
//! and without the Hessian; the frames are computed once per configuration,
//! inside the timed closure, as the transcription's kernels do).
//! Run: cargo bench -p horizon-bench --bench arm_model

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use horizon_arm::clearance::link_clearance_derivatives;
use horizon_arm::kinematics::frames;
use horizon_arm::{ArmState, Integrator, Obstacle, PlanarDynamics, MAX_LINKS};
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

type Mat8 = [[f64; MAX_LINKS]; MAX_LINKS];

fn planar(c: &mut Criterion) {
    let mut g = c.benchmark_group("planar");
    for n in [2usize, 3, 5, 8] {
        let arm = uniform_arm(n);
        let pd = PlanarDynamics::new(&arm);
        let (q, qd, qdd, lam) = (joints(n, 0.3), joints(n, 0.7), joints(n, 1.1), joints(n, 1.9));
        let (q, qd, qdd, lam) = (&q.as_slice()[..n], &qd.as_slice()[..n], &qdd.as_slice()[..n], &lam.as_slice()[..n]);
        g.bench_with_input(BenchmarkId::new("inverse_dynamics", n), &n, |b, _| {
            b.iter(|| pd.inverse_dynamics(black_box(q), black_box(qd), black_box(qdd)))
        });
        let mut blocks: [Mat8; 4] = [[[0.0; MAX_LINKS]; MAX_LINKS]; 4];
        g.bench_with_input(BenchmarkId::new("id_jacobian", n), &n, |b, _| {
            b.iter(|| {
                let [dq, dqd, dqdd, _] = &mut blocks;
                let tau = pd.jacobian(black_box(q), black_box(qd), black_box(qdd), dq, dqd, dqdd);
                black_box(&blocks);
                tau
            })
        });
        g.bench_with_input(BenchmarkId::new("id_hessian_lambda", n), &n, |b, _| {
            b.iter(|| {
                let [hqq, hvq, hvv, haq] = &mut blocks;
                pd.hessian(black_box(q), black_box(qd), black_box(qdd), black_box(lam), hqq, hvq, hvv, haq);
                black_box(&blocks);
            })
        });
        let obstacle = Obstacle::point(0.4, 0.1);
        let mut grad = [0.0; MAX_LINKS];
        let mut hess: Mat8 = [[0.0; MAX_LINKS]; MAX_LINKS];
        g.bench_with_input(BenchmarkId::new("clearance_derivatives_all_links", n), &n, |b, _| {
            b.iter(|| {
                let f = frames(&arm, black_box(q));
                let mut sum = 0.0;
                for l in 0..n {
                    sum += link_clearance_derivatives(&arm, &f, l, &obstacle, &mut grad, None);
                    black_box(&grad);
                }
                sum
            })
        });
        g.bench_with_input(BenchmarkId::new("clearance_derivatives_hessian_all_links", n), &n, |b, _| {
            b.iter(|| {
                let f = frames(&arm, black_box(q));
                let mut sum = 0.0;
                for l in 0..n {
                    sum += link_clearance_derivatives(&arm, &f, l, &obstacle, &mut grad, Some(&mut hess));
                    black_box((&grad, &hess));
                }
                sum
            })
        });
    }
    g.finish();
}

criterion_group!(benches, arm_model, planar);
criterion_main!(benches);
