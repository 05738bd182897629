//! # horizon-receding — receding-horizon planning
//!
//! The planner turns the newest measured state and the newest obstacle
//! estimates into a [`Plan`]: the solution of the optimal control problem of
//! DESIGN §2 over the prediction horizon, starting from that state.
//! [`RecedingHorizon`] builds the transcription and the solver once for a
//! run's fixed problem shape and re-uses them for every replan, warm-started
//! from the previous plan; obstacles are predicted at constant velocity
//! ([`ObstacleEstimate`]); each window minimises the experiment's
//! [`WindowObjective`] (by default effort beyond gravity plus a cost-to-go,
//! aimed along a whole-task guide, [`GuideRequest`]); a solve is preempted
//! when newer obstacle data makes it stale ([`is_stale`]); a start inside an
//! obstacle, or a solve that fails as posed, is solved (again) in elastic
//! mode, and a least-violating plan is marked for execution only if it is
//! clear of the obstacles themselves ([`Plan::clear_of_obstacles`]).
//! [`TvLqr`] computes time-varying feedback gains along a plan for the
//! controller. The design is told in full on [`RecedingHorizon`].
//!
//! Modules: `receding` (the planner, [`RecedingHorizon`], [`PlannerSettings`]),
//! `plan` (what a replan produces, [`Plan`], [`PlanOutcome`], [`PlanStats`],
//! and the [`Horizon`](horizon_messages::Horizon) it writes), `prediction`
//! ([`ObstacleEstimate`]), `gains` ([`TvLqr`]), [`goals`] (goals from
//! outside: the checks before one becomes the task, [`RecedingHorizon::set_goal`]'s
//! caller-side book of which goal is pursued, reached, superseded or failed).
//!
//! This crate does no I/O: the planner service wraps it with iceoryx2 ports,
//! and the tests drive it on simulated time.

#![warn(missing_docs)]

mod gains;
pub mod goals;
pub mod inputs;
mod plan;
mod prediction;
mod receding;

pub use gains::{GainsError, TvLqr};
pub use horizon_scenario::WindowObjective;
pub use plan::{status_code, Plan, PlanOutcome, PlanStats};
pub use prediction::{is_stale, ObstacleEstimate};
pub use receding::{AllLinks, GuideRequest, GuideSolution, PlannerError, PlannerSettings, RecedingHorizon};
