//! # horizon-sim — the closed loop on simulated time, and random experiments
//!
//! * [`closed_loop`]: the real parts — `horizon_receding::RecedingHorizon`,
//!   `horizon_control::Controller`, the RK4 plant of `horizon_arm` — run
//!   as the services run them (plans written into `horizon_messages::Horizon`
//!   and offered to the controller, gains when the law is `planned-gains`),
//!   but on a simulated 1 kHz clock: a replan every 10 ms from the state at
//!   that time, delivered a fixed 2 ms later, the planner's whole-task guide
//!   delivered a fixed 100 ms after it is asked for (the service solves it
//!   on a worker thread), and a solve budget no solve reaches. Nothing depends on wall time or machine load, so a run is a
//!   pure function of the scenario and the options and a failure reproduces.
//! * [`oneshot`]: the whole task solved as `horizon solve` does — the
//!   reference for effort, and the filter for tasks that are feasible at all.
//! * [`random`]: seeded random experiments (2–6 links, gravity on and off,
//!   a static or crossing obstacle), through the real scenario loader.
//! * [`suite`]: a case per seed ([`Case`]) and the summary ([`summary`]).
#![warn(missing_docs)]

mod closed_loop;
mod oneshot;
pub mod random;
pub mod suite;

pub use closed_loop::{closed_loop, SimOptions, SimOutcome, Step, STEP};
pub use oneshot::{oneshot, OneShot};
pub use suite::{run_suite, summary, Case, Row, Spread, Summary, SUITE_CASES, SUITE_MIN_KEPT};
