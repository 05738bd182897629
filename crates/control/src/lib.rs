//! # horizon-control — track the newest valid horizon, or brake
//!
//! The pure control law of horizon's 1 kHz controller, separated from all I/O
//! so that it can be tested on simulated time (the service in
//! `services/controller` feeds it from iceoryx2 and publishes its output).
//!
//! Each tick:
//!
//! 0. the service's loop ([`ControlLoop`]) checks the newest joint state
//!    ([`state`]: joint count, finite q and q̇, no publish stamp more than
//!    [`FUTURE_TOLERANCE_NS`] ahead, not older than the timeout); a state
//!    that fails is counted by [`StateReject`] reason and the tick runs as
//!    without a state (gravity compensation at the last sound position, the
//!    horizon kept for a later tick);
//! 1. a newly received [`Horizon`](horizon_messages::Horizon) is offered with
//!    [`Controller::offer`]: it is validated ([`validate`]) and either copied
//!    into the controller's own preallocated slot, becoming the active plan,
//!    or rejected with a counted [`Reject`] reason. A rejected horizon never
//!    replaces the active one;
//! 2. [`Controller::tick`] computes the torque. With an active plan, the plan
//!    is interpolated at the current time ([`reference`](mod@reference): cubic Hermite on q,
//!    linear on τ) and tracked by the configured [`Law`] ([`law`]:
//!    computed-torque PD in joint space or in the workspace, or the planner's
//!    feedback gains);
//! 3. with no valid plan (none yet, the active one expired, or every new one
//!    rejected) the controller brakes to rest and then holds ([`brake`]);
//!    when the active plan ran out of validity, it first slows down along
//!    the plan's remaining (collision-checked) path ([`path_stop`]);
//!    beyond the torque limits both tracking and braking apply the nearest
//!    feasible acceleration ([`feasible`]);
//! 4. whatever happens, the output is saturated to the arm's torque limits
//!    ([`horizon_arm::Arm::saturate`]), and non-finite values become 0.
//!
//! Nothing here allocates, locks or does I/O after [`Controller::new`]
//! (proven by `tests/no_alloc.rs` with a counting global allocator).
//! [`plan`] builds hand-made horizons for tests and tools.
#![warn(missing_docs)]

pub mod brake;
pub mod config;
pub mod controller;
pub mod counters;
pub mod events;
pub mod feasible;
pub mod law;
pub mod path_stop;
pub mod plan;
pub mod reference;
pub mod state;
mod tick;
pub mod time_base;
pub mod validate;

pub use config::{ControllerConfig, Law};
pub use controller::{Controller, Output};
pub use counters::Counters;
pub use events::EventTimes;
pub use reference::{interpolate, RefPoint};
pub use state::{check_state, lags, StateReject, FUTURE_TOLERANCE_NS};
pub use tick::{ControlLoop, ControlStep};
pub use time_base::TimeBase;
pub use validate::Reject;
