//! The bounds of the problem and the classes of its rows and variables.

use super::Solver;

/// The problem's bounds, as given and in the internal form, and the
/// classification of variables and rows derived from them (in `start.rs`
/// on every solve).
pub(crate) struct Bounds {
    /// Variable bounds as given by the problem (problem units).
    pub ux_lo: Vec<f64>,
    pub ux_hi: Vec<f64>,
    /// Constraint bounds as given by the problem (problem units).
    pub ug_lo: Vec<f64>,
    pub ug_hi: Vec<f64>,
    /// Internal variable bounds (relaxed by `bound_relax_factor`).
    pub xl: Vec<f64>,
    pub xu: Vec<f64>,
    /// Internal slack bounds (relaxed, scaled by the constraint scales).
    pub gl: Vec<f64>,
    pub gu: Vec<f64>,
    /// Finite lower / upper bound on a variable.
    pub has_xl: Vec<bool>,
    pub has_xu: Vec<bool>,
    /// Variables with `x_lo == x_hi`, removed from the step computation.
    pub fixed: Vec<bool>,
    /// Finite lower / upper bound on a constraint row.
    pub has_gl: Vec<bool>,
    pub has_gu: Vec<bool>,
    /// Equality rows (slack fixed at the bound).
    pub row_eq: Vec<bool>,
    /// Rows with no finite bound (ignored, λ = 0).
    pub row_free: Vec<bool>,
    /// Rows with elastic variables in elastic mode.
    pub row_elastic: Vec<bool>,
}

impl Bounds {
    /// Zeroed storage for `n` variables and `m` rows.
    pub fn new(n: usize, m: usize) -> Self {
        let vn = || vec![0.0; n];
        let vm = || vec![0.0; m];
        Self {
            ux_lo: vn(),
            ux_hi: vn(),
            ug_lo: vm(),
            ug_hi: vm(),
            xl: vn(),
            xu: vn(),
            gl: vm(),
            gu: vm(),
            has_xl: vec![false; n],
            has_xu: vec![false; n],
            fixed: vec![false; n],
            has_gl: vec![false; m],
            has_gu: vec![false; m],
            row_eq: vec![false; m],
            row_free: vec![false; m],
            row_elastic: vec![false; m],
        }
    }
}

impl Solver {
    /// Inequality row with a slack variable.
    #[inline]
    pub(crate) fn is_ineq(&self, i: usize) -> bool {
        !self.bounds.row_eq[i] && !self.bounds.row_free[i]
    }

    /// Row carrying elastic variables in the current phase.
    #[inline]
    pub(crate) fn has_pn(&self, i: usize) -> bool {
        self.has_pn_in(i, self.restoration.active)
    }

    #[inline]
    pub(crate) fn has_pn_in(&self, i: usize, resto: bool) -> bool {
        !self.bounds.row_free[i] && (resto || self.bounds.row_elastic[i])
    }
}
