//! Identities the dynamics must satisfy: they cannot be met by a wrong model.

mod common;
use common::*;
use horizon_arm::{ArmState, Integrator, Joints};

#[test]
fn mass_matrix_is_symmetric_positive_definite() {
    let mut r = rng(1);
    for n in 1..=8 {
        for _ in 0..20 {
            let arm = random_arm(n, 9.81, &mut r);
            let q = random_joints(n, 3.1, &mut r);
            let m = arm.mass_matrix(&q);
            let block = m.view((0, 0), (n, n)).into_owned();
            assert!((block.clone() - block.transpose()).abs().max() < 1e-12, "n={n}: M not symmetric");
            let eig = nalgebra::SymmetricEigen::new(block).eigenvalues;
            assert!(eig.iter().all(|&e| e > 0.0), "n={n}: M not positive definite: {eig}");
        }
    }
}

#[test]
fn thesis_two_link_lumped_constants() {
    // M = [[α + 2β cos q₂, δ + β cos q₂], [δ + β cos q₂, δ]]
    let (alpha, beta, delta) = (0.835783364, 0.05194688, 0.028067364);
    let arm = two_link();
    for &q2 in &[0.0, 0.3, 1.0471975511965976, -2.0, 3.0] {
        let q = Joints::from_column_slice(&[0.7, q2, 0., 0., 0., 0., 0., 0.]);
        let m = arm.mass_matrix(&q);
        let c = q2.cos();
        assert!((m[(0, 0)] - (alpha + 2.0 * beta * c)).abs() < 1e-8, "m11 at q2={q2}: {}", m[(0, 0)]);
        assert!((m[(0, 1)] - (delta + beta * c)).abs() < 1e-8);
        assert!((m[(1, 0)] - (delta + beta * c)).abs() < 1e-8);
        assert!((m[(1, 1)] - delta).abs() < 1e-8);
    }
}

#[test]
fn mdot_minus_two_c_is_skew_symmetric_and_c_matches_rnea() {
    let mut r = rng(2);
    for n in 1..=8 {
        for _ in 0..10 {
            let arm = random_arm(n, 0.0, &mut r);
            let q = random_joints(n, 3.1, &mut r);
            let qd = random_joints(n, 2.0, &mut r);
            let s = arm.mass_matrix_dot(&q, &qd) - arm.coriolis_matrix(&q, &qd) * 2.0;
            assert!((s + s.transpose()).abs().max() < 1e-10, "n={n}: Mdot-2C not skew");
            let cqd = arm.coriolis_matrix(&q, &qd) * qd;
            let rnea = arm.coriolis(&q, &qd);
            assert!((cqd - rnea).abs().max() < 1e-10, "n={n}: C(q,qd)qd != RNEA bias");
            // Ṁ itself against finite differences of M along q̇.
            let eps = 1e-6;
            let fd = (arm.mass_matrix(&(q + qd * eps)) - arm.mass_matrix(&(q - qd * eps))) / (2.0 * eps);
            assert!((fd - arm.mass_matrix_dot(&q, &qd)).abs().max() < 1e-6);
        }
    }
}

fn energy(arm: &horizon_arm::Arm, s: &ArmState) -> f64 {
    arm.kinetic_energy(&s.q, &s.qd) + arm.potential_energy(&s.q)
}

#[test]
fn energy_is_conserved_without_torque_or_gravity() {
    let mut r = rng(3);
    for n in [1, 2, 3, 5, 8] {
        let arm = random_arm(n, 0.0, &mut r);
        let mut s = ArmState::new(random_joints(n, 3.0, &mut r), random_joints(n, 1.0, &mut r));
        let e0 = energy(&arm, &s);
        let integ = Integrator::new(4);
        let dt = 1e-3;
        let mut worst: f64 = 0.0;
        for _ in 0..10_000 {
            s = integ.step(&arm, &s, &Joints::zeros(), dt);
            worst = worst.max((energy(&arm, &s) - e0).abs() / e0);
        }
        assert!(worst < 1e-9, "n={n}: relative energy drift {worst:e} over 10 s");
    }
}

#[test]
fn energy_is_conserved_with_gravity_and_potential_energy_is_right() {
    let mut r = rng(4);
    for n in [1, 2, 4] {
        let arm = random_arm(n, 9.81, &mut r);
        let q = random_joints(n, 3.0, &mut r);
        // V against an independent sum over the centres of mass.
        let pts = arm.joint_points(&q);
        let mut phi = 0.0;
        let mut v = 0.0;
        for i in 0..n {
            phi += q[i];
            v += arm.link(i).mass * 9.81 * (pts[i].y + arm.link(i).com * phi.sin());
        }
        assert!((arm.potential_energy(&q) - v).abs() < 1e-12);
        // g(q) = ∂V/∂q.
        let g = arm.gravity_torque(&q);
        for k in 0..n {
            let mut e = Joints::zeros();
            e[k] = 1e-6;
            let fd = (arm.potential_energy(&(q + e)) - arm.potential_energy(&(q - e))) / 2e-6;
            assert!(rel_err(fd, g[k]) < 1e-6, "n={n}: g[{k}] {} vs dV/dq {fd}", g[k]);
        }
        // Total energy conserved while swinging under gravity.
        let mut s = ArmState::new(q, random_joints(n, 1.0, &mut r));
        let e0 = energy(&arm, &s);
        let scale = arm.kinetic_energy(&s.q, &s.qd) + arm.links().iter().map(|l| l.mass * 9.81).sum::<f64>();
        let integ = Integrator::new(8);
        for _ in 0..5_000 {
            s = integ.step(&arm, &s, &Joints::zeros(), 1e-3);
        }
        assert!((energy(&arm, &s) - e0).abs() / scale < 1e-8, "n={n}: energy drift with gravity");
    }
}

#[test]
fn work_energy_balance_with_torque() {
    // With a constant torque τ, ∫τᵀq̇ dt = τᵀ(q(T) − q(0)) exactly.
    let mut r = rng(5);
    for (n, g) in [(2, 0.0), (3, 9.81), (6, 0.0)] {
        let arm = random_arm(n, g, &mut r);
        let tau = random_joints(n, 2.0, &mut r);
        let s0 = ArmState::new(random_joints(n, 3.0, &mut r), random_joints(n, 0.5, &mut r));
        let mut s = s0;
        let integ = Integrator::new(8);
        for _ in 0..2_000 {
            s = integ.step(&arm, &s, &tau, 1e-3);
        }
        let work = tau.dot(&(s.q - s0.q));
        let de = energy(&arm, &s) - energy(&arm, &s0);
        assert!((de - work).abs() < 1e-8 * (1.0 + work.abs()), "n={n}: ΔE={de} work={work}");
        assert!(work.abs() > 1e-3, "test is meaningless if no work is done");
    }
}

#[test]
fn inverse_of_forward_dynamics_is_identity() {
    let mut r = rng(6);
    for n in 1..=8 {
        for _ in 0..10 {
            let arm = random_arm(n, 9.81, &mut r);
            let q = random_joints(n, 3.0, &mut r);
            let qd = random_joints(n, 2.0, &mut r);
            let tau = random_joints(n, 10.0, &mut r);
            let qdd = arm.forward_dynamics(&q, &qd, &tau);
            let back = arm.inverse_dynamics(&q, &qd, &qdd);
            assert!((back - tau).abs().max() < 1e-9 * (1.0 + tau.abs().max()), "n={n}");
            let qdd2 = random_joints(n, 5.0, &mut r);
            let fwd = arm.forward_dynamics(&q, &qd, &arm.inverse_dynamics(&q, &qd, &qdd2));
            assert!((fwd - qdd2).abs().max() < 1e-8 * (1.0 + qdd2.abs().max()), "n={n}");
        }
    }
}

#[test]
fn forward_dynamics_derivatives_match_finite_differences() {
    let mut r = rng(7);
    for n in 1..=8 {
        let arm = random_arm(n, 9.81, &mut r);
        let q = random_joints(n, 3.0, &mut r);
        let qd = random_joints(n, 2.0, &mut r);
        let tau = random_joints(n, 10.0, &mut r);
        let d = arm.forward_dynamics_derivatives(&q, &qd, &tau);
        assert!((d.qdd - arm.forward_dynamics(&q, &qd, &tau)).abs().max() < 1e-12);
        let h = 1e-6;
        for k in 0..n {
            let mut e = Joints::zeros();
            e[k] = h;
            let dq =
                (arm.forward_dynamics(&(q + e), &qd, &tau) - arm.forward_dynamics(&(q - e), &qd, &tau)) / (2.0 * h);
            let dqd =
                (arm.forward_dynamics(&q, &(qd + e), &tau) - arm.forward_dynamics(&q, &(qd - e), &tau)) / (2.0 * h);
            let dt =
                (arm.forward_dynamics(&q, &qd, &(tau + e)) - arm.forward_dynamics(&q, &qd, &(tau - e))) / (2.0 * h);
            let scale = 1.0 + d.dq.abs().max().max(d.dqd.abs().max()).max(d.dtau.abs().max());
            for i in 0..n {
                assert!(
                    (dq[i] - d.dq[(i, k)]).abs() / scale < 1e-6,
                    "n={n} dqdd{i}/dq{k}: {} vs {}",
                    d.dq[(i, k)],
                    dq[i]
                );
                assert!((dqd[i] - d.dqd[(i, k)]).abs() / scale < 1e-6, "n={n} dqdd/dqd");
                assert!((dt[i] - d.dtau[(i, k)]).abs() / scale < 1e-6, "n={n} dqdd/dtau");
            }
        }
        // Inverse dynamics derivatives too.
        let qdd = random_joints(n, 3.0, &mut r);
        let id = arm.inverse_dynamics_derivatives(&q, &qd, &qdd);
        for k in 0..n {
            let mut e = Joints::zeros();
            e[k] = h;
            let dq =
                (arm.inverse_dynamics(&(q + e), &qd, &qdd) - arm.inverse_dynamics(&(q - e), &qd, &qdd)) / (2.0 * h);
            let dqd =
                (arm.inverse_dynamics(&q, &(qd + e), &qdd) - arm.inverse_dynamics(&q, &(qd - e), &qdd)) / (2.0 * h);
            let scale = 1.0 + id.dq.abs().max().max(id.dqd.abs().max());
            for i in 0..n {
                assert!((dq[i] - id.dq[(i, k)]).abs() / scale < 1e-6, "n={n} dtau/dq");
                assert!((dqd[i] - id.dqd[(i, k)]).abs() / scale < 1e-6, "n={n} dtau/dqd");
            }
        }
    }
}

#[test]
fn an_arm_without_torque_or_gravity_at_rest_stays_at_rest() {
    let arm = two_link();
    let s0 = ArmState::new(Joints::from_column_slice(&[0.3, 1.0, 0., 0., 0., 0., 0., 0.]), Joints::zeros());
    let s = Integrator::new(4).step(&arm, &s0, &Joints::zeros(), 1.0);
    assert_eq!(s, s0);
}

#[test]
fn composite_mass_matrix_equals_rnea_mass_matrix() {
    let mut r = rng(8);
    for n in 1..=8 {
        let arm = random_arm(n, 9.81, &mut r);
        let q = random_joints(n, 3.0, &mut r);
        let fast = arm.mass_matrix(&q);
        let slow = horizon_arm::dynamics::mass_matrix_generic(&arm, &q.as_slice()[..n]);
        for i in 0..n {
            for j in 0..n {
                assert!((fast[(i, j)] - slow[i][j]).abs() < 1e-12, "n={n} M[{i},{j}]");
            }
        }
    }
}
