//! # horizon-planner — receding-horizon planning
//!
//! The planner turns the newest measured state and the newest obstacle
//! estimates into a [`Plan`]: the solution of the optimal control problem of
//! DESIGN §2 over the prediction horizon, starting from that state.
//!
//! * **Problem shape is fixed** for a run (method, nodes, horizon length,
//!   obstacle count), so the transcription and the solver — with its symbolic
//!   KKT analysis — are built once and re-used by every replan
//!   ([`horizon_ocp::Transcription::update`]). If an obstacle comes into reach
//!   of a link that had no clearance rows, the transcription is rebuilt (counted)
//!   — by default with rows for every link, so at most once per run ([`AllLinks`]).
//! * **Prediction**: obstacles move at constant velocity over the horizon
//!   ([`ObstacleEstimate::predict`]).
//! * **Warm start**: the previous solution, primal and dual, shifted in time by
//!   the time elapsed since it was planned.
//! * **Goal**: the experiment's goal enters as soft running and terminal terms
//!   ([`horizon_ocp::GoalPenalty`]); the horizon is shorter than the motion.
//! * **Preemption**: [`RecedingHorizon::plan`] takes a cancellation flag that
//!   the solver checks every iteration; the caller raises it when new obstacle
//!   data differs from what the solve started with by more than
//!   [`PlannerSettings::preempt_distance`] ([`is_stale`]).
//! * **Escape**: when an obstacle is already inside a link's ellipse at the
//!   start state the problem is infeasible as posed; the planner then solves
//!   in the solver's elastic mode and marks the plan as an escape plan
//!   (least-violating motion) rather than giving up.
//! * **Elastic retry**: when the problem as posed fails from a clear start
//!   (infeasible, out of iterations or out of time) — e.g. the arm is carried
//!   into a passage by its speed, the torque limits leave no motion that
//!   keeps the clearance margin against the newest prediction, and the solver
//!   either proves it or spends the budget in restoration — the planner
//!   solves the same problem once more in elastic mode, from the same start,
//!   in the share of the budget kept for it ([`PlannerSettings::retry_share`]).
//!   A retry that violates nothing is an ordinary solved plan; otherwise it
//!   is published as a least-violating plan with status `SolvedElastic`
//!   ([`Plan::retried`], [`Plan::violation`]), never as solved: statuses
//!   stay honest.
//! * **Which least-violating plans run**: every `SolvedElastic` plan (escape
//!   or retry) is checked along its dense trajectory against the predicted
//!   obstacles' own radii, without the safety margin
//!   ([`Plan::clear_of_obstacles`], the `CLEAR_OF_OBSTACLES` horizon flag).
//!   The controller executes such a plan only if it is clear — it then cuts
//!   into the margin, never into an obstacle; braking in the path of a
//!   moving obstacle would be worse — and brakes otherwise.
//!
//! * **Feedback gains** ([`TvLqr`], module `gains`): time-varying LQR gains
//!   along a plan (linearised exact dynamics, sub-step discretisation,
//!   backward Riccati), computed after the solve for the controller's
//!   `planned-gains` law; allocation-free after setup.
//!
//! This crate does no I/O: the planner service wraps it with iceoryx2 ports,
//! and the tests drive it on simulated time.

mod gains;
mod plan;
mod prediction;
mod receding;

pub use gains::{GainsError, TvLqr};
pub use plan::{Plan, PlanOutcome, PlanStats};
pub use prediction::{is_stale, ObstacleEstimate};
pub use receding::{AllLinks, PlannerError, PlannerSettings, RecedingHorizon};
