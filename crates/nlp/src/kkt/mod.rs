//! Sparse KKT system: assembly, factorisation with inertia detection, solve.
//!
//! The matrix is the *reduced* primal-dual system of dimension `n + m`
//!
//! ```text
//!   K = [ W + Σx + δw I        Jᵀ        ]
//!       [      J         −(D + δc I)     ]
//! ```
//!
//! where the constraint slacks (and, in elastic / restoration mode, the
//! elastic variables) have been eliminated into the diagonal `D`.
//! Only the upper triangle is stored, in compressed sparse column form, in
//! the *original* variable order. The pattern always contains the full
//! diagonal, so structurally zero diagonals never break the factorisation.
//! The pattern, the scatter maps from the problem's Hessian/Jacobian triplets
//! into the value array, the AMD ordering, the symbolic factorisation, the
//! numeric factor storage and all scratch memory are created once in
//! [`Kkt::new`]; [`Kkt::factorize`] and [`Kkt::solve`] never allocate.
//!
//! | file | content |
//! |---|---|
//! | `pattern.rs` | the upper-triangle pattern, scatter maps, fill-reducing ordering |
//! | `assembly.rs` | triplet masks, the assembly plan, scatter of the values |
//! | `ldlt.rs` | the [`LdltBackend`] trait and the [`Backend`] enum (static dispatch) |
//! | `up_looking.rs` | our simplicial up-looking LDLᵀ ([`UpLookingLdl`]), bitwise faer's simplicial factor |
//! | `faer_ldl.rs` | faer's (supernodal) LDLᵀ ([`FaerLdl`]) for dense factors |
//! | `refinement.rs` | solves with iterative refinement |
//! | this file | [`Kkt`]: setup, perturbation δw/δc, inertia from the pivots |

mod assembly;
mod faer_ldl;
mod ldlt;
mod pattern;
mod refinement;
mod up_looking;

#[cfg(test)]
mod tests;

use faer::sparse::SymbolicSparseColMatRef;

use crate::SetupError;
use faer_ldl::FaerLdl;
use ldlt::{Backend, LdltBackend, UpperCsc};
use pattern::Pattern;
use up_looking::UpLookingLdl;

/// Outcome of a numeric factorisation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Inertia {
    /// `n` positive and `m` negative pivots, none (numerically) zero.
    Correct,
    /// Wrong number of positive/negative pivots.
    Wrong,
    /// A zero, tiny or non-finite pivot was met (singular matrix).
    Singular,
}

/// The reduced KKT matrix of one problem shape: its pattern and values,
/// the perturbations of the current factorisation, the LDLᵀ backend with
/// the factor, and the scratch of the refined solves.
pub(crate) struct Kkt {
    n: usize,
    m: usize,
    dim: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    /// Values of the matrix that was last factorised (with perturbations).
    values: Vec<f64>,
    /// Position of diagonal entry `k` in `values`.
    diag: Vec<usize>,
    /// Scatter map: Hessian triplet `k` → position in `values`.
    hess_map: Vec<usize>,
    /// Scatter map: Jacobian triplet `k` → position in `values`.
    jac_map: Vec<usize>,
    /// Masks: false when the triplet touches a fixed variable / free row.
    hess_keep: Vec<bool>,
    jac_keep: Vec<bool>,
    /// Assembly plan for a matrix with Hessian (see [`Kkt::plan_assembly`]):
    /// the kept Hessian / Jacobian triplets as (triplet, slot << 1 | first),
    /// first meaning the first contribution to the slot in assembly order;
    /// whether `diag_x[j]` is the first contribution to its slot; the slots
    /// no kept contribution reaches.
    hess_plan: Vec<(usize, usize)>,
    jac_plan: Vec<(usize, usize)>,
    diag_x_first: Vec<bool>,
    orphans: Vec<usize>,
    /// Scratch of `plan_assembly` (one flag per slot).
    covered: Vec<bool>,
    /// Diagonal values before the δw/δc perturbations.
    base_diag: Vec<f64>,
    /// Variables whose column is eliminated before any of its neighbours
    /// (an empty row of L in the up-looking factorisation): their pivot is their
    /// own diagonal value, whatever the other values are.
    leaf_vars: Vec<usize>,
    /// Perturbations in the current factorisation.
    delta_w: f64,
    delta_c: f64,
    /// Part of `delta_c` that iterative refinement removes again.
    static_c: f64,
    /// The LDLᵀ backend chosen at setup.
    backend: Backend,
    /// Values of the factor (the backend's layout).
    l_values: Vec<f64>,
    res: Vec<f64>,
    corr: Vec<f64>,
    rhs0: Vec<f64>,
    /// Number of numeric factorisations done so far.
    pub factorizations: usize,
    /// Number of (refined) solves done so far.
    pub solves: usize,
    /// A factorisation of the current values exists.
    factored: bool,
}

impl Kkt {
    /// Builds pattern, scatter maps, ordering and symbolic factorisation.
    /// `ordering` (KKT indices: variables `0..n`, then rows `n..n + m`; new
    /// index i is old `ordering[i]`) replaces the AMD ordering.
    pub fn new(
        n: usize,
        m: usize,
        hess: &[(usize, usize)],
        jac: &[(usize, usize)],
        ordering: Option<&[usize]>,
    ) -> Result<Self, SetupError> {
        let dim = n + m;
        let pattern = Pattern::new(n, m, hess, jac)?;
        let (fwd, inv) = pattern.ordering(ordering)?;
        let Pattern { col_ptr, row_idx, diag, hess_map, jac_map } = pattern;
        let nnz = row_idx.len();
        // Our own simplicial analysis, unless the factor is dense enough
        // for faer's supernodal one (faer's rule).
        let up_looking = UpLookingLdl::new(dim, &col_ptr, &row_idx, fwd.clone(), &inv).filter(|f| !f.supernodal_pays());
        let backend = match up_looking {
            Some(f) => Backend::UpLooking(f),
            None => {
                let sym = SymbolicSparseColMatRef::new_checked(dim, dim, &col_ptr, None, &row_idx);
                Backend::Faer(FaerLdl::new(sym, &fwd, &inv)?)
            }
        };
        let l_values = vec![0.0; backend.factor_len()];
        let leaf_vars = match &backend {
            Backend::UpLooking(f) => f.leaf_vars(n),
            Backend::Faer(_) => Vec::new(),
        };
        let mut kkt = Self {
            n,
            m,
            dim,
            values: vec![0.0; nnz],
            col_ptr,
            row_idx,
            diag,
            hess_keep: vec![true; hess.len()],
            jac_keep: vec![true; jac.len()],
            // Full capacity: `plan_assembly` (run in `solve` via
            // `set_masks`) never allocates.
            hess_plan: Vec::with_capacity(hess.len()),
            jac_plan: Vec::with_capacity(jac.len()),
            diag_x_first: vec![false; n],
            orphans: Vec::with_capacity(nnz),
            covered: vec![false; nnz],
            hess_map,
            jac_map,
            base_diag: vec![0.0; dim],
            leaf_vars,
            delta_w: 0.0,
            delta_c: 0.0,
            static_c: 0.0,
            backend,
            l_values,
            res: vec![0.0; dim],
            corr: vec![0.0; dim],
            rhs0: vec![0.0; dim],
            factorizations: 0,
            solves: 0,
            factored: false,
        };
        kkt.plan_assembly();
        Ok(kkt)
    }

    /// Number of stored entries of the upper triangle.
    pub fn nnz(&self) -> usize {
        self.values.len()
    }

    /// Number of entries in the L factor.
    pub fn factor_nnz(&self) -> usize {
        self.l_values.len()
    }

    /// The fill-reducing permutation in use (new index i is old `[i]`), or
    /// `None` for the identity.
    pub fn ordering(&self) -> Option<&[usize]> {
        self.backend.ordering()
    }

    /// Whether a factorisation with δw = 0 would certainly stop at a zero
    /// pivot: some variable eliminated before all of its neighbours has a
    /// zero diagonal in the assembled matrix (no Hessian term, no bound
    /// term), and the up-looking factorisation stops there (`Singular`)
    /// whatever the other values. IPOPT's inertia correction tries δw = 0
    /// first (its pivoting solvers do not stop there); predicting the
    /// outcome skips an attempt whose result is known, with bitwise the
    /// same iterates.
    pub fn zero_shift_fails(&self) -> bool {
        self.leaf_vars.iter().any(|&j| self.base_diag[j] == 0.0)
    }

    /// Factorises `K + diag(δw I, −δc I)`; `static_c <= delta_c` is the part of
    /// `δc` that iterative refinement treats as an error to be removed.
    pub fn factorize(&mut self, delta_w: f64, delta_c: f64, static_c: f64) -> Inertia {
        for j in 0..self.n {
            self.values[self.diag[j]] = self.base_diag[j] + delta_w;
        }
        for i in 0..self.m {
            let d = self.diag[self.n + i];
            self.values[d] = self.base_diag[self.n + i] - delta_c;
        }
        self.delta_w = delta_w;
        self.delta_c = delta_c;
        self.static_c = static_c.min(delta_c);
        self.factorizations += 1;
        let a = UpperCsc { dim: self.dim, col_ptr: &self.col_ptr, row_idx: &self.row_idx, values: &self.values };
        if !self.backend.factorize(a, &mut self.l_values) {
            self.factored = false;
            return Inertia::Singular;
        }
        self.finish_factorize()
    }

    fn finish_factorize(&mut self) -> Inertia {
        self.factored = true;
        let (pos, neg, zero) = self.pivot_signs();
        if zero > 0 {
            self.factored = false;
            Inertia::Singular
        } else if pos == self.n && neg == self.m {
            Inertia::Correct
        } else {
            Inertia::Wrong
        }
    }

    /// Counts positive, negative and (numerically) zero pivots of D.
    fn pivot_signs(&self) -> (usize, usize, usize) {
        let (mut pos, mut neg, mut zero) = (0usize, 0usize, 0usize);
        let mut count = |d: f64| {
            if !d.is_finite() || d.abs() < 1e-300 {
                zero += 1;
            } else if d > 0.0 {
                pos += 1;
            } else {
                neg += 1;
            }
        };
        self.backend.pivots(&self.l_values, &mut count);
        (pos, neg, zero)
    }
}
