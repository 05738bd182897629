//! Messages that lie (issue 15): a joint state or a horizon with a NaN, the
//! wrong joint count or a stamp from the future is rejected by the
//! controller, counted by reason, and never acted on. Everything on
//! simulated time: every stamp here is set by hand, none is the real clock.

use horizon_arm::{Arm, ArmState, Integrator, Joints};
use horizon_control::*;
use horizon_messages::{mode, Header, Horizon, JointState, TorqueCommand, MAX_JOINTS};

const MS: u64 = 1_000_000;
const S: u64 = 1_000 * MS;
/// The state timeout of these loops (the service's default, 5 ms).
const TIMEOUT: u64 = 5 * MS;

/// The thesis 2-link arm in a vertical plane: the no-state output is a
/// gravity compensation, so it tells which position it compensated at.
fn arm() -> Arm {
    Arm::thesis_two_link(9.81)
}

fn control_loop() -> ControlLoop {
    ControlLoop::new(Controller::new(arm(), ControllerConfig::default()), TIMEOUT)
}

fn joints(v: &[f64]) -> Joints {
    let mut j = Joints::zeros();
    j.as_mut_slice()[..v.len()].copy_from_slice(v);
    j
}

/// A 2-joint state at (q, q̇), published at `publish_ns`.
fn state(seq: u64, publish_ns: u64, q: &Joints, qd: &Joints) -> JointState {
    let mut s = JointState { header: Header { seq, publish_ns, origin_ns: publish_ns }, n: 2, ..Default::default() };
    for i in 0..2 {
        s.q[i] = q[i];
        s.qd[i] = qd[i];
    }
    s
}

/// A valid 0.6 s window of a 1.2 s move from `from` to `to` starting at
/// `t0`, published at `t0`.
fn plan(seq: u64, t0: u64, from: &Joints, to: &Joints) -> Box<Horizon> {
    let mut h = Horizon::boxed_zeroed();
    plan::fill_move(&mut h, &arm(), seq, t0, 0.0, from, to, 1.2, 0.6, 16);
    h.header.publish_ns = t0;
    h
}

/// Every torque finite and within the arm's limits.
fn assert_within_limits(cmd: &TorqueCommand, what: &str) {
    let arm = arm();
    assert_eq!(cmd.n, 2, "{what}");
    for i in 0..2 {
        let l = arm.link(i).tau;
        assert!(
            cmd.tau[i].is_finite() && cmd.tau[i] >= l.lo && cmd.tau[i] <= l.hi,
            "{what}: τ{} = {}",
            i + 1,
            cmd.tau[i]
        );
    }
    assert!(cmd.tau[2..].iter().all(|&t| t == 0.0), "{what}: padding");
}

/// The no-state output: gravity compensation at `q`, within the limits.
fn gravity_at(q: &Joints) -> [f64; 2] {
    let arm = arm();
    let g = arm.saturate(&arm.gravity_torque(q));
    [g[0], g[1]]
}

#[test]
fn the_tolerance_on_future_stamps_is_one_millisecond() {
    assert_eq!(FUTURE_TOLERANCE_NS, MS);
}

/// Each kind of lying state: rejected with its reason, counted once however
/// many ticks it stays the newest, the tick run as without a state
/// (gravity compensation at the last sound position, not at the lie's).
#[test]
fn a_state_that_lies_is_rejected_counted_once_and_never_used() {
    let mut c = control_loop();
    let now = 100 * S;
    let q_good = joints(&[0.2, 0.9]);
    let zero = Joints::zeros();
    // A sound state first: the position the no-state output must hold.
    let out = c.step(Some(&state(1, now, &q_good, &zero)), None, now);
    assert_eq!(out.cmd.mode & mode::NO_STATE, 0);
    assert_eq!(out.cmd.state_seq, 1);
    assert_eq!(c.state_rejected_total(), 0);

    // Lies at another, finite pose where they are finite at all: a law
    // that used them would compensate gravity there instead.
    let q_lie = joints(&[-1.2, 2.0]);
    let mut nan = state(2, 0, &q_lie, &zero);
    nan.q[1] = f64::NAN;
    let mut inf = state(3, 0, &q_lie, &zero);
    inf.qd[0] = f64::NEG_INFINITY;
    let mut three = state(4, 0, &q_lie, &zero);
    three.n = 3;
    let mut huge_n = state(5, 0, &q_lie, &zero);
    huge_n.n = u32::MAX; // beyond MAX_JOINTS: refused before any indexing by it
                         // (The lie, its publish stamp after the case's start: 1 ms is the time
                         // of its first tick, 10 ms is still ahead on its last, u64::MAX is the
                         // end of time.)
    let cases = [
        (nan, MS, StateReject::NonFinite),
        (inf, MS, StateReject::NonFinite),
        (three, MS, StateReject::WrongJoints),
        (huge_n, MS, StateReject::WrongJoints),
        (state(6, 0, &q_lie, &zero), 10 * MS, StateReject::FutureStamp),
        (state(7, 0, &q_lie, &zero), u64::MAX, StateReject::FutureStamp),
    ];
    let mut t = now;
    for (mut lie, ahead, reason) in cases {
        lie.header.publish_ns = t.saturating_add(ahead);
        let before = c.state_rejected(reason);
        // The same lie on three ticks (the plant silent after it): one rejection.
        for _ in 0..3 {
            t += MS;
            let out = c.step(Some(&lie), None, t);
            let what = format!("state {} ({reason:?})", lie.header.seq);
            assert_eq!(out.cmd.mode, mode::NO_STATE, "{what}");
            assert_eq!(out.cmd.state_seq, 0, "{what}: answers no state");
            assert_within_limits(&out.cmd, &what);
            assert_eq!(out.cmd.tau[..2], gravity_at(&q_good), "{what}: held at the last sound position");
        }
        assert_eq!(c.state_rejected(reason), before + 1, "{reason:?}");
    }
    assert_eq!(c.state_rejected(StateReject::NonFinite), 2);
    assert_eq!(c.state_rejected(StateReject::WrongJoints), 2);
    assert_eq!(c.state_rejected(StateReject::FutureStamp), 2);
    assert_eq!(c.state_rejected(StateReject::Stale), 0);
    assert_eq!(c.state_rejected_total(), 6);
    assert_eq!(c.ctl.counters.no_state_ticks, 18);

    // Exactly at the tolerance is not a lie (the margin is inclusive).
    t += MS;
    let edge = state(8, t + FUTURE_TOLERANCE_NS, &q_good, &zero);
    let out = c.step(Some(&edge), None, t);
    assert_eq!(out.cmd.mode & mode::NO_STATE, 0);
    assert_eq!(out.cmd.state_seq, 8);

    // An old state is not a lie about the arm: once used and then aged past
    // the timeout it counts once as stale, and its position is held.
    let q_old = joints(&[0.4, 0.6]);
    t += MS;
    let old = state(9, t, &q_old, &zero);
    assert_eq!(c.step(Some(&old), None, t).cmd.state_seq, 9);
    for k in 1..=10 {
        let out = c.step(Some(&old), None, t + TIMEOUT + k * MS);
        assert_eq!(out.cmd.mode, mode::NO_STATE);
        assert_eq!(out.cmd.tau[..2], gravity_at(&q_old));
    }
    assert_eq!(c.state_rejected(StateReject::Stale), 1);
    assert_eq!(c.state_rejected_total(), 7);

    // The names the summary's `states_rejected` map uses.
    let names: Vec<&str> = StateReject::ALL.iter().map(|r| r.name()).collect();
    assert_eq!(names, ["wrong_joints", "non_finite", "future_stamp", "stale"]);
    for (i, r) in StateReject::ALL.iter().enumerate() {
        assert_eq!(*r as usize, i);
    }
}

/// The padding past n is never checked, so it is never used either: a NaN
/// there changes nothing.
#[test]
fn garbage_past_the_joint_count_is_ignored() {
    let now = 100 * S;
    let q = joints(&[0.2, 0.9]);
    let qd = joints(&[0.1, -0.3]);
    let (mut a, mut b) = (control_loop(), control_loop());
    let clean = state(1, now, &q, &qd);
    let mut dirty = clean;
    for i in 2..MAX_JOINTS {
        dirty.q[i] = f64::NAN;
        dirty.qd[i] = f64::INFINITY;
    }
    let (x, y) = (a.step(Some(&clean), None, now), b.step(Some(&dirty), None, now));
    assert_eq!(y.cmd.mode & mode::NO_STATE, 0);
    assert_eq!((x.cmd.tau, x.cmd.mode), (y.cmd.tau, y.cmd.mode));
    assert_eq!(b.state_rejected_total(), 0);
}

/// A horizon that arrives with a lying state waits (it was checked against
/// nothing): never offered, never active; with the next sound state it is.
/// (Before, a NaN state passed the far-state check — NaN comparisons are
/// false — and the horizon became the active plan.)
#[test]
fn a_horizon_is_never_checked_against_a_lying_state() {
    let mut c = control_loop();
    let now = 100 * S;
    let q = joints(&[0.0, 1.0]);
    let h = plan(1, now, &q, &joints(&[0.5, 0.5]));
    let mut nan = state(1, now, &q, &Joints::zeros());
    nan.qd[1] = f64::NAN;
    let out = c.step(Some(&nan), Some(&h), now);
    assert!(!out.took_horizon, "kept for a sound state");
    assert_eq!(c.ctl.counters.offered, 0);
    assert!(c.ctl.active().is_none());
    assert_eq!(c.horizons_without_state, 1);
    assert_within_limits(&out.cmd, "NaN state");

    let out = c.step(Some(&state(2, now + MS, &q, &Joints::zeros())), Some(&h), now + MS);
    assert!(out.took_horizon);
    assert_eq!(c.ctl.counters.accepted, 1);
    assert_ne!(out.cmd.mode & mode::TRACKING, 0);
    assert_eq!(out.cmd.horizon_seq, 1);
}

/// Builds a lying horizon for (now, the default validity, the measured q, the goal).
type MakeLie = fn(u64, u64, &Joints, &Joints) -> Box<Horizon>;

/// A horizon stamped in the future, or starting more than a control
/// horizon ahead, is rejected with its own reason and never executed.
#[test]
fn a_horizon_from_the_future_is_rejected_and_never_executed() {
    let mut c = control_loop();
    let now = 100 * S;
    let q = joints(&[0.0, 1.0]);
    let goal = joints(&[0.5, 0.5]);
    let zero = Joints::zeros();
    let validity = c.ctl.config().default_validity_ns;

    // Each lie is made for the time it is offered at.
    let lies: [(MakeLie, Reject); 3] = [
        // Published 1 ms + 1 ns ahead of the controller's clock; otherwise
        // a perfectly good plan for the measured state.
        (
            |t, _, q, goal| {
                let mut h = plan(1, t, q, goal);
                h.header.publish_ns = t + FUTURE_TOLERANCE_NS + 1;
                h
            },
            Reject::FutureStamp,
        ),
        // Starts later than a control horizon from now (planned from the
        // measured state, so the far-state check alone would hold it at
        // node 0 until then and then run it).
        (
            |t, validity, q, goal| {
                let mut h = plan(2, t + validity + 1, q, goal);
                h.header.publish_ns = t;
                h
            },
            Reject::FutureStart,
        ),
        (
            |t, _, q, goal| {
                let mut h = plan(3, t, q, goal);
                h.header.publish_ns = u64::MAX;
                h
            },
            Reject::FutureStamp,
        ),
    ];
    let mut t = now;
    for (make, reason) in lies {
        let h = make(t, validity, &q, &goal);
        let out = c.step(Some(&state(t / MS, t, &q, &zero)), Some(&h), t);
        assert!(out.took_horizon, "offered");
        assert_eq!(c.ctl.seen_seq(), h.header.seq);
        assert!(c.ctl.active().is_none(), "{reason:?}: not the active plan");
        // Never executed, on this tick or the ones after it (while the
        // lying stamps would have become "true").
        for k in 0..400 {
            let tk = t + k * MS;
            let out = c.step(Some(&state(tk / MS + 1, tk, &q, &zero)), None, tk);
            assert_eq!(out.cmd.mode & mode::TRACKING, 0, "{reason:?} at +{k} ms");
            assert_eq!(out.cmd.horizon_seq, 0);
            assert_within_limits(&out.cmd, "braking or holding");
        }
        t += 400 * MS;
    }
    let k = c.ctl.counters;
    assert_eq!(k.rejected(Reject::FutureStamp), 2);
    assert_eq!(k.rejected(Reject::FutureStart), 1);
    assert_eq!(k.rejected_total(), 3);
    assert_eq!(k.accepted, 0);
    assert_eq!(k.tracking_ticks, 0);

    // The edges are honest: stamped exactly at the tolerance, starting
    // exactly a control horizon ahead.
    let mut edge = plan(4, t, &q, &goal);
    edge.header.publish_ns = t + FUTURE_TOLERANCE_NS;
    assert_eq!(c.ctl.offer(&edge, &q, &zero, t), Ok(()));
    let mut edge = plan(5, t + validity, &q, &goal);
    edge.header.publish_ns = t;
    assert_eq!(c.ctl.offer(&edge, &q, &zero, t), Ok(()));

    // The summary's reject map: the old keys unchanged, the new ones added.
    let names: Vec<&str> = Reject::ALL.iter().map(|r| r.name()).collect();
    assert_eq!(
        names,
        ["wrong_joints", "bad_nodes", "non_finite", "status", "stale", "far_state", "future_stamp", "future_start"]
    );
    for (i, r) in Reject::ALL.iter().enumerate() {
        assert_eq!(*r as usize, i);
    }
}

/// A closed loop on simulated time (RK4 plant, gravity) with a lie in every
/// few messages, in turns: the arm still reaches the goal, every output is
/// finite and within the limits, every lie is counted exactly once, and no
/// lying horizon is ever tracked.
#[test]
fn a_closed_loop_among_lies_reaches_the_goal_within_limits() {
    let arm = arm();
    let mut c = control_loop();
    let integ = Integrator::new(4);
    let from = joints(&[0.0, 1.0]);
    let to = joints(&[0.6, 0.4]);
    let t0 = 1_000 * S;
    let mut s = ArmState::new(from, Joints::zeros());
    let mut h = Horizon::boxed_zeroed();
    let mut pending = false;
    let (mut state_lies, mut horizon_lies) = ([0u64; StateReject::COUNT], [0u64; Reject::COUNT]);
    let mut lying_seqs = Vec::new();
    let mut max_ratio: f64 = 0.0;
    for k in 0..3000u64 {
        let now = t0 + k * MS;
        // The plant publishes its state at now; every 7th one is replaced by a lie.
        let mut st = state(k + 1, now, &s.q, &s.qd);
        if k % 7 == 3 {
            let r = match (k / 7) % 3 {
                0 => {
                    st.q[0] = f64::NAN;
                    StateReject::NonFinite
                }
                1 => {
                    st.n = 1;
                    StateReject::WrongJoints
                }
                _ => {
                    st.header.publish_ns = now + 50 * MS;
                    StateReject::FutureStamp
                }
            };
            state_lies[r as usize] += 1;
        }
        // A planner: a fresh window of the move every 50 ms; every third
        // one from the future.
        if k % 50 == 0 && k < 1500 {
            let seq = k / 50 + 1;
            plan::fill_move(&mut h, &arm, seq, t0, k as f64 * 1e-3, &from, &to, 1.2, 0.6, 16);
            h.header.publish_ns = now;
            if seq % 3 == 0 {
                let r = if seq % 2 == 0 {
                    h.header.publish_ns = now + 20 * MS;
                    Reject::FutureStamp
                } else {
                    h.t0_ns = now + 10 * S;
                    Reject::FutureStart
                };
                horizon_lies[r as usize] += 1;
                lying_seqs.push(seq);
            }
            pending = true;
        }
        // (A horizon that arrives with a lying state waits for the next tick.)
        let out = c.step(Some(&st), pending.then_some(&*h), now);
        if out.took_horizon {
            pending = false;
        }
        assert_within_limits(&out.cmd, &format!("tick {k}"));
        assert!(!lying_seqs.contains(&out.cmd.horizon_seq), "tick {k}: tracked lying horizon {}", out.cmd.horizon_seq);
        for i in 0..2 {
            max_ratio = max_ratio.max(out.cmd.tau[i].abs() / arm.link(i).tau.hi);
        }
        let tau = Joints::from_fn(|i, _| out.cmd.tau[i]);
        s = integ.step(&arm, &s, &tau, 1e-3);
    }
    for r in StateReject::ALL {
        assert_eq!(c.state_rejected(r), state_lies[r as usize], "{r:?}");
    }
    let k = c.ctl.counters;
    for r in [Reject::FutureStamp, Reject::FutureStart] {
        assert_eq!(k.rejected(r), horizon_lies[r as usize], "{r:?}: {k:?}");
        assert!(k.rejected(r) > 0);
    }
    assert!(k.accepted >= 15, "{k:?}");
    assert!(max_ratio <= 1.0 + 1e-12);
    assert!((s.q - to).amax() < 0.02, "reached {:?}", &s.q.as_slice()[..2]);
    assert!(s.qd.amax() < 0.05, "at rest: {:?}", &s.qd.as_slice()[..2]);
}

/// A plant that wakes from a stall publishes, freshly stamped, the state of
/// the moment it froze (issue 15: a 190 ms plant stall). With the epoch
/// known the loop judges that state by the run time it was measured at: it
/// is stale, counted once, and the output is the no-state one (the drive
/// brakes on it), not a saturated tracking torque toward where the plan is
/// now; a state measured now is used again.
#[test]
fn a_state_measured_long_ago_but_published_now_is_stale() {
    let epoch = 10 * S;
    let mut ctl = ControlLoop::new(Controller::new(arm(), ControllerConfig::default()), TIMEOUT).with_epoch(epoch);
    let (q0, q1) = (joints(&[0.0, 0.0]), joints(&[1.0, -0.5]));
    let now = epoch + 2 * S;
    let h = plan(1, now - 100 * MS, &q0, &q1);
    let mut fresh = state(1, now - 100 * MS, &q0, &Joints::zeros());
    fresh.t = 1.9;
    let out = ctl.step(Some(&fresh), Some(&h), now - 100 * MS);
    assert!(out.took_horizon);
    assert_eq!(ctl.state_rejected_total(), 0);
    // Measured at run time 1.81 s, published at 2.0 s: 190 ms behind.
    let mut old = state(2, now, &q0, &Joints::zeros());
    old.t = 1.81;
    let out = ctl.step(Some(&old), None, now);
    assert_eq!(ctl.state_rejected(StateReject::Stale), 1);
    assert_ne!(out.cmd.mode & mode::NO_STATE, 0, "the blind output, which the drive does not apply");
    assert_within_limits(&out.cmd, "no-state output");
    ctl.step(Some(&old), None, now + MS);
    assert_eq!(ctl.state_rejected(StateReject::Stale), 1, "counted once");
    let mut current = state(3, now + 2 * MS, &q0, &Joints::zeros());
    current.t = 2.002;
    let out = ctl.step(Some(&current), None, now + 2 * MS);
    assert_eq!(out.cmd.mode & mode::NO_STATE, 0);
    assert_eq!(ctl.state_rejected_total(), 1);
    // Without the epoch the loop cannot tell (the old rule: publish stamp only).
    let mut blind = control_loop();
    blind.step(Some(&old), None, now);
    assert_eq!(blind.state_rejected_total(), 0);
    // A NaN time is a lie, not a stale state.
    let mut nan = state(4, now + 3 * MS, &q0, &Joints::zeros());
    nan.t = f64::NAN;
    ctl.step(Some(&nan), None, now + 3 * MS);
    assert_eq!(ctl.state_rejected(StateReject::NonFinite), 1);
}
