//! [`JointState`]: the arm's state as the plant measured (or simulated) it,
//! published at 1 kHz to the controller and the planner.

use iceoryx2::prelude::*;

use crate::{Header, MAX_JOINTS};

/// The arm's measured (or simulated) joint state, published by the plant.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("horizon::JointState")]
pub struct JointState {
    /// Sequence number and stamps; a state is a source message (its origin
    /// is its own publish stamp).
    pub header: Header,
    /// Number of joints in use (entries past `n` are zero).
    pub n: u32,
    /// Explicit padding (always 0), so the layout has no implicit hole.
    pub _pad: u32,
    /// Run time (s since the run's epoch) at which this state was measured.
    /// Receivers judge a state's age by it as well as by its publish stamp
    /// (a state measured more than their timeout ago is stale however
    /// freshly it was published), so a plant must set it.
    pub t: f64,
    /// Sequence number of the torque command applied over the step that led
    /// here (0: none / zero torque because the command was stale).
    pub applied_torque_seq: u64,
    /// Joint angles (rad).
    pub q: [f64; MAX_JOINTS],
    /// Joint velocities (rad/s).
    pub qd: [f64; MAX_JOINTS],
    /// The torque actually applied over that step (after saturation, N m).
    pub tau: [f64; MAX_JOINTS],
}
