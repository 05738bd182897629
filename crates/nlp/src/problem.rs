//! The problem side of the solver: what a transcription must provide.
//!
//! The form is IPOPT's, because every roboticist knows it:
//!
//! ```text
//!   minimise    f(x)
//!   subject to  g_lo <= g(x) <= g_hi        (equality where g_lo == g_hi)
//!               x_lo <= x    <= x_hi        (±f64::INFINITY: unbounded)
//! ```
//!
//! Sparsity structures are asked for once, at setup; values are written into
//! caller-owned slices in the same order on every call, so evaluation never
//! allocates.

/// A smooth nonlinear program with fixed sparsity.
pub trait NlpProblem {
    /// Number of decision variables.
    fn num_vars(&self) -> usize;
    /// Number of constraints (rows of g).
    fn num_cons(&self) -> usize;

    /// Variable and constraint bounds. Use `f64::INFINITY` / `f64::NEG_INFINITY`
    /// for a missing bound; `g_lo[i] == g_hi[i]` marks an equality.
    fn bounds(&self, x_lo: &mut [f64], x_hi: &mut [f64], g_lo: &mut [f64], g_hi: &mut [f64]);

    /// Structure of the constraint Jacobian ∂g/∂x as (row, col) pairs.
    /// Called once at setup. Duplicates are allowed and are summed.
    fn jacobian_structure(&self) -> Vec<(usize, usize)>;

    /// Structure of the Hessian of the Lagrangian, lower triangle only
    /// (row >= col), as (row, col) pairs. Called once at setup.
    /// Duplicates are allowed and are summed.
    fn hessian_structure(&self) -> Vec<(usize, usize)>;

    /// f(x).
    fn objective(&mut self, x: &[f64]) -> f64;
    /// ∇f(x), dense, length `num_vars`.
    fn gradient(&mut self, x: &[f64], grad: &mut [f64]);
    /// g(x), length `num_cons`.
    fn constraints(&mut self, x: &[f64], g: &mut [f64]);
    /// Values of ∂g/∂x in the order of `jacobian_structure`.
    fn jacobian_values(&mut self, x: &[f64], vals: &mut [f64]);
    /// Values of σ∇²f(x) + Σ λᵢ∇²gᵢ(x) in the order of `hessian_structure`.
    /// (A Gauss-Newton or other positive semidefinite approximation is
    /// acceptable if the problem documents it.)
    fn hessian_values(&mut self, x: &[f64], obj_factor: f64, lambda: &[f64], vals: &mut [f64]);
}
