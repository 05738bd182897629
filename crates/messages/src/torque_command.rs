//! [`TorqueCommand`]: the controller's joint torques for the plant, with the
//! [`mode`] bits that say how they were computed.

use iceoryx2::prelude::*;

use crate::{Header, MAX_JOINTS};

/// Mode bits of a [`TorqueCommand`].
pub mod mode {
    /// Tracking a valid horizon.
    pub const TRACKING: u32 = 1;
    /// No valid horizon: braking to rest.
    pub const BRAKING: u32 = 2;
    /// No valid horizon, at rest: holding position.
    pub const HOLDING: u32 = 4;
    /// At least one joint torque was clipped to its limit.
    pub const SATURATED: u32 = 8;
    /// No fresh joint state: the command is gravity compensation only.
    pub const NO_STATE: u32 = 16;
    /// Workspace (tip) computed-torque law rather than joint space.
    pub const WORKSPACE: u32 = 32;
    /// The planner's feedback gains were applied (τ = τ_plan + K·e), not PD.
    pub const GAINS: u32 = 64;
}

/// The controller's torque output.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("horizon::TorqueCommand")]
pub struct TorqueCommand {
    /// Sequence number and stamps; the origin is that of the joint state the
    /// command was computed from.
    pub header: Header,
    /// Number of joints in use (entries of `tau` past `n` are zero).
    pub n: u32,
    /// [`mode`] bits.
    pub mode: u32,
    /// Seq of the [`JointState`](crate::JointState) this command was computed from.
    pub state_seq: u64,
    /// Seq of the [`Horizon`](crate::Horizon) being tracked (0: none).
    pub horizon_seq: u64,
    /// Seq of the newest [`Horizon`](crate::Horizon) the controller has seen (accepted or not).
    pub seen_horizon_seq: u64,
    /// Joint torques to apply until the next command (N m), within the arm's limits.
    pub tau: [f64; MAX_JOINTS],
}
