//! [`Goal`]: a task given to the planner from outside the experiment file
//! (`horizon run` publishes the file's goal as goal id 1, `horizon goal`
//! sends others), with its [`goal_flags`].

use iceoryx2::prelude::*;

use crate::{Header, MAX_JOINTS};

/// Flag bits of a [`Goal`].
pub mod goal_flags {
    /// [`Goal::qd`](crate::Goal::qd) is given; without it the goal is at rest.
    pub const HAS_QD: u32 = 1;
}

/// A goal for the planner: reach `q` (with velocity `qd` when
/// [`goal_flags::HAS_QD`] is set, at rest otherwise), by `deadline_ns` if it
/// is not 0. The newest goal (by `header.publish_ns`) is the planner's task;
/// a goal it takes supersedes the previous one.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("horizon::Goal")]
pub struct Goal {
    /// Sequence number and stamps; a goal is a source message.
    pub header: Header,
    /// The sender's id of this goal, > 0 (0: a zeroed message, no goal). The
    /// planner's [`GoalStatus`](crate::GoalStatus) messages carry it back.
    pub goal_id: u64,
    /// Number of joints the goal gives (must be the arm's).
    pub n: u32,
    /// [`goal_flags`] bits.
    pub flags: u32,
    /// `CLOCK_MONOTONIC` ns by which the goal must be reached (0: no
    /// deadline); past it, unreached, the goal has failed.
    pub deadline_ns: u64,
    /// Target joint angles (rad); entries past `n` are zero.
    pub q: [f64; MAX_JOINTS],
    /// Target joint velocities (rad/s) when [`goal_flags::HAS_QD`]; zero otherwise.
    pub qd: [f64; MAX_JOINTS],
}

impl Goal {
    /// Whether the goal gives a velocity ([`goal_flags::HAS_QD`]).
    pub fn has_qd(&self) -> bool {
        self.flags & goal_flags::HAS_QD != 0
    }
}
