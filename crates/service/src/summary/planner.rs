//! The planner's summary.

use horizon_rt::{LatencySummary, RtReport};
use serde::{Deserialize, Serialize};

use super::f64_or_nan;
use crate::runtime::Exit;

/// The size of the planner's NLP.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct NlpSize {
    /// Variables.
    pub variables: u64,
    /// Constraints.
    pub constraints: u64,
}

/// The objective values of the windows the planner solved (what each solve
/// minimised; not comparable with the executed effort). The figures are
/// null when no window was planned.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WindowObjective {
    /// The objective's name.
    pub objective: String,
    /// Windows planned with a finite objective.
    pub plans: u64,
    /// Their mean.
    pub mean: Option<f64>,
    /// The smallest.
    pub min: Option<f64>,
    /// The largest.
    pub max: Option<f64>,
    /// The last window's.
    pub last: Option<f64>,
}

/// The goals the planner received (`plan/goal`) by outcome; a restarted
/// planner counts from zero (the history replays the newest goal to it).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct GoalCounts {
    /// New goals received (not counting copies of one seen already).
    pub received: u64,
    /// Accepted as the task.
    pub accepted: u64,
    /// Refused (invalid, in collision or unreachable).
    pub refused: u64,
    /// Reached.
    pub reached: u64,
    /// Superseded by a newer goal before being reached.
    pub superseded: u64,
    /// Deadline passed unreached.
    pub failed: u64,
}

/// The hops into the planner (publish → receive, µs).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlannerHops {
    /// Joint state → planner.
    pub state_to_planner: LatencySummary,
    /// Obstacle set → the planner's watcher.
    pub obstacles_to_planner: LatencySummary,
}

/// What `horizon-planner` reports at the end of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlannerSummary {
    /// `planner`.
    pub service: String,
    /// The run id.
    pub run_id: String,
    /// How the run ended.
    pub exit: Exit,
    /// The NLP's size.
    pub nlp: NlpSize,
    /// Replans started.
    pub replans: u64,
    /// Replans that produced a plan.
    pub planned: u64,
    /// Horizons published.
    pub published: u64,
    /// Solves cancelled by fresher obstacle data.
    pub preemptions: u64,
    /// Replans without a plan.
    pub failed: u64,
    /// Escape plans.
    pub escapes: u64,
    /// Elastic retries.
    pub retries: u64,
    /// Least-violating (elastic) plans.
    pub relaxed: u64,
    /// Solves started cold.
    pub cold_starts: u64,
    /// Solves warm-started in the primal only.
    pub primal_warm_starts: u64,
    /// Transcription rebuilds.
    pub rebuilds: u64,
    /// Whole-task guides solved.
    pub guides: u64,
    /// Guides that failed.
    pub guide_failed: u64,
    /// Guides requested again.
    pub reguides: u64,
    /// Horizons that could not be sent.
    pub send_failures: u64,
    /// Publishes withheld while silenced (`--fault silence:…`, SIGUSR1).
    #[serde(default)]
    pub silenced_publishes: u64,
    /// Obstacle sets the watcher received.
    pub obstacle_sets_received: u64,
    /// Joint states refused as lies, by reason (`horizon_receding::inputs`).
    #[serde(default)]
    pub rejected_states: std::collections::BTreeMap<String, u64>,
    /// Obstacle sets refused as lies, by reason.
    #[serde(default)]
    pub rejected_obstacle_sets: std::collections::BTreeMap<String, u64>,
    /// Replan slots skipped: the newest obstacle data was older than
    /// `horizon_receding::inputs::WORLD_TIMEOUT_NS`.
    #[serde(default)]
    pub stale_world_skips: u64,
    /// Replan slots skipped: the newest valid joint state was older than
    /// `horizon_receding::inputs::STATE_TIMEOUT_NS`.
    #[serde(default)]
    pub stale_state_skips: u64,
    /// Run time of this process's first published horizon (s; negative:
    /// before the epoch). For a restarted planner, how long it took to plan
    /// again.
    #[serde(default)]
    pub first_published_s: Option<f64>,
    /// Replans per second of the run.
    #[serde(deserialize_with = "f64_or_nan")]
    pub replan_rate_hz: f64,
    /// Wall time of each replan (µs).
    pub solve_us: LatencySummary,
    /// The windows' own objective values.
    pub window_objective: WindowObjective,
    /// Whether plans carried LQR feedback gains.
    pub gains: bool,
    /// Wall time of each gain computation (µs).
    pub gains_us: LatencySummary,
    /// Plans whose gains failed (sent without).
    pub gains_failed: u64,
    /// The hops into the planner.
    pub hops: PlannerHops,
    /// Goals from `plan/goal`, by outcome.
    #[serde(default)]
    pub goals: GoalCounts,
    /// What the OS granted the planning thread.
    pub rt: RtReport,
}
