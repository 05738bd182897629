//! # horizon-ocp — the optimal control problem and its transcriptions
//!
//! [`Ocp`] is the continuous problem of DESIGN §2 ([`problem`]): tracking
//! and effort cost, arm dynamics, clearance to moving obstacles, the arm's
//! limits, a fixed start and final time. [`transcribe`] turns it into one
//! sparse [`horizon_nlp::NlpProblem`], a [`Transcription`], by one of four
//! [`methods`] (trapezoidal, Hermite-Simpson, LGL, DMOC); [`solve_scenario`]
//! / [`solve_ocp`] add the straight-line [`guess`], the interior-point
//! solve, the [`clearance`] refinement loop and the [`Report`] ([`solve`],
//! [`report`]).
//!
//! The modules depend one way, each only on those listed before it:
//! [`problem`], [`layout`] and the derivative kernels; the shared row
//! assembly; the [`methods`]; the [`clearance`] rows, plan and dense check;
//! the [`transcription`]; then [`guess`], [`report`] and [`solve`].

#![warn(missing_docs)]

mod error;
pub(crate) mod kernels;
pub mod layout;
pub mod problem;

pub(crate) mod assembly;
pub mod methods;

pub mod clearance;
pub mod transcription;

pub mod guess;
pub mod report;
pub mod solve;

#[cfg(test)]
mod tests;

pub use clearance::{CheckPlan, ClearanceMode, ClearanceOptions};
pub use error::OcpError;
pub use horizon_scenario::Method;
pub use layout::{Combo, Layout, PointVars};
pub use methods::{dmoc, lgl, min_nodes};
pub use problem::{Effort, GoalPenalty, Ocp, TerminalQuadratic};
pub use report::{Replay, Report, Sample};
pub use solve::{plan_ocp, plan_scenario, solve_ocp, solve_scenario, SolveOptions, SolvedOcp};
pub use transcription::{transcribe, transcribe_with, TranscribeOptions, Transcription};
