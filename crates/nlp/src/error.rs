//! Errors of the solver's setup.

/// Errors of [`Solver::new`](crate::Solver::new) and
/// [`Solver::with_ordering`](crate::Solver::with_ordering).
#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    /// Inconsistent sparsity structure (index out of range, Hessian entry
    /// outside the lower triangle, no variables, an ordering that is not a
    /// permutation).
    #[error("invalid problem structure: {0}")]
    Structure(String),
    /// The symbolic factorisation failed (out of memory or index overflow).
    #[error("KKT symbolic factorization failed: {0}")]
    Factorization(String),
}
