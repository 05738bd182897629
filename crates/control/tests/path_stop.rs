//! An expired plan's stop keeps to the plan's path (the planner checked
//! clearance along all of its prediction, not only the part the controller
//! may execute): the arm slows down along the remaining path
//! (`ControllerConfig::path_stop_s`) instead of braking in place, which
//! goes straight along the tangent in joint space, or where the brake
//! saturates, wherever the nearest feasible acceleration points.

mod common;

use common::{light_chain, G};
use horizon_arm::{Arm, ArmState, Integrator, Joints};
use horizon_control::{Controller, ControllerConfig};
use horizon_messages::{horizon_flags, mode, status, Header, Horizon};

#[global_allocator]
static ALLOC: horizon_alloc_count::CountingAlloc = horizon_alloc_count::CountingAlloc;

const MS: u64 = 1_000_000;

/// A curved path in joint space: joints 1 and 2 go round a circle of
/// radius `r` (rad) at `w` rad/s, the others swing gently.
fn path(n: usize, r: f64, w: f64, t: f64) -> (Joints, Joints, Joints) {
    let (mut q, mut qd, mut qdd) = (Joints::zeros(), Joints::zeros(), Joints::zeros());
    let a = w * t;
    q[0] = r * a.sin();
    qd[0] = r * w * a.cos();
    qdd[0] = -r * w * w * a.sin();
    q[1] = 0.3 + r * a.cos();
    qd[1] = -r * w * a.sin();
    qdd[1] = -r * w * w * a.cos();
    for i in 2..n {
        let k = 0.2 * (i as f64);
        q[i] = 0.1 + k * (0.5 * a).sin() * r;
        qd[i] = k * 0.5 * w * (0.5 * a).cos() * r;
        qdd[i] = -k * 0.25 * w * w * (0.5 * a).sin() * r;
    }
    (q, qd, qdd)
}

/// A 0.6 s window of `path` from t = 0 (16 nodes), valid for 0.3 s.
fn window(arm: &Arm, r: f64, w: f64, t0_ns: u64) -> Box<Horizon> {
    let n = arm.n();
    let mut h = Horizon::boxed_zeroed();
    h.header = Header::derived(1, t0_ns);
    h.header.publish_ns = t0_ns;
    h.n = n as u32;
    h.nodes = 16;
    h.status = status::SOLVED;
    h.flags = horizon_flags::HAS_TORQUE;
    h.t0_ns = t0_ns;
    h.valid_until_ns = t0_ns + 300 * MS;
    for k in 0..16 {
        let t = 0.6 * k as f64 / 15.0;
        let (q, qd, qdd) = path(n, r, w, t);
        let tau = arm.inverse_dynamics(&q, &qd, &qdd);
        h.t[k] = t;
        for i in 0..n {
            h.q[k][i] = q[i];
            h.qd[k][i] = qd[i];
            h.tau[k][i] = tau[i];
        }
    }
    for i in 0..n {
        h.q0[i] = h.q[0][i];
        h.qd0[i] = h.qd[0][i];
    }
    h
}

#[derive(Debug)]
struct Stop {
    /// Max over the ticks after expiry of the distance (max over joints)
    /// from q to the nearest point of the planned path (rad).
    off_path: f64,
    /// Braking ticks along the path, stops abandoned.
    along: u64,
    abandoned: u64,
    /// The arm came to rest and was held.
    held: bool,
    max_ratio: f64,
    allocations: u64,
}

fn run(arm: &Arm, r: f64, w: f64, path_stop_s: f64) -> Stop {
    let n = arm.n();
    let cfg = ControllerConfig { path_stop_s, ..ControllerConfig::default() };
    let mut c = Controller::new(arm.clone(), cfg);
    let t0 = 7_000 * MS;
    let h = window(arm, r, w, t0);
    let (q0, qd0, _) = path(n, r, w, 0.0);
    let mut s = ArmState::new(q0, qd0);
    assert!(c.offer(&h, &s.q, &s.qd, t0).is_ok());
    // The planned path, densely sampled (the whole 0.6 s prediction).
    let dense: Vec<Joints> = (0..=1200).map(|k| path(n, r, w, 0.6 * k as f64 / 1200.0).0).collect();
    let integ = Integrator::new(4);
    let (mut off_path, mut max_ratio, mut held): (f64, f64, bool) = (0.0, 0.0, false);
    let mut states = Vec::with_capacity(2000);
    let ((), allocations) = horizon_alloc_count::count(|| {
        for k in 0..1500u64 {
            let now = t0 + k * MS;
            let out = c.tick(&s.q, &s.qd, now);
            for i in 0..n {
                let l = arm.link(i).tau;
                assert!(out.tau[i] >= l.lo && out.tau[i] <= l.hi, "tick {k}: torque outside the limits");
                max_ratio = max_ratio.max(out.tau[i].abs() / l.hi);
            }
            held |= out.mode & mode::HOLDING != 0;
            if k >= 300 && states.len() < states.capacity() {
                states.push(s.q);
            }
            s = integ.step(arm, &s, &out.tau, 1e-3);
        }
    });
    for q in &states {
        let d = dense.iter().map(|p| (q - p).amax()).fold(f64::INFINITY, f64::min);
        off_path = off_path.max(d);
    }
    Stop {
        off_path,
        along: c.counters.path_stop_ticks,
        abandoned: c.counters.path_stops_abandoned,
        held: held && s.qd.amax() < 1e-3,
        max_ratio,
        allocations,
    }
}

#[test]
fn an_expired_plan_stops_along_its_path() {
    for (name, arm, r, w) in [
        ("2-link thesis, horizontal", Arm::thesis_two_link(0.0), 0.4, 6.0),
        ("2-link thesis, vertical", Arm::thesis_two_link(G), 0.4, 4.0),
        ("6-link chain, limits 1.5 g", light_chain(6, 1.5), 0.3, 4.0),
    ] {
        let along = run(&arm, r, w, 0.25);
        let in_place = run(&arm, r, w, 0.0);
        println!(
            "{name}: off the path along it {:.4} rad (abandoned {}), in place {:.4} rad; max |τ|/limit {:.2} / {:.2}",
            along.off_path, along.abandoned, in_place.off_path, along.max_ratio, in_place.max_ratio
        );
        assert!(along.along > 50, "{name}: {along:?}");
        assert_eq!(along.abandoned, 0, "{name}: {along:?}");
        assert!(along.held && in_place.held, "{name}: {along:?} {in_place:?}");
        assert_eq!(along.allocations, 0, "{name}: the stop allocated");
        assert!(along.off_path < 0.01, "{name}: {along:?}");
        // The stop in place leaves the path: what this replaces.
        assert_eq!(in_place.along, 0, "{name}");
        assert!(in_place.off_path > 3.0 * along.off_path.max(0.005), "{name}: {in_place:?} vs {along:?}");
    }
}

/// A new valid horizon during the stop ends it: tracking resumes.
#[test]
fn a_fresh_plan_ends_the_stop() {
    let arm = Arm::thesis_two_link(G);
    // Far-state thresholds wide enough to take a plan from rest while the
    // arm is still slowing down.
    let cfg = ControllerConfig { max_qd_error: 10.0, ..ControllerConfig::default() };
    let mut c = Controller::new(arm.clone(), cfg);
    let t0 = 7_000 * MS;
    let h = window(&arm, 0.4, 4.0, t0);
    let (q0, qd0, _) = path(2, 0.4, 4.0, 0.0);
    let mut s = ArmState::new(q0, qd0);
    assert!(c.offer(&h, &s.q, &s.qd, t0).is_ok());
    let integ = Integrator::new(4);
    let mut modes = Vec::new();
    for k in 0..500u64 {
        let now = t0 + k * MS;
        if k == 350 {
            // Planned from where the arm is now, starting now.
            let mut fresh = Horizon::boxed_zeroed();
            horizon_control::plan::fill_move(&mut fresh, &arm, 2, now, 0.0, &s.q, &s.q, 1.0, 0.6, 16);
            assert!(c.offer(&fresh, &s.q, &s.qd, now).is_ok(), "{:?}", c.validate(&fresh, &s.q, &s.qd, now));
        }
        let out = c.tick(&s.q, &s.qd, now);
        modes.push(out.mode);
        s = integ.step(&arm, &s, &out.tau, 1e-3);
    }
    assert!(modes[301..350].iter().all(|m| m & mode::BRAKING != 0), "braking along the path after expiry");
    assert!(modes[350..].iter().all(|m| m & mode::TRACKING != 0), "tracking the fresh plan");
}
