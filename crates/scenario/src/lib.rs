//! horizon-scenario: arm, scenario and experiment files.
pub mod task;
pub use task::*;
