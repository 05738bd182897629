//! The LDLᵀ backend interface: what the KKT system needs from a numeric
//! factorisation with a fixed symbolic analysis, and the enum that
//! dispatches to the backend chosen at setup (static dispatch, no
//! allocation).

use super::faer_ldl::FaerLdl;
use super::up_looking::UpLookingLdl;

/// The assembled matrix a backend factorises: the upper triangle of a
/// symmetric `dim × dim` matrix in compressed sparse columns.
#[derive(Clone, Copy)]
pub(crate) struct UpperCsc<'a> {
    pub dim: usize,
    pub col_ptr: &'a [usize],
    pub row_idx: &'a [usize],
    pub values: &'a [f64],
}

/// A sparse LDLᵀ factorisation without pivoting whose symbolic analysis
/// (ordering, pattern of L, scratch) was done at setup. The numeric factor
/// lives in a caller-owned value array of length [`factor_len`](Self::factor_len).
pub(crate) trait LdltBackend {
    /// Number of values of the factor.
    fn factor_len(&self) -> usize;
    /// The fill-reducing permutation (new index i is old `[i]`), or `None`
    /// for the identity.
    fn ordering(&self) -> Option<&[usize]>;
    /// Numeric factorisation of `a` into `l`; false on a zero or non-finite
    /// pivot or a non-finite value.
    fn factorize(&mut self, a: UpperCsc<'_>, l: &mut [f64]) -> bool;
    /// Solves `A v = rhs` in place with the factor in `l`.
    fn solve(&mut self, l: &[f64], rhs: &mut [f64]);
    /// Calls `f` with every pivot of D, in elimination order.
    fn pivots(&self, l: &[f64], f: impl FnMut(f64));
}

/// The backend chosen at setup: our own up-looking simplicial LDLᵀ, or
/// faer's (supernodal) one when the factor is dense (faer's rule).
pub(crate) enum Backend {
    /// Our up-looking simplicial factorisation ([`UpLookingLdl`]).
    UpLooking(UpLookingLdl),
    /// faer's factorisation ([`FaerLdl`]).
    Faer(FaerLdl),
}

impl LdltBackend for Backend {
    #[inline]
    fn factor_len(&self) -> usize {
        match self {
            Backend::UpLooking(b) => b.factor_len(),
            Backend::Faer(b) => b.factor_len(),
        }
    }

    #[inline]
    fn ordering(&self) -> Option<&[usize]> {
        match self {
            Backend::UpLooking(b) => b.ordering(),
            Backend::Faer(b) => b.ordering(),
        }
    }

    #[inline]
    fn factorize(&mut self, a: UpperCsc<'_>, l: &mut [f64]) -> bool {
        match self {
            Backend::UpLooking(b) => b.factorize(a, l),
            Backend::Faer(b) => b.factorize(a, l),
        }
    }

    #[inline]
    fn solve(&mut self, l: &[f64], rhs: &mut [f64]) {
        match self {
            Backend::UpLooking(b) => b.solve(l, rhs),
            Backend::Faer(b) => b.solve(l, rhs),
        }
    }

    #[inline]
    fn pivots(&self, l: &[f64], f: impl FnMut(f64)) {
        match self {
            Backend::UpLooking(b) => b.pivots(l, f),
            Backend::Faer(b) => b.pivots(l, f),
        }
    }
}
