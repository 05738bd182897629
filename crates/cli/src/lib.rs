//! horizon-cli: the `horizon` program's commands.
//!
//! `src/main.rs` only parses the command line (clap) and dispatches to one
//! module per command under [`commands`]; each command returns the process
//! exit status.
#![warn(missing_docs)]

pub mod commands;
pub mod deployment;
pub mod graph;
pub mod instance;
pub mod limits;
pub mod record;

/// Exit statuses shared by all commands.
pub mod exit {
    /// Everything went well.
    pub const OK: u8 = 0;
    /// The files loaded, but a problem is impossible (failed pre-check) or a
    /// command's task failed.
    pub const FAILED: u8 = 1;
    /// A file could not be read or is invalid (or the command line is wrong:
    /// clap also exits with 2).
    pub const BAD_INPUT: u8 = 2;
}
