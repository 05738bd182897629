//! Braking and holding under gravity (DESIGN §1: "the controller never
//! executes a stale plan … brakes to rest within torque limits and holds").
//!
//! Arms in a vertical plane (gravity 9.81 m/s² along −y): the thesis 2-link
//! arm (its joint 1 needs up to 27.2 of its 30 N m to hold the arm level),
//! light 3- and 6-link chains (0.3 m, 1 kg links), and chains whose limits
//! are barely above the gravity torque. From a moving state with no valid
//! horizon (or after the active one expires) the controller must keep every
//! output within the limits, bring the arm to rest, and hold the pose it
//! came to rest at: no sag over the following 3 s of simulated time.

mod common;

use common::{joints, light_chain, G};
use horizon_arm::{Arm, ArmState, Integrator, Joints};
use horizon_control::{plan, Controller, ControllerConfig};
use horizon_messages::{mode, Horizon};

#[global_allocator]
static ALLOC: horizon_alloc_count::CountingAlloc = horizon_alloc_count::CountingAlloc;

const MS: u64 = 1_000_000;

/// What a braking-and-holding run measured.
#[derive(Debug)]
struct Outcome {
    /// Time of the first holding tick after `t_start` (s after it): the braking time.
    braking_s: f64,
    /// The state at that tick: where the arm came to rest.
    q_rest: Joints,
    /// Max |q − q_rest| over the 3 s that follow (rad).
    sag: f64,
    /// Max |q̇| over the last 0.5 s (rad/s).
    final_speed: f64,
    /// Max |q − q_rest| at the end (rad).
    end_error: f64,
    /// Max over ticks and joints of |τ| / limit.
    max_ratio: f64,
    /// Max |q̇| (any joint) while braking (rad/s).
    peak_speed: f64,
    /// Union of the output modes.
    modes: u32,
}

/// Closed loop on simulated time (RK4, 4 substeps, 1 kHz), like the lib's
/// `simulate`: `each` may offer horizons before every tick. Runs until the
/// arm has been held for 3 s (or `max_s`), checking every output against
/// the limits.
fn brake_and_hold(
    c: &mut Controller,
    s: &mut ArmState,
    t0: u64,
    max_s: f64,
    mut each: impl FnMut(&mut Controller, &ArmState, u64),
) -> Outcome {
    let arm = c.arm().clone();
    let n = arm.n();
    let integ = Integrator::new(4);
    let mut max_ratio: f64 = 0.0;
    let mut modes = 0;
    let mut rest: Option<(u64, Joints)> = None;
    let (mut sag, mut final_speed, mut peak_speed): (f64, f64, f64) = (0.0, 0.0, 0.0);
    let ticks = (max_s * 1e3) as u64;
    let mut k = 0;
    while k < ticks {
        let now = t0 + k * MS;
        each(c, s, now);
        let out = c.tick(&s.q, &s.qd, now);
        modes |= out.mode;
        for i in 0..n {
            let l = arm.link(i).tau;
            assert!(
                out.tau[i].is_finite() && out.tau[i] >= l.lo && out.tau[i] <= l.hi,
                "tick {k}: joint {} torque {} outside {l:?}",
                i + 1,
                out.tau[i]
            );
            max_ratio = max_ratio.max(out.tau[i].abs() / l.hi);
        }
        if out.mode & mode::BRAKING != 0 {
            peak_speed = peak_speed.max(s.qd.amax());
        }
        if rest.is_none() && out.mode & mode::HOLDING != 0 {
            rest = Some((k, s.q));
        }
        if let Some((k_rest, q_rest)) = rest {
            sag = sag.max((s.q - q_rest).amax());
            if k >= k_rest + 2500 {
                final_speed = final_speed.max(s.qd.amax());
            }
            if k >= k_rest + 3000 {
                break;
            }
        }
        *s = integ.step(&arm, s, &out.tau, 1e-3);
        k += 1;
    }
    let (k_rest, q_rest) = rest.unwrap_or_else(|| panic!("never held within {max_s} s: state {s:?}"));
    assert!(k >= k_rest + 3000, "held for only {} ms", k - k_rest);
    Outcome {
        braking_s: k_rest as f64 * 1e-3,
        q_rest,
        sag,
        final_speed,
        end_error: (s.q - q_rest).amax(),
        max_ratio,
        peak_speed,
        modes,
    }
}

/// From `q`, `qd` with no horizon: brakes within limits, comes to rest, holds.
fn check_brake_and_hold(name: &str, arm: Arm, q: &[f64], qd: &[f64]) -> Outcome {
    let mut c = Controller::new(arm.clone(), ControllerConfig::default());
    let mut s = ArmState::new(joints(q), joints(qd));
    let o = brake_and_hold(&mut c, &mut s, 1_000 * MS, 10.0, |_, _, _| {});
    println!(
        "{name}: braking {:.3} s, travel {:.3} rad, peak speed {:.2} rad/s, rest at {:?}, sag over 3 s {:.2e} rad, end error {:.2e} rad, final speed {:.2e} rad/s, max |τ|/limit {:.3}, g at rest / limit {:.3}",
        o.braking_s,
        (o.q_rest - joints(q)).amax(),
        o.peak_speed,
        &o.q_rest.as_slice()[..arm.n()],
        o.sag,
        o.end_error,
        o.final_speed,
        o.max_ratio,
        (0..arm.n()).map(|i| arm.gravity_torque(&o.q_rest)[i].abs() / arm.link(i).tau.hi).fold(0.0, f64::max),
    );
    assert_ne!(o.modes & mode::BRAKING, 0, "{name}: braked");
    assert_ne!(o.modes & mode::HOLDING, 0, "{name}: held");
    assert_eq!(o.modes & mode::TRACKING, 0, "{name}: no plan ran");
    assert!(o.max_ratio <= 1.0 + 1e-12, "{name}: {o:?}");
    assert!(o.sag < 1e-3, "{name}: the held pose sagged: {o:?}");
    assert!(o.end_error < 1e-4, "{name}: not held where it came to rest: {o:?}");
    assert!(o.final_speed < 1e-4, "{name}: not at rest: {o:?}");
    // Braking never flings a joint past the arm's velocity limit (clipping
    // the computed-torque brake joint by joint did: 11-12 rad/s from 2 on
    // the 6-link arms).
    assert!(
        (0..arm.n()).all(|i| o.peak_speed < arm.link(i).qd.hi),
        "{name}: a joint sped up past its velocity limit while braking: {o:?}"
    );
    assert_eq!(c.counters.holding_ticks, 3001, "{name}: held from the first holding tick on");
    o
}

#[test]
fn thesis_two_link_arm_in_a_vertical_plane_brakes_and_holds() {
    let arm = Arm::thesis_two_link(G);
    // Moving up, and moving down through the level pose where joint 1 needs
    // 27.2 of its 30 N m just to hold the arm (the brake has 2.8 left).
    check_brake_and_hold("2-link up", arm.clone(), &[0.3, 0.5], &[2.0, 2.0]);
    let o = check_brake_and_hold("2-link down through level", arm.clone(), &[0.3, 0.0], &[-2.0, -2.0]);
    assert!(o.max_ratio > 0.99, "the brake saturated: {o:?}");
    // With the shoulder at its limit the elbow still brakes: no joint ever
    // moves faster than at the start (clipping joint by joint reached 4.1
    // rad/s, the elbow reversing and folding 1.3 rad).
    assert!(o.peak_speed <= 2.0 + 1e-9, "{o:?}");
    assert!(o.q_rest[1] < 0.0, "the elbow kept braking its own way: {o:?}");
}

#[test]
fn three_link_arm_in_a_vertical_plane_brakes_and_holds() {
    let arm = light_chain(3, 3.0);
    check_brake_and_hold("3-link up", arm.clone(), &[0.2, 0.3, -0.2], &[2.0, 2.0, 2.0]);
    check_brake_and_hold("3-link down", arm, &[0.2, 0.3, -0.2], &[-2.0, -2.0, -2.0]);
}

#[test]
fn six_link_arm_in_a_vertical_plane_brakes_and_holds() {
    let arm = light_chain(6, 3.0);
    check_brake_and_hold("6-link up", arm.clone(), &[0.2, 0.1, 0.1, -0.1, 0.2, 0.1], &[2.0; 6]);
    check_brake_and_hold("6-link down", arm, &[0.2, 0.1, 0.1, -0.1, 0.2, 0.1], &[-2.0; 6]);
}

/// Limits barely above gravity (5 % above the level arm's gravity torque):
/// moving down through the level pose the brake cannot stop gravity's pull
/// at once, and the arm falls on while braking; it must still end at rest,
/// within limits, and held.
#[test]
fn brake_that_cannot_stop_gravity_at_once_still_ends_at_rest_and_held() {
    for (name, arm, q, qd) in [
        ("3-link, limits 1.05 g", light_chain(3, 1.05), vec![0.1, 0.0, 0.0], vec![-2.0; 3]),
        ("6-link, limits 1.05 g", light_chain(6, 1.05), vec![0.1, 0.0, 0.0, 0.0, 0.0, 0.0], vec![-2.0; 6]),
        ("2-link thesis, level, falling fast", Arm::thesis_two_link(G), vec![0.0, 0.0], vec![-4.0, 0.0]),
    ] {
        let g0 = arm.gravity_torque(&joints(&q));
        let share = (0..arm.n()).map(|i| g0[i].abs() / arm.link(i).tau.hi).fold(0.0, f64::max);
        assert!(share > 0.85, "{name}: gravity at the start is {share:.3} of the limit");
        let o = check_brake_and_hold(name, arm.clone(), &q, &qd);
        // Gravity won for a while: the arm came to rest below where it started.
        assert!(o.q_rest[0] < q[0] - 0.05, "{name}: {o:?}");
        assert!(o.max_ratio > 0.99, "{name}: the brake saturated: {o:?}");
    }
}

/// An active plan that runs out of validity mid-move on a gravity arm: the
/// controller tracks it, brakes when it expires, and ends held.
#[test]
fn expired_plan_on_a_gravity_arm_ends_held() {
    for (name, arm, from, to) in [
        ("2-link", Arm::thesis_two_link(G), joints(&[0.0, 1.0]), joints(&[1.0, 0.5])),
        ("3-link", light_chain(3, 3.0), joints(&[-0.5, 0.5, 0.3]), joints(&[0.8, -0.2, 0.4])),
        (
            "6-link",
            light_chain(6, 3.0),
            joints(&[-0.5, 0.2, 0.2, 0.2, 0.2, 0.2]),
            joints(&[0.6, -0.2, 0.1, 0.3, -0.2, 0.1]),
        ),
    ] {
        let mut c = Controller::new(arm.clone(), ControllerConfig::default());
        let t0 = 5_000 * MS;
        let mut h = Horizon::boxed_zeroed();
        // A 1 s move, one 0.6 s window of it (validity: the default 0.3 s).
        plan::fill_move(&mut h, &arm, 1, t0, 0.0, &from, &to, 1.0, 0.6, 16);
        let mut s = ArmState::new(from, Joints::zeros());
        assert!(c.offer(&h, &s.q, &s.qd, t0).is_ok());
        let o = brake_and_hold(&mut c, &mut s, t0, 10.0, |_, _, _| {});
        println!(
            "{name} expired plan: held from {:.3} s (expired at 0.300 s), sag {:.2e} rad, end error {:.2e} rad, final speed {:.2e} rad/s, max |τ|/limit {:.3}",
            o.braking_s, o.sag, o.end_error, o.final_speed, o.max_ratio
        );
        assert_eq!(c.counters.expired, 1, "{name}");
        assert_ne!(o.modes & mode::TRACKING, 0, "{name}");
        assert_ne!(o.modes & mode::BRAKING, 0, "{name}");
        assert!(o.braking_s > 0.3, "{name}: {o:?}");
        assert!(o.sag < 1e-3 && o.end_error < 1e-4 && o.final_speed < 1e-4, "{name}: {o:?}");
        // It stopped between start and goal (it was moving towards the goal).
        let n = arm.n();
        assert!((0..n).all(|i| (o.q_rest[i] - from[i]) * (to[i] - from[i]) >= -1e-3), "{name}: {o:?}");
    }
}

/// The saturated brake (the limited joints' active set, the Cholesky solves)
/// allocates nothing either, like the rest of `tick` (tests/no_alloc.rs).
#[test]
fn saturated_braking_ticks_without_allocating() {
    let arm = light_chain(6, 1.05);
    let mut c = Controller::new(arm.clone(), ControllerConfig::default());
    let mut s = ArmState::new(joints(&[0.1, 0.0, 0.0, 0.0, 0.0, 0.0]), joints(&[-2.0; 6]));
    let integ = Integrator::new(4);
    let (saturated, allocations) = horizon_alloc_count::count(|| {
        let mut saturated = 0;
        for k in 0..1500u64 {
            let out = c.tick(&s.q, &s.qd, k * MS);
            if out.mode & mode::BRAKING != 0 && out.mode & mode::SATURATED != 0 {
                saturated += 1;
            }
            s = integ.step(&arm, &s, &out.tau, 1e-3);
        }
        saturated
    });
    assert_eq!(allocations, 0, "heap allocations while braking at the limits");
    assert!(saturated > 50, "the limited-joint path ran on {saturated} ticks");
}
