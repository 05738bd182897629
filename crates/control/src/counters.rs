//! The controller's counters: ticks by mode, horizons offered, accepted and
//! rejected (by [`Reject`] reason), for the service's summary.

use crate::Reject;

/// The controller's counters.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counters {
    /// Control ticks computed (with or without a fresh state).
    pub ticks: u64,
    /// Horizons offered ([`Controller::offer`](crate::Controller::offer)).
    pub offered: u64,
    /// Offered horizons that became the active plan.
    pub accepted: u64,
    /// Of the accepted: least-violating plans clear of the obstacles
    /// (`SOLVED_ELASTIC` with `CLEAR_OF_OBSTACLES`).
    pub accepted_relaxed: u64,
    /// Rejections by [`Reject`] reason (index = `Reject as usize`).
    pub rejected: [u64; Reject::COUNT],
    /// Active plans that ran out of validity while being tracked.
    pub expired: u64,
    /// Ticks that tracked an active plan.
    pub tracking_ticks: u64,
    /// Tracking ticks that applied the horizon's feedback gains.
    pub gains_ticks: u64,
    /// Ticks without a valid plan while the arm was still moving (braking).
    pub braking_ticks: u64,
    /// Of the braking ticks: those slowing down along the expired plan's path.
    pub path_stop_ticks: u64,
    /// Stops along the path given up for the brake in place (the arm was
    /// more than `max_q_error` off the path).
    pub path_stops_abandoned: u64,
    /// Ticks without a valid plan with the arm at rest (holding).
    pub holding_ticks: u64,
    /// Ticks without a usable measured state (gravity compensation or zero torque).
    pub no_state_ticks: u64,
    /// Ticks whose torque met a limit (saturated by the law, the brake or the final clip).
    pub saturated_ticks: u64,
}

impl Counters {
    /// Horizons rejected for reason `r`.
    pub fn rejected(&self, r: Reject) -> u64 {
        self.rejected[r as usize]
    }
    /// Horizons rejected for any reason.
    pub fn rejected_total(&self) -> u64 {
        self.rejected.iter().sum()
    }
}
