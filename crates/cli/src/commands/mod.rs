//! One module per `horizon` subcommand.
pub mod check;
