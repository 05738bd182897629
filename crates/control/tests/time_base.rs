//! The planner on another host (issue 18): its CLOCK_MONOTONIC is not the
//! controller's. With `TimeBase::PlannedState` a horizon is read from the
//! state it was planned from, on the controller's own clock, so an
//! arbitrary offset between the hosts changes nothing; with the default
//! (`PlannerClock`) the same horizons are refused or run at the wrong time.
//! Simulated time: every stamp is set by hand.

use horizon_arm::{Arm, ArmState, Integrator, Joints};
use horizon_control::*;
use horizon_messages::{mode, Header, Horizon, JointState};

#[global_allocator]
static ALLOC: horizon_alloc_count::CountingAlloc = horizon_alloc_count::CountingAlloc;

const MS: u64 = 1_000_000;
const S: u64 = 1_000 * MS;

fn arm() -> Arm {
    Arm::thesis_two_link(9.81)
}

fn joints(v: &[f64]) -> Joints {
    let mut j = Joints::zeros();
    j.as_mut_slice()[..v.len()].copy_from_slice(v);
    j
}

/// State `seq` of run time `t` (s) on the controller's host (epoch `epoch`).
fn state(seq: u64, epoch: u64, t: f64, s: &ArmState) -> JointState {
    let at = epoch + (t * 1e9) as u64;
    let mut m = JointState { header: Header { seq, publish_ns: at, origin_ns: at }, n: 2, t, ..Default::default() };
    for i in 0..2 {
        m.q[i] = s.q[i];
        m.qd[i] = s.qd[i];
    }
    m
}

/// Where every move starts.
const START: [f64; 2] = [0.0, 0.5];

/// What the planner host sends for state `from`: the window from the
/// state's run time of a 1.5 s move from START to `to` (run time 0 to 1.5
/// s), stamped in *its* clock (its epoch `planner_epoch`), published `solve`
/// after its start.
fn horizon(seq: u64, from: &JointState, planner_epoch: u64, solve: u64, to: &Joints) -> Box<Horizon> {
    let mut h = Horizon::boxed_zeroed();
    plan::fill_move(&mut h, &arm(), seq, planner_epoch, from.t, &joints(&START), to, 1.5, 0.6, 16);
    let t0 = h.t0_ns;
    h.valid_until_ns = t0 + 300 * MS;
    h.header = Header { seq, publish_ns: t0 + solve, origin_ns: from.header.origin_ns };
    h.state_seq = from.header.seq;
    h
}

struct Run {
    tracking: u64,
    rejected: u64,
    end: Joints,
}

/// 2 s of closed loop at 1 kHz; every 10 ms the remote planner plans from
/// the state it got 1 ms ago (published 3 ms after it).
fn run(time_base: TimeBase, offset_s: i64) -> Run {
    // Far from 0, so that the other host's epoch is too.
    let epoch = 200_000 * S;
    let planner_epoch = (epoch as i64 + offset_s * S as i64) as u64;
    let mut c = ControlLoop::new(Controller::new(arm(), ControllerConfig::default()), 5 * MS)
        .with_epoch(epoch)
        .with_time_base(time_base);
    let goal = joints(&[0.6, 0.9]);
    let mut s = ArmState::new(joints(&START), Joints::zeros());
    let integ = Integrator::new(4);
    let mut sent: Vec<JointState> = Vec::new();
    let mut pending: Option<Box<Horizon>> = None;
    let mut hseq = 0;
    let mut tracking = 0;
    for k in 0..2000u64 {
        let t = k as f64 * 1e-3;
        let now = epoch + k * MS + 20_000;
        let st = state(k + 1, epoch, t, &s);
        sent.push(st);
        if k % 10 == 4 && k >= 5 {
            hseq += 1;
            let h = horizon(hseq, &sent[(k - 4) as usize], planner_epoch, 3 * MS, &goal);
            pending = c.screen(&h, now).then_some(h);
        }
        let (out, allocations) = horizon_alloc_count::count(|| c.step(Some(&st), pending.as_deref(), now));
        assert_eq!(allocations, 0, "tick {k} allocated");
        if out.took_horizon {
            pending = None;
        }
        if out.cmd.mode & mode::TRACKING != 0 {
            tracking += 1;
        }
        let mut tau = Joints::zeros();
        for i in 0..2 {
            tau[i] = out.cmd.tau[i];
        }
        s = integ.step(&arm(), &s, &tau, 1e-3);
    }
    Run { tracking, rejected: c.ctl.counters.rejected_total(), end: s.q }
}

#[test]
fn a_horizon_is_read_from_its_state_whatever_the_planner_hosts_clock() {
    let goal = joints(&[0.6, 0.9]);
    let same = run(TimeBase::PlannerClock, 0);
    println!(
        "one clock: tracking {} ticks, {} rejected, end error {:.2e}",
        same.tracking,
        same.rejected,
        (same.end - goal).amax()
    );
    assert!(same.tracking > 1900 && same.rejected == 0 && (same.end - goal).amax() < 1e-2);
    for offset in [-3600, -5, 5, 86_400] {
        let r = run(TimeBase::PlannedState, offset);
        println!(
            "planner clock {offset:+} s, read from its state: tracking {} ticks, {} rejected, end error {:.2e}",
            r.tracking,
            r.rejected,
            (r.end - goal).amax()
        );
        assert_eq!(r.rejected, 0, "offset {offset} s");
        assert_eq!(r.tracking, same.tracking, "offset {offset} s: the same closed loop as on one clock");
        assert!((r.end - same.end).amax() < 1e-9, "offset {offset} s");
        // Read in the planner's clock, the same horizons are refused.
        let wrong = run(TimeBase::PlannerClock, offset);
        assert!(
            wrong.tracking < 10 && wrong.rejected > 100,
            "offset {offset} s: {} tracking, {} rejected",
            wrong.tracking,
            wrong.rejected
        );
    }
}

/// A horizon from a state this controller never received (or one long
/// gone) is refused: its age cannot be told.
#[test]
fn a_horizon_from_an_unknown_or_old_state_is_refused() {
    let epoch = 50 * S;
    let mut c = ControlLoop::new(Controller::new(arm(), ControllerConfig::default()), 5 * MS)
        .with_epoch(epoch)
        .with_time_base(TimeBase::PlannedState);
    let s = ArmState::new(joints(&[0.0, 0.5]), Joints::zeros());
    let goal = joints(&[0.6, 0.9]);
    let mut last = state(1, epoch, 0.0, &s);
    for k in 0..2000u64 {
        last = state(k + 1, epoch, k as f64 * 1e-3, &s);
        let _ = c.step(Some(&last), None, epoch + k * MS);
    }
    let now = epoch + 2000 * MS;
    let future = state(5000, epoch, 4.999, &s);
    let old = state(10, epoch, 0.009, &s);
    for (what, from, reason) in [("never received", &future, Reject::FutureStart), ("1.99 s old", &old, Reject::Stale)]
    {
        let h = horizon(1, from, epoch + 7 * S, MS, &goal);
        assert!(c.screen(&h, now), "{what}: nothing to screen out without a clock");
        let before = c.ctl.counters.rejected(reason);
        let out = c.step(Some(&last), Some(&h), now);
        assert!(out.took_horizon, "{what}");
        assert_eq!(c.ctl.counters.rejected(reason), before + 1, "{what}");
        assert_eq!(out.cmd.mode & mode::TRACKING, 0, "{what}: not executed");
    }
}
