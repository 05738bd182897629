//! What a replan produces.

use horizon_arm::{ArmState, Joints};
use horizon_nlp::Status;

/// A solved horizon: node times and states, ready to publish.
#[derive(Clone, Debug)]
pub struct Plan {
    /// Absolute (run) time of the plan's first node.
    pub t0: f64,
    /// Node times relative to `t0`.
    pub t: Vec<f64>,
    pub q: Vec<Joints>,
    pub qd: Vec<Joints>,
    pub tau: Vec<Joints>,
    /// The measured state it was planned from.
    pub from: ArmState,
    pub status: Status,
    /// Solved in elastic mode to escape an obstacle inside an ellipse.
    pub escape: bool,
    pub objective: f64,
    pub iterations: usize,
    /// Wall time of the solve (s).
    pub solve_time: f64,
}

/// The result of one call to [`crate::RecedingHorizon::plan`].
#[derive(Clone, Debug)]
pub enum PlanOutcome {
    /// A usable plan (solved, or an escape plan).
    Planned(Plan),
    /// The cancellation flag was raised: the caller restarts with fresh data.
    Preempted { iterations: usize },
    /// The solver did not succeed; nothing should be published.
    Failed { status: Status, iterations: usize },
}

/// Counters over a planner's life.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PlanStats {
    pub replans: u64,
    pub planned: u64,
    pub escapes: u64,
    pub preempted: u64,
    pub failed: u64,
    /// Solves started from the straight-line guess.
    pub cold_starts: u64,
    /// Solves started from the previous plan's shifted primal point after a
    /// rebuild (new rows, so no multipliers to carry over).
    pub primal_warm_starts: u64,
    /// Transcription + solver rebuilds (passive-link set or shape changed).
    pub rebuilds: u64,
}
