//! The controller on simulated time: interpolation, each rejection reason,
//! relaxed plans, the three tracking laws, braking, holding and saturation.

use horizon_arm::{Arm, ArmState, Integrator, Joints};
use horizon_control::*;
use horizon_messages::{mode, status, Horizon};

fn two_link() -> Arm {
    Arm::thesis_two_link(0.0)
}

const S: u64 = 1_000_000_000;

#[test]
fn hermite_reproduces_a_cubic() {
    // q(t) = t³ on nodes; Hermite with exact slopes is exact for cubics.
    let mut h = Horizon::boxed_zeroed();
    h.n = 1;
    h.nodes = 5;
    for k in 0..5 {
        let t = 0.1 * k as f64;
        h.t[k] = t;
        h.q[k][0] = t * t * t;
        h.qd[k][0] = 3.0 * t * t;
        h.tau[k][0] = k as f64;
    }
    let mut c = 0;
    for s in [0.0, 0.05, 0.13, 0.27, 0.4] {
        let r = interpolate(&h, 1, s, &mut c);
        assert!((r.q[0] - s * s * s).abs() < 1e-12, "{s}");
        assert!((r.qd[0] - 3.0 * s * s).abs() < 1e-12);
        assert!((r.qdd[0] - 6.0 * s).abs() < 1e-9);
    }
    let r = interpolate(&h, 1, 0.15, &mut c);
    assert!((r.tau[0] - 1.5).abs() < 1e-12, "linear torque");
    // The cursor also works backwards.
    let r = interpolate(&h, 1, 0.01, &mut c);
    assert!((r.q[0] - 1e-6).abs() < 1e-12);
}

fn valid_plan(arm: &Arm, seq: u64, t0: u64, from: &Joints, to: &Joints) -> Box<Horizon> {
    let mut h = Horizon::boxed_zeroed();
    plan::fill_move(&mut h, arm, seq, t0, 0.0, from, to, 1.0, 1.2, 32);
    h
}

/// Arm, controller, measured (q, q̇), a goal and "now" for the offer tests.
fn offer_fixture() -> (Arm, Controller, Joints, Joints, Joints, u64) {
    let arm = two_link();
    let c = Controller::new(arm.clone(), ControllerConfig::default());
    let q = Joints::from_column_slice(&[0.0, 1.0, 0., 0., 0., 0., 0., 0.]);
    let goal = Joints::from_column_slice(&[0.5, 0.5, 0., 0., 0., 0., 0., 0.]);
    (arm, c, q, Joints::zeros(), goal, 100 * S)
}

#[test]
fn rejects_each_reason_and_counts() {
    let (arm, mut c, q, qd, goal, now) = offer_fixture();

    let mut h = valid_plan(&arm, 1, now, &q, &goal);
    h.status = status::MAX_ITERATIONS;
    assert_eq!(c.offer(&h, &q, &qd, now), Err(Reject::Status));

    let h = valid_plan(&arm, 2, now - S, &q, &goal); // validity 0.3 s: stale
    assert_eq!(c.offer(&h, &q, &qd, now), Err(Reject::Stale));

    let mut h = valid_plan(&arm, 3, now, &q, &goal);
    h.valid_until_ns = now - 1;
    assert_eq!(c.offer(&h, &q, &qd, now), Err(Reject::Stale));

    let far = Joints::from_column_slice(&[0.4, 1.0, 0., 0., 0., 0., 0., 0.]);
    let h = valid_plan(&arm, 4, now, &far, &goal);
    assert_eq!(c.offer(&h, &q, &qd, now), Err(Reject::FarState));

    let mut h = valid_plan(&arm, 5, now, &q, &goal);
    h.qd[3][1] = f64::NAN;
    assert_eq!(c.offer(&h, &q, &qd, now), Err(Reject::NonFinite));

    let mut h = valid_plan(&arm, 6, now, &q, &goal);
    h.nodes = 1;
    assert_eq!(c.offer(&h, &q, &qd, now), Err(Reject::BadNodes));
    h.nodes = 32;
    h.t[5] = h.t[4];
    assert_eq!(c.offer(&h, &q, &qd, now), Err(Reject::BadNodes));

    let mut h = valid_plan(&arm, 7, now, &q, &goal);
    h.n = 3;
    assert_eq!(c.offer(&h, &q, &qd, now), Err(Reject::WrongJoints));

    let zero = Horizon::boxed_zeroed();
    assert!(c.offer(&zero, &q, &qd, now).is_err(), "a zeroed horizon is never executed");

    assert!(c.active().is_none());
    let out = c.tick(&q, &qd, now);
    assert_ne!(out.mode & (mode::BRAKING | mode::HOLDING), 0);
    assert_eq!(out.horizon_seq, 0);

    let h = valid_plan(&arm, 8, now, &q, &goal);
    assert_eq!(c.offer(&h, &q, &qd, now), Ok(()));
    let out = c.tick(&q, &qd, now + 1_000_000);
    assert_ne!(out.mode & mode::TRACKING, 0);
    assert_eq!(out.horizon_seq, 8);

    let k = c.counters;
    assert_eq!(k.rejected(Reject::Status), 1);
    assert_eq!(k.rejected(Reject::Stale), 2);
    assert_eq!(k.rejected(Reject::FarState), 1);
    assert_eq!(k.rejected(Reject::NonFinite), 1);
    assert_eq!(k.rejected(Reject::BadNodes), 2); // nodes = 1, equal times
    assert_eq!(k.rejected(Reject::WrongJoints), 2); // n = 3, zeroed (n = 0)
    assert_eq!(k.accepted, 1);
    assert_eq!(k.offered, 10);
}

/// A least-violating (`SOLVED_ELASTIC`) plan runs only when the planner
/// marked it clear of the obstacles themselves; other failed statuses
/// never run, whatever their flags.
#[test]
fn relaxed_plans_run_only_when_clear_of_obstacles() {
    use horizon_messages::horizon_flags::CLEAR_OF_OBSTACLES;
    let (arm, mut c, q, qd, goal, now) = offer_fixture();

    let mut h = valid_plan(&arm, 1, now, &q, &goal);
    h.status = status::SOLVED_ELASTIC;
    h.flags &= !CLEAR_OF_OBSTACLES;
    assert_eq!(c.offer(&h, &q, &qd, now), Err(Reject::Status));
    let mut h = valid_plan(&arm, 2, now, &q, &goal);
    h.status = status::INFEASIBLE;
    h.flags |= CLEAR_OF_OBSTACLES;
    assert_eq!(c.offer(&h, &q, &qd, now), Err(Reject::Status));
    assert!(c.active().is_none());

    let mut h = valid_plan(&arm, 3, now, &q, &goal);
    h.status = status::SOLVED_ELASTIC;
    h.flags |= CLEAR_OF_OBSTACLES;
    assert_eq!(c.offer(&h, &q, &qd, now), Ok(()));
    let out = c.tick(&q, &qd, now + 1_000_000);
    assert_ne!(out.mode & mode::TRACKING, 0);
    assert_eq!(out.horizon_seq, 3);
    let k = c.counters;
    assert_eq!((k.rejected(Reject::Status), k.accepted, k.accepted_relaxed), (2, 1, 1));

    // The strict rule: only plans solved as posed.
    let mut strict =
        Controller::new(arm.clone(), ControllerConfig { run_relaxed_plans: false, ..ControllerConfig::default() });
    assert_eq!(strict.offer(&h, &q, &qd, now), Err(Reject::Status));
    assert!(strict.active().is_none());
}

/// Simulates the loop on simulated time: plant (RK4) + controller.
fn simulate(
    c: &mut Controller,
    s: &mut ArmState,
    t0: u64,
    ticks: u64,
    mut each: impl FnMut(&mut Controller, &ArmState, u64),
) -> (f64, u32) {
    let arm = c.arm().clone();
    let integ = Integrator::new(4);
    let mut max_tau_ratio: f64 = 0.0;
    let mut modes = 0;
    for k in 0..ticks {
        let now = t0 + k * 1_000_000;
        each(c, s, now);
        let out = c.tick(&s.q, &s.qd, now);
        modes |= out.mode;
        for i in 0..arm.n() {
            max_tau_ratio = max_tau_ratio.max(out.tau[i].abs() / arm.link(i).tau.hi);
        }
        *s = integ.step(&arm, s, &out.tau, 1e-3);
    }
    (max_tau_ratio, modes)
}

#[test]
fn tracks_a_valid_plan_in_both_laws() {
    for law in [Law::Joint, Law::Workspace] {
        let arm = two_link();
        let mut c = Controller::new(arm.clone(), ControllerConfig { law, ..Default::default() });
        let from = Joints::from_column_slice(&[0.0, std::f64::consts::FRAC_PI_3, 0., 0., 0., 0., 0., 0.]);
        let to = Joints::from_column_slice(&[0.785, 0.785, 0., 0., 0., 0., 0., 0.]);
        let t0 = 10 * S;
        let mut s = ArmState::new(from, Joints::zeros());
        // A "planner" republishes a 0.6 s window of one move every 100 ms.
        let mut seq = 0;
        let mut h = Horizon::boxed_zeroed();
        let (ratio, modes) = simulate(&mut c, &mut s, t0, 2500, |c, st, now| {
            if (now - t0).is_multiple_of(100 * 1_000_000) {
                seq += 1;
                let offset = (now - t0) as f64 * 1e-9;
                plan::fill_move(&mut h, c.arm(), seq, t0, offset, &from, &to, 1.5, 0.6, 16);
                assert_eq!(c.offer(&h, &st.q, &st.qd, now), Ok(()));
            }
        });
        assert!(ratio <= 1.0 + 1e-12);
        assert_ne!(modes & mode::TRACKING, 0);
        assert!((s.q - to).amax() < 0.02, "{law:?}: reached {:?}", &s.q.as_slice()[..2]);
        assert!(c.counters.accepted >= 20, "{:?}", c.counters);
    }
}

/// A 3-node hold plan with hand-made gains: q_ref is exactly the nodes'
/// q (q̇ = 0), τ_plan and K are linear between nodes.
fn gains_plan(now: u64, flags: u32) -> Box<Horizon> {
    use horizon_messages::horizon_flags::{HAS_GAINS, HAS_TORQUE};
    let mut h = Horizon::boxed_zeroed();
    h.header.seq = 5;
    h.n = 2;
    h.nodes = 3;
    h.status = status::SOLVED;
    h.flags = flags & (HAS_GAINS | HAS_TORQUE);
    h.t0_ns = now;
    let k0 = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0];
    for k in 0..3 {
        h.t[k] = 0.1 * k as f64;
        h.q[k][0] = 0.1;
        h.q[k][1] = 0.5;
        h.tau[k][0] = 1.0 + k as f64;
        h.tau[k][1] = -0.5 * k as f64;
        for (c, g) in k0.iter().enumerate() {
            h.gains[k][c] = g * (1.0 + k as f64); // K_k = (k + 1) K_0
        }
    }
    h.q0[0] = 0.1;
    h.q0[1] = 0.5;
    h
}

#[test]
fn planned_gains_law_applies_the_horizon_gains_exactly() {
    use horizon_messages::horizon_flags::{HAS_GAINS, HAS_TORQUE};
    let arm = two_link();
    let now = 50 * S;
    let mut c = Controller::new(arm.clone(), ControllerConfig { law: Law::PlannedGains, ..Default::default() });
    let h = gains_plan(now, HAS_GAINS | HAS_TORQUE);
    let q = Joints::from_column_slice(&[0.08, 0.52, 0., 0., 0., 0., 0., 0.]);
    let qd = Joints::from_column_slice(&[0.1, -0.2, 0., 0., 0., 0., 0., 0.]);
    assert_eq!(c.offer(&h, &q, &qd, now), Ok(()));
    // Halfway through segment 0: K = 1.5 K_0, τ_plan = (1.5, −0.25);
    // e = (0.02, −0.02, −0.1, 0.2): K_0 e = (0.48, 0.88).
    let out = c.tick(&q, &qd, now + 50_000_000);
    assert_eq!(out.mode, mode::TRACKING | mode::GAINS);
    assert_eq!(out.horizon_seq, 5);
    assert!((out.tau[0] - (1.5 + 1.5 * 0.48)).abs() < 1e-9, "{}", out.tau[0]);
    assert!((out.tau[1] - (-0.25 + 1.5 * 0.88)).abs() < 1e-9, "{}", out.tau[1]);
    // At node 1 exactly: K = 2 K_0, τ_plan = (2, −0.5).
    let out = c.tick(&q, &qd, now + 100_000_000);
    assert!((out.tau[0] - (2.0 + 2.0 * 0.48)).abs() < 1e-9, "{}", out.tau[0]);
    assert!((out.tau[1] - (-0.5 + 2.0 * 0.88)).abs() < 1e-9, "{}", out.tau[1]);
    // Saturation still applies: a large error saturates joint 2 at 6 N m.
    let far = Joints::from_column_slice(&[0.0, 0.4, 0., 0., 0., 0., 0., 0.]);
    let out = c.tick(&far, &Joints::from_column_slice(&[-1.0, -1.0, 0., 0., 0., 0., 0., 0.]), now + 100_000_000);
    assert_eq!(out.tau[1], 6.0);
    assert_ne!(out.mode & mode::SATURATED, 0);

    // Without gains the same horizon is tracked by the joint PD law.
    let mut pd = Controller::new(arm.clone(), ControllerConfig { law: Law::Joint, ..Default::default() });
    let mut fb = Controller::new(arm.clone(), ControllerConfig { law: Law::PlannedGains, ..Default::default() });
    let h = gains_plan(now, HAS_TORQUE);
    assert_eq!(pd.offer(&h, &q, &qd, now), Ok(()));
    assert_eq!(fb.offer(&h, &q, &qd, now), Ok(()));
    let (a, b) = (pd.tick(&q, &qd, now + 50_000_000), fb.tick(&q, &qd, now + 50_000_000));
    assert_eq!(a, b);
    assert_eq!(b.mode & mode::GAINS, 0);

    // Non-finite gains are rejected (only when flagged).
    let mut h = gains_plan(now, HAS_GAINS | HAS_TORQUE);
    h.gains[2][7] = f64::NAN;
    assert_eq!(fb.offer(&h, &q, &qd, now), Err(Reject::NonFinite));
    h.flags = HAS_TORQUE;
    assert_eq!(fb.offer(&h, &q, &qd, now), Ok(()));
}

#[test]
fn brakes_to_rest_within_limits_then_holds() {
    let arm = two_link();
    let mut c = Controller::new(arm.clone(), ControllerConfig::default());
    let q = Joints::from_column_slice(&[0.0, 1.0, 0., 0., 0., 0., 0., 0.]);
    let qd = Joints::from_column_slice(&[3.0, -4.0, 0., 0., 0., 0., 0., 0.]);
    let mut s = ArmState::new(q, qd);
    let (ratio, modes) = simulate(&mut c, &mut s, S, 3000, |_, _, _| {});
    assert!(ratio <= 1.0 + 1e-12, "within limits");
    assert_ne!(modes & mode::BRAKING, 0);
    assert_ne!(modes & mode::HOLDING, 0);
    assert!(s.qd.amax() < 1e-3, "at rest: {:?}", s.qd);
    assert!(c.counters.holding_ticks > 1000);
}

#[test]
fn expired_plan_falls_back_to_braking() {
    let arm = two_link();
    let mut c = Controller::new(arm.clone(), ControllerConfig::default());
    let from = Joints::from_column_slice(&[0.0, 1.0, 0., 0., 0., 0., 0., 0.]);
    let to = Joints::from_column_slice(&[1.0, 0.5, 0., 0., 0., 0., 0., 0.]);
    let t0 = 5 * S;
    let h = valid_plan(&arm, 1, t0, &from, &to);
    let mut s = ArmState::new(from, Joints::zeros());
    assert!(c.offer(&h, &s.q, &s.qd, t0).is_ok());
    let (ratio, modes) = simulate(&mut c, &mut s, t0, 2000, |_, _, _| {});
    assert!(ratio <= 1.0 + 1e-12);
    assert_eq!(c.counters.expired, 1);
    assert_ne!(modes & mode::TRACKING, 0);
    assert_ne!(modes & mode::HOLDING, 0);
    assert!(s.qd.amax() < 1e-2);
    // The arm stopped somewhere between start and goal, not beyond.
    assert!(s.q[0] > 0.0 && s.q[0] < 1.0);
}

#[test]
fn output_never_exceeds_limits_whatever_arrives() {
    let arm = two_link();
    let mut c = Controller::new(arm.clone(), ControllerConfig { kp: 1e6, kd: 1e4, ..Default::default() });
    let q = Joints::from_column_slice(&[0.0, 1.0, 0., 0., 0., 0., 0., 0.]);
    let mut h = valid_plan(&arm, 1, S, &q, &q);
    for k in 0..32 {
        h.qd[k][0] = 1.0; // inconsistent but finite
        h.tau[k][1] = 1e9;
    }
    h.qd[0][0] = 0.0;
    assert!(c.offer(&h, &q, &Joints::zeros(), S).is_ok());
    let out = c.tick(&(q * 1.01), &Joints::from_element(0.5), S + 100_000_000);
    for i in 0..2 {
        assert!(out.tau[i].abs() <= arm.link(i).tau.hi);
    }
    assert_ne!(out.mode & mode::SATURATED, 0);
    let out = c.tick(&Joints::from_element(f64::NAN), &Joints::zeros(), S + 2);
    assert_eq!(out.tau, Joints::zeros());
}
