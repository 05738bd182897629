//! # horizon-service — what horizon's services share
//!
//! The four services (`horizon-plant`, `horizon-obstacles`,
//! `horizon-planner`, `horizon-controller`) and the coming supervisor are
//! thin mains over this crate: each parses its options (the [`CommonArgs`]
//! flattened into its own), calls [`setup()`], opens its [`Ports`], builds its
//! [`Task`] and hands it to the [`Runtime`], which drives it on a
//! [`Schedule`] and writes the outputs every service writes, the same way.
//! The summaries they print are typed ([`summary`]) and read back by
//! `horizon run`. Each also publishes its live status about once a second
//! ([`telemetry`], read by `horizon status` with [`telemetry::read`]).
#![warn(missing_docs)]

pub mod args;
pub mod epoch_file;
pub mod output;
pub mod ports;
pub mod runtime;
pub mod setup;
pub mod summary;
pub mod telemetry;

pub use args::{
    check_core, check_priority, choices, real, show_number, whole, Choice, CommonArgs, Schedule, MAX_CORE,
    MAX_DURATION_S, MAX_EPOCH_AHEAD_NS, MAX_SPIN_US,
};
pub use epoch_file::{read_epoch_file, write_epoch_file, MAX_EPOCH_FILE_BYTES};
pub use output::{emit_summary, summary_line, write_histograms};
pub use ports::{Factory, Ports};
pub use runtime::{End, Exit, Pacing, Runtime, Step, Task};
pub use setup::{begin, fail, setup, Setup};
pub use telemetry::StatusWindow;
