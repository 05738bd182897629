//! horizon-nlp: the sparse NLP solver.
//!
//! (Full documentation below is filled in at the end of development.)

mod elastic;
mod eval;
mod filter;
mod init;
mod iterate;
mod kkt;
mod linesearch;
pub mod problem;
mod restoration;
pub mod settings;
pub mod solution;
mod solver;
pub mod status;

pub use problem::NlpProblem;
pub use settings::Settings;
pub use solution::{Evaluations, Info, Solution, Start, Timings};
pub use solver::Solver;
pub use status::Status;

/// Errors of [`Solver::new`].
#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    /// Inconsistent sparsity structure (index out of range, Hessian entry
    /// outside the lower triangle, no variables).
    #[error("invalid problem structure: {0}")]
    Structure(String),
    /// The symbolic factorisation failed (out of memory or index overflow).
    #[error("KKT symbolic factorization failed: {0}")]
    Factorization(String),
}
