//! # horizon-receding — receding-horizon planning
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
//! * **The window's objective** ([`PlannerSettings::objective`], the
//!   experiment's `[rhc] objective`; the one-shot problem of `horizon solve`
//!   stays the thesis's). The horizon (0.6 s) is shorter than the motion, so
//!   each window needs a stand-in for what lies beyond it. The thesis's
//!   choice, ½W_u‖τ‖² with soft goal terms (`soft-goal`), fails as soon as
//!   an arm has gravity: holding it up costs ‖g(q)‖² per second, more than
//!   the soft goal pays, so the arm stops short (0.37 rad on the default
//!   sweep in a vertical plane) or lets it swing. The default, `effort-to-go`:
//!   - **effort beyond gravity compensation**, ½W_u‖τ − g(q)‖² (exact in q,
//!     [`horizon_ocp::Effort::BeyondGravity`]): holding still costs
//!     nothing, so the window has no reason to sag or to fall;
//!   - **a cost-to-go at the window's end**: the least ½W_u∫‖τ − g‖² that
//!     brings the end state to the goal at rest by the deadline (97.5 % of
//!     the task's duration), for the arm linearised at the goal (M̄ q̈ =
//!     τ − g): ½(x − x*)ᵀP(x − x*) with P = W_u[[12/T³, 6/T²], [6/T², 4/T]]
//!     ⊗ M̄², the double integrator's inverse Gramian, T the time left after
//!     the window (at least [`PlannerSettings::settle`]). M̄ gets an inertia
//!     floor (10 % of its largest eigenvalue on the diagonal): otherwise a
//!     long arm's light outer links cost nothing to misplace and flail;
//!   - **a guide** ([`PlannerSettings::guide`]): the whole task solved as a
//!     one-shot problem from the arm to the goal at the deadline, against
//!     the obstacle estimates predicted at constant velocity. The windows'
//!     cost-to-go then charges the end state's deviation from the guide
//!     (T = `settle`), so they go around an obstacle the way the guide does
//!     instead of settling in front of it (a local minimum every 0.6 s
//!     window shares). Asked for at the first replan; again when the
//!     obstacle data moves 5 cm off what it was planned with, when one
//!     arrives more than 0.3 rad from the arm, and after a stall (at rest,
//!     away from the goal, past the deadline: the deadline then moves on,
//!     [`PlanStats::reguides`]). A guide is a route, not a promise: the
//!     windows keep every clearance constraint. It takes 20 ms to a second,
//!     so the planner service solves it on a worker thread
//!     ([`RecedingHorizon::take_guide_request`], [`GuideRequest::solve`],
//!     [`RecedingHorizon::set_guide`]), starting it `guide_lead` (0.1 s)
//!     ahead on the current plan, and the windows aim at the goal until it
//!     arrives; on simulated time it is solved inline or delivered after a
//!     simulated delay (`horizon_sim::SimOptions::guide_delay`);
//!   - **a hold term after the deadline**: ½·W_u·m²ω⁴‖q − q_g‖² on the
//!     running points past it (m: M̄'s largest eigenvalue, ω = 3 Hz), so the
//!     goal is held, not just approached.
//!
//!   Measured on 109 seeded random feasible experiments (2–6 links, gravity
//!   on and off, static and crossing obstacles; `crates/sim`'s suite, the
//!   guide delivered 0.1 s after it is asked for): 108 reach and hold their
//!   goal, none collides (the one that does not is in the suite's notes);
//!   time to goal ÷ task duration median 0.99, worst 1.05; executed effort ÷
//!   the one-shot optimum median 1.32. The thesis's window on the same 109
//!   (before this objective existed): 50, none of them with gravity.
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
pub use horizon_scenario::WindowObjective;
pub use plan::{status_code, Plan, PlanOutcome, PlanStats};
pub use prediction::{is_stale, ObstacleEstimate};
pub use receding::{AllLinks, GuideRequest, GuideSolution, PlannerError, PlannerSettings, RecedingHorizon};
