//! The checks of a received joint state, the [`StateReject`] reasons, and
//! the tolerance on stamps from the future shared with the horizon's checks
//! ([`validate`](crate::validate)).
//!
//! A state is used only if it is for this arm (its joint count), its time,
//! q and q̇ are finite (the first n of them: the rest is padding), it was not
//! published in the future (beyond [`FUTURE_TOLERANCE_NS`]) and it is not
//! older than the state timeout, neither by its publish stamp nor by the
//! run time it was measured at ([`lags`]: a plant that wakes from a stall
//! publishes, freshly, the state of the moment it froze; tracking the
//! present plan from it drives the arm as hard as the limits allow).
//! Anything else is a message that lies, or an old one:
//! [`ControlLoop`](crate::ControlLoop) treats it as no fresh state.

use horizon_messages::JointState;

/// The tolerance for stamps from the future (`horizon_messages::FUTURE_TOLERANCE_NS`).
pub use horizon_messages::FUTURE_TOLERANCE_NS;

/// Why a received joint state was not used.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StateReject {
    /// Its joint count is not the arm's.
    WrongJoints,
    /// A NaN or infinity in its q or q̇.
    NonFinite,
    /// Published more than [`FUTURE_TOLERANCE_NS`] after now.
    FutureStamp,
    /// Published longer than the state timeout before now.
    Stale,
}

impl StateReject {
    /// Number of reasons.
    pub const COUNT: usize = 4;
    /// Every reason, in the order of their `as usize` indices.
    pub const ALL: [StateReject; StateReject::COUNT] =
        [StateReject::WrongJoints, StateReject::NonFinite, StateReject::FutureStamp, StateReject::Stale];
    /// The reason's name in the service's summary (`wrong_joints`, …).
    pub fn name(&self) -> &'static str {
        match self {
            StateReject::WrongJoints => "wrong_joints",
            StateReject::NonFinite => "non_finite",
            StateReject::FutureStamp => "future_stamp",
            StateReject::Stale => "stale",
        }
    }
}

/// Checks a received state for an arm of `n` joints at `now_ns`: a state
/// older than `timeout_ns` is [`StateReject::Stale`]. The integrity checks
/// come first, so a state that lies is never reported as merely old. O(n)
/// comparisons, nothing else.
#[inline]
pub fn check_state(s: &JointState, n: usize, timeout_ns: u64, now_ns: u64) -> Result<(), StateReject> {
    // Before any indexing by n: a state for more joints than the message holds is refused here too.
    if s.n as usize != n {
        return Err(StateReject::WrongJoints);
    }
    if !s.t.is_finite() || !s.q[..n].iter().chain(s.qd[..n].iter()).all(|x| x.is_finite()) {
        return Err(StateReject::NonFinite);
    }
    let published = s.header.publish_ns;
    if horizon_messages::from_the_future(published, now_ns) {
        return Err(StateReject::FutureStamp);
    }
    if now_ns.saturating_sub(published) > timeout_ns {
        return Err(StateReject::Stale);
    }
    Ok(())
}

/// Whether a state measured at run time `s.t` (seconds since `epoch_ns`)
/// is more than `timeout_ns` behind `now_ns`, however fresh its publish
/// stamp. Before the epoch nothing lags (the start-up state is run time 0).
/// One multiplication and two comparisons.
#[inline]
pub fn lags(s: &JointState, epoch_ns: u64, timeout_ns: u64, now_ns: u64) -> bool {
    let run_now_s = now_ns.saturating_sub(epoch_ns) as f64 * 1e-9;
    // A NaN time lags too (it never compares as within the timeout).
    let within = (run_now_s - s.t).partial_cmp(&(timeout_ns as f64 * 1e-9));
    !matches!(within, Some(core::cmp::Ordering::Less | core::cmp::Ordering::Equal))
}
