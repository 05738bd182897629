//! Stopping along the last plan's path when it runs out of validity.
//!
//! A horizon is valid for its control horizon (e.g. 0.3 s) but plans a
//! longer prediction (e.g. 0.6 s), and the planner guaranteed clearance
//! along all of it. Braking in place (q̈ = −k_b q̇, [`brake`](crate::brake))
//! goes straight along the tangent in joint space, and where the brake
//! saturates, along the nearest feasible acceleration, which is neither the
//! plan's path nor its tangent: on a six-link arm under gravity a saturated
//! brake swept the arm off the planned path into a static obstacle it had
//! been passing. Here the controller instead keeps to the expired plan's
//! *path* and slows down along it: a time scaling s(t) with ṡ falling
//! linearly from 1 to 0 over `path_stop_s` (shortened to fit in the
//! remaining planned path), tracked with the computed-torque PD:
//!
//! q_r = q(s), q̇_r = q'(s) ṡ, q̈_r = q''(s) ṡ² + q'(s) s̈, s̈ = −1/T.
//!
//! When ṡ reaches 0 (the arm at the plan's point s₀ + T/2, nearly at rest)
//! or the arm is more than `max_q_error` off the path, it hands over to
//! the brake-and-hold, which then holds where the arm came to rest.

use horizon_arm::Joints;
use horizon_messages::mode;

use crate::{interpolate, Controller};

/// The time scaling of a stop along the active plan's path.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct PathStop {
    /// A stop is under way.
    pub on: bool,
    /// Plan time (s after the plan's `t0_ns`) at which the stop began.
    pub s0: f64,
    /// Monotonic ns at which the stop began.
    pub start_ns: u64,
    /// The stop's duration T (s): ṡ = 1 − t/T.
    pub duration: f64,
}

/// Shortest remaining planned path (s of plan time) worth stopping along;
/// with less, the plain brake.
const MIN_REMAINING_S: f64 = 0.02;

/// Of the remaining planned path, the share the stop may use (it uses T/2
/// of plan time, so T ≤ 2 × this share × remaining).
const PATH_SHARE: f64 = 0.95;

impl Controller {
    /// Begins a stop along the active plan from `now_ns`, if stops along the
    /// path are on and enough of the planned path is left.
    pub(crate) fn begin_path_stop(&mut self, now_ns: u64) {
        self.stop = PathStop::default();
        if self.cfg.path_stop_s <= 0.0 {
            return;
        }
        let nodes = self.active.nodes as usize;
        if nodes < 2 {
            return;
        }
        let s0 = (now_ns as f64 - self.active.t0_ns as f64) * 1e-9;
        let remaining = self.active.t[nodes - 1] - s0;
        if remaining.is_nan() || remaining < MIN_REMAINING_S {
            return;
        }
        let duration = self.cfg.path_stop_s.min(2.0 * PATH_SHARE * remaining);
        self.stop = PathStop { on: true, s0, start_ns: now_ns, duration };
    }

    /// One tick of the stop along the path, or `None` when it is over (or
    /// the arm has left the path) and the brake-and-hold takes over.
    pub(crate) fn path_stop(&mut self, q: &Joints, qd: &Joints, now_ns: u64) -> Option<(Joints, u32)> {
        if !self.stop.on {
            return None;
        }
        let n = self.arm.n();
        let big_t = self.stop.duration;
        let t = (now_ns.saturating_sub(self.stop.start_ns) as f64 * 1e-9).min(big_t);
        let sd = 1.0 - t / big_t;
        let sdd = -1.0 / big_t;
        let s = self.stop.s0 + t - t * t / (2.0 * big_t);
        let r = interpolate(&self.active, n, s, &mut self.cursor);
        let off_path = (0..n).any(|i| (r.q[i] - q[i]).abs() > self.cfg.max_q_error);
        if sd <= 0.0 || off_path {
            self.stop.on = false;
            if off_path {
                self.counters.path_stops_abandoned += 1;
            }
            return None;
        }
        let mut a = Joints::zeros();
        for i in 0..n {
            let qd_ref = r.qd[i] * sd;
            let qdd_ref = r.qdd[i] * sd * sd + r.qd[i] * sdd;
            a[i] = qdd_ref + self.cfg.kp * (r.q[i] - q[i]) + self.cfg.kd * (qd_ref - qd[i]);
        }
        let m = self.arm.mass_matrix(q);
        let b = self.arm.bias(q, qd);
        let (tau, limited) = self.feasible_torque(&m, &b, &a);
        self.counters.braking_ticks += 1;
        self.counters.path_stop_ticks += 1;
        Some((tau, if limited { mode::BRAKING | mode::SATURATED } else { mode::BRAKING }))
    }
}
