//! faer's sparse LDLᵀ (its own symbolic analysis, supernodal for dense
//! factors), used when the factor is dense enough for its blocked kernels.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, supernodal, CholeskySymbolicParams, LdltRef, SymbolicCholesky, SymbolicCholeskyRaw,
    SymmetricOrdering,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};

use super::ldlt::{LdltBackend, UpperCsc};
use crate::SetupError;

/// faer's symbolic factorisation (supernodal, for dense factors) and its scratch.
pub(crate) struct FaerLdl {
    pub(super) symbolic: SymbolicCholesky<usize>,
    buf: MemBuffer,
}

impl FaerLdl {
    pub(super) fn new(a: SymbolicSparseColMatRef<'_, usize>, fwd: &[usize], inv: &[usize]) -> Result<Self, SetupError> {
        let symbolic = factorize_symbolic_cholesky(
            a,
            Side::Upper,
            SymmetricOrdering::Custom(PermRef::new_checked(fwd, inv, fwd.len())),
            CholeskySymbolicParams::default(),
        )
        .map_err(|e| SetupError::Factorization(format!("{e:?}")))?;
        let req = StackReq::any_of(&[
            symbolic.factorize_numeric_ldlt_scratch::<f64>(Par::Seq, Default::default()),
            symbolic.solve_in_place_scratch::<f64>(1, Par::Seq),
        ]);
        let buf = MemBuffer::try_new(req).map_err(|_| SetupError::Factorization("out of memory for scratch".into()))?;
        Ok(FaerLdl { symbolic, buf })
    }
}

impl LdltBackend for FaerLdl {
    fn factor_len(&self) -> usize {
        self.symbolic.len_val()
    }

    fn ordering(&self) -> Option<&[usize]> {
        self.symbolic.perm().map(|p| p.arrays().0)
    }

    fn factorize(&mut self, a: UpperCsc<'_>, l: &mut [f64]) -> bool {
        if a.values.iter().any(|v| !v.is_finite()) {
            return false;
        }
        let mat = SparseColMatRef::new(
            SymbolicSparseColMatRef::new_checked(a.dim, a.dim, a.col_ptr, None, a.row_idx),
            a.values,
        );
        let stack = MemStack::new(&mut self.buf);
        let res = self.symbolic.factorize_numeric_ldlt(
            l,
            mat,
            Side::Upper,
            LdltRegularization::default(),
            Par::Seq,
            stack,
            Default::default(),
        );
        res.is_ok()
    }

    fn solve(&mut self, l: &[f64], rhs: &mut [f64]) {
        let dim = rhs.len();
        let ldlt = LdltRef::<usize, f64>::new(&self.symbolic, l);
        let stack = MemStack::new(&mut self.buf);
        ldlt.solve_in_place_with_conj(Conj::No, MatMut::from_column_major_slice_mut(rhs, dim, 1), Par::Seq, stack);
    }

    fn pivots(&self, l: &[f64], mut f: impl FnMut(f64)) {
        match self.symbolic.raw() {
            SymbolicCholeskyRaw::Simplicial(s) => {
                let cp = s.col_ptr();
                for k in 0..self.symbolic.nrows() {
                    f(l[cp[k]]);
                }
            }
            SymbolicCholeskyRaw::Supernodal(s) => {
                let l = supernodal::SupernodalLdltRef::new(s, l);
                for sn in 0..s.n_supernodes() {
                    let v = l.supernode(sn).val();
                    for j in 0..v.ncols() {
                        f(v[(j, j)]);
                    }
                }
            }
        }
    }
}
