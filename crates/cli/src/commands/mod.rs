//! One module per `horizon` subcommand.
pub mod check;
pub mod compare;
pub mod run;
mod run_plots;
pub mod solve;
