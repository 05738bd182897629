//! [`GoalStatus`]: the planner's report on a [`Goal`](crate::Goal), by goal
//! id, with its [`goal_state`] code.

use iceoryx2::prelude::*;

use crate::Header;

/// What became of a goal ([`GoalStatus::state`]). Zero means "nothing", so a
/// zeroed message reports no goal.
pub mod goal_state {
    /// No state (a zeroed message).
    pub const NONE: u32 = 0;
    /// The goal passed the planner's checks and is its task now.
    pub const ACCEPTED: u32 = 1;
    /// The arm reached the goal: every joint within 0.02 rad of it and
    /// within 0.05 rad/s of its velocity (the criterion of `horizon run`'s
    /// `goal_reached`, `horizon_scenario::reach`).
    pub const REACHED: u32 = 2;
    /// Refused: the arm cannot get there by the deadline (a joint's distance
    /// exceeds what its velocity limit covers in the time left, or the
    /// deadline has passed already).
    pub const REFUSED_UNREACHABLE: u32 = 3;
    /// Refused: the target configuration is in collision with an obstacle
    /// where it comes to rest.
    pub const REFUSED_COLLISION: u32 = 4;
    /// Refused: the wrong joint count, a non-finite value, or a target
    /// outside the arm's joint (or velocity) limits.
    pub const REFUSED_INVALID: u32 = 5;
    /// A newer goal was accepted before this one was reached.
    pub const SUPERSEDED: u32 = 6;
    /// The deadline passed with the goal unreached.
    pub const FAILED: u32 = 7;

    /// The state's name (`"accepted"`, `"refused_invalid"`, …; `"none"` for
    /// an unknown code).
    pub fn name(code: u32) -> &'static str {
        match code {
            ACCEPTED => "accepted",
            REACHED => "reached",
            REFUSED_UNREACHABLE => "refused_unreachable",
            REFUSED_COLLISION => "refused_collision",
            REFUSED_INVALID => "refused_invalid",
            SUPERSEDED => "superseded",
            FAILED => "failed",
            _ => "none",
        }
    }
    /// Whether the state is an outcome (nothing more will be reported for
    /// the goal): everything except [`NONE`] and [`ACCEPTED`].
    pub fn is_final(code: u32) -> bool {
        (REACHED..=FAILED).contains(&code)
    }
    /// Whether the state is a refusal.
    pub fn is_refusal(code: u32) -> bool {
        matches!(code, REFUSED_UNREACHABLE | REFUSED_COLLISION | REFUSED_INVALID)
    }
}

/// The planner's report on one goal.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("horizon::GoalStatus")]
pub struct GoalStatus {
    /// Sequence number and stamps; the origin is the goal's publish stamp.
    pub header: Header,
    /// The [`Goal::goal_id`](crate::Goal::goal_id) reported on.
    pub goal_id: u64,
    /// [`goal_state`] code.
    pub state: u32,
    /// Explicit padding (always 0), so the layout has no implicit hole.
    pub _pad: u32,
    /// Run time (s since the run's epoch) of the report.
    pub t: f64,
    /// Seconds from the goal's publication to this report (for
    /// [`goal_state::REACHED`]: the time to reach it).
    pub elapsed_s: f64,
    /// The largest joint distance |q − q_goal| (rad) of the newest state at
    /// the report; NaN when the planner has no state (or the goal was
    /// refused for its joint count).
    pub distance: f64,
}
