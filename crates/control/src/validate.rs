//! Validation of an offered horizon, and the [`Reject`] reasons.
//!
//! A horizon is executed only if its joint count is the arm's, it does not
//! lie about its time (its header's publish stamp is at most
//! [`FUTURE_TOLERANCE_NS`](crate::FUTURE_TOLERANCE_NS) ahead of now, and its `t0_ns` at most the default
//! validity, i.e. a control horizon, ahead of now), it has 2 to
//! `MAX_NODES` nodes with strictly increasing times, all its data is finite,
//! its solver status is a success (a least-violating `SOLVED_ELASTIC` plan
//! counts as one only with `CLEAR_OF_OBSTACLES`, and only with
//! [`ControllerConfig::run_relaxed_plans`](crate::ControllerConfig::run_relaxed_plans):
//! it cuts into the planner's safety margin, never into an obstacle), it is
//! not stale (now is before its validity — `valid_until_ns`, or `t0_ns` + the
//! default validity, i.e. the control horizon, when the planner leaves it 0 —
//! and before its last node), and it was not planned from a state too far
//! from the measured one (the plan evaluated now differs from the measured
//! state by more than a threshold in q or q̇: the arm is not where the plan
//! thinks it is, e.g. because it was braking while the planner solved).
//!
//! A `valid_until_ns` far in the future needs no check of its own: the
//! validity never runs past the plan's last node ([`Horizon::end_ns`]).

use horizon_arm::Joints;
use horizon_messages::{status, Horizon, MAX_JOINTS, MAX_NODES};

use crate::{interpolate, Controller};

/// Why a horizon was not executed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reject {
    /// Its joint count is not the arm's.
    WrongJoints,
    /// Fewer than 2 or more than `MAX_NODES` nodes, or times not strictly increasing.
    BadNodes,
    /// A NaN or infinity in its times, states or torques.
    NonFinite,
    /// Solver status is not a success (nor a least-violating plan clear of
    /// the obstacles themselves: `status::is_executable`).
    Status,
    /// Now is past its validity (or past its last node).
    Stale,
    /// Planned from a state too far from the measured one.
    FarState,
    /// Its header's publish stamp is more than [`FUTURE_TOLERANCE_NS`](crate::FUTURE_TOLERANCE_NS) after
    /// now: a stamp that hides the message's age.
    FutureStamp,
    /// Its `t0_ns` is more than the default validity (a control horizon)
    /// after now: a plan for a time that has not come, which would be held at
    /// its first node until then.
    FutureStart,
}

impl Reject {
    /// Number of reasons.
    pub const COUNT: usize = 8;
    /// Every reason, in the order of their `as usize` indices.
    pub const ALL: [Reject; Reject::COUNT] = [
        Reject::WrongJoints,
        Reject::BadNodes,
        Reject::NonFinite,
        Reject::Status,
        Reject::Stale,
        Reject::FarState,
        Reject::FutureStamp,
        Reject::FutureStart,
    ];
    /// The reason's name in the service's summary (`wrong_joints`, …).
    pub fn name(&self) -> &'static str {
        match self {
            Reject::WrongJoints => "wrong_joints",
            Reject::BadNodes => "bad_nodes",
            Reject::NonFinite => "non_finite",
            Reject::Status => "status",
            Reject::Stale => "stale",
            Reject::FarState => "far_state",
            Reject::FutureStamp => "future_stamp",
            Reject::FutureStart => "future_start",
        }
    }
}

impl Controller {
    pub(crate) fn expiry_ns(&self, h: &Horizon) -> u64 {
        let valid =
            if h.valid_until_ns != 0 { h.valid_until_ns } else { h.t0_ns.saturating_add(self.cfg.default_validity_ns) };
        valid.min(h.end_ns())
    }

    /// Checks a horizon against the measured state (q, q̇) at `now_ns`:
    /// [`Controller::integrity`], then its status, its age and the state it
    /// was planned from.
    pub fn validate(&self, h: &Horizon, q: &Joints, qd: &Joints, now_ns: u64) -> Result<(), Reject> {
        self.integrity(h, now_ns)?;
        let n = self.arm.n();
        let executable = if self.cfg.run_relaxed_plans {
            status::is_executable(h.status, h.flags)
        } else {
            status::is_success(h.status)
        };
        if !executable {
            return Err(Reject::Status);
        }
        if now_ns >= self.expiry_ns(h) {
            return Err(Reject::Stale);
        }
        let s = (now_ns as f64 - h.t0_ns as f64) * 1e-9;
        let mut cursor = 0;
        let r = interpolate(h, n, s, &mut cursor);
        for i in 0..n {
            if (r.q[i] - q[i]).abs() > self.cfg.max_q_error || (r.qd[i] - qd[i]).abs() > self.cfg.max_qd_error {
                return Err(Reject::FarState);
            }
        }
        Ok(())
    }

    /// The checks of a horizon that need no state, the ones a lie fails:
    /// its joint count, its stamps (published or starting in the future),
    /// its node count and times, and finite values. O(nodes · n)
    /// comparisons; the service screens every received horizon with it.
    pub fn integrity(&self, h: &Horizon, now_ns: u64) -> Result<(), Reject> {
        let n = self.arm.n();
        if h.n as usize != n {
            return Err(Reject::WrongJoints);
        }
        // The stamps before the data: a horizon from the future is refused
        // whatever it holds (a future t0 would otherwise pass as not stale).
        if horizon_messages::from_the_future(h.header.publish_ns, now_ns) {
            return Err(Reject::FutureStamp);
        }
        if h.t0_ns > now_ns.saturating_add(self.cfg.default_validity_ns) {
            return Err(Reject::FutureStart);
        }
        let m = h.nodes as usize;
        if !(2..=MAX_NODES).contains(&m) {
            return Err(Reject::BadNodes);
        }
        let finite_rows =
            |a: &[[f64; MAX_JOINTS]; MAX_NODES]| a[..m].iter().all(|r| r[..n].iter().all(|x| x.is_finite()));
        if !h.t[..m].iter().all(|x| x.is_finite())
            || !finite_rows(&h.q)
            || !finite_rows(&h.qd)
            || !finite_rows(&h.tau)
            || !h.q0[..n].iter().chain(h.qd0[..n].iter()).all(|x| x.is_finite())
        {
            return Err(Reject::NonFinite);
        }
        if h.flags & horizon_messages::horizon_flags::HAS_GAINS != 0
            && !h.gains[..m].iter().all(|g| g[..2 * n * n].iter().all(|x| x.is_finite()))
        {
            return Err(Reject::NonFinite);
        }
        if h.t[..m].windows(2).any(|w| w[1].partial_cmp(&w[0]) != Some(core::cmp::Ordering::Greater)) {
            return Err(Reject::BadNodes);
        }
        Ok(())
    }
}
