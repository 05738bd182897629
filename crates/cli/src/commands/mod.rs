//! One module per `horizon` subcommand.
pub mod check;
pub mod compare;
pub mod deploy;
pub mod doctor;
pub mod goal;
pub mod messages;
pub mod record;
pub mod replay;
pub mod report;
pub mod run;
pub mod soak;
pub mod solve;
pub mod status;
pub mod up;
