//! The sparse pattern of the KKT matrix and its fill-reducing ordering:
//! the upper triangle in compressed sparse columns (with the full
//! diagonal), the scatter maps from the problem's triplets into it, and the
//! caller's or faer's AMD ordering.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::amd;
use faer::sparse::SymbolicSparseColMatRef;

use crate::SetupError;

/// The upper-triangle pattern of the KKT matrix in the original variable
/// order and the scatter maps of the problem's triplets into it.
pub(super) struct Pattern {
    pub col_ptr: Vec<usize>,
    pub row_idx: Vec<usize>,
    /// Position of diagonal entry `k`.
    pub diag: Vec<usize>,
    /// Hessian / Jacobian triplet `k` → position in the value array.
    pub hess_map: Vec<usize>,
    pub jac_map: Vec<usize>,
}

impl Pattern {
    /// The pattern of the `n + m` KKT matrix for the Hessian (lower
    /// triangle) and Jacobian triplets; an index out of range is a
    /// `SetupError::Structure`.
    pub fn new(n: usize, m: usize, hess: &[(usize, usize)], jac: &[(usize, usize)]) -> Result<Self, SetupError> {
        let dim = n + m;
        // Upper-triangle entries (row, col) with row <= col, bucketed by
        // column (counting sort: a comparison sort of all entries was a
        // visible part of every refinement round's setup), then sorted and
        // deduplicated within each column: the same pattern as sorting by
        // (col, row) and deduplicating.
        for &(r, c) in hess {
            if r >= n || c >= n {
                return Err(SetupError::Structure(format!("Hessian entry ({r}, {c}) out of range for {n} variables")));
            }
        }
        for &(r, c) in jac {
            if r >= m || c >= n {
                return Err(SetupError::Structure(format!("Jacobian entry ({r}, {c}) out of range ({m} x {n})")));
            }
        }
        let mut start = vec![0usize; dim + 1];
        for &(r, c) in hess {
            start[r.max(c) + 1] += 1;
        }
        for &(r, _) in jac {
            start[n + r + 1] += 1;
        }
        for k in 0..dim {
            start[k + 1] += 1; // the diagonal
        }
        for k in 0..dim {
            start[k + 1] += start[k];
        }
        let mut bucket = vec![0usize; start[dim]];
        let mut next = start.clone();
        let mut put = |r: usize, c: usize| {
            bucket[next[c]] = r;
            next[c] += 1;
        };
        for &(r, c) in hess {
            put(r.min(c), r.max(c));
        }
        for &(r, c) in jac {
            put(c, n + r);
        }
        for k in 0..dim {
            put(k, k);
        }
        let mut col_ptr = vec![0usize; dim + 1];
        let mut row_idx = Vec::with_capacity(bucket.len());
        for c in 0..dim {
            let rows = &mut bucket[start[c]..start[c + 1]];
            rows.sort_unstable();
            let mut last = usize::MAX;
            for &r in rows.iter() {
                if r != last {
                    row_idx.push(r);
                    last = r;
                }
            }
            col_ptr[c + 1] = row_idx.len();
        }
        let find = |r: usize, c: usize| -> usize {
            let slice = &row_idx[col_ptr[c]..col_ptr[c + 1]];
            col_ptr[c] + slice.binary_search(&r).expect("entry in pattern")
        };
        let hess_map: Vec<usize> = hess.iter().map(|&(r, c)| find(r.min(c), r.max(c))).collect();
        let jac_map: Vec<usize> = jac.iter().map(|&(r, c)| find(c, n + r)).collect();
        let diag: Vec<usize> = (0..dim).map(|k| find(k, k)).collect();
        Ok(Pattern { col_ptr, row_idx, diag, hess_map, jac_map })
    }

    /// The fill-reducing ordering `(fwd, inv)` (new index i is old
    /// `fwd[i]`): the caller's `ordering` if given (it must be a
    /// permutation of `0..dim`), or faer's AMD.
    pub fn ordering(&self, ordering: Option<&[usize]>) -> Result<(Vec<usize>, Vec<usize>), SetupError> {
        let dim = self.col_ptr.len() - 1;
        let nnz = self.row_idx.len();
        let sym = SymbolicSparseColMatRef::new_checked(dim, dim, &self.col_ptr, None, &self.row_idx);
        // The fill-reducing ordering: the caller's, or faer's AMD (with the
        // parameters faer's symbolic factorisation would pass it).
        Ok(match ordering {
            Some(fwd) => {
                let inv = inverse_permutation(fwd, dim).ok_or_else(|| {
                    SetupError::Structure(format!(
                        "the KKT ordering is not a permutation of 0..{dim} (length {})",
                        fwd.len()
                    ))
                })?;
                (fwd.to_vec(), inv)
            }
            None => {
                let (mut fwd, mut inv) = (vec![0usize; dim], vec![0usize; dim]);
                let mut mem = MemBuffer::try_new(amd::order_maybe_unsorted_scratch::<usize>(dim, nnz))
                    .map_err(|_| SetupError::Factorization("out of memory for the ordering".into()))?;
                amd::order_maybe_unsorted(&mut fwd, &mut inv, sym, amd::Control::default(), MemStack::new(&mut mem))
                    .map_err(|e| SetupError::Factorization(format!("{e:?}")))?;
                (fwd, inv)
            }
        })
    }
}

/// The inverse of `fwd` if it is a permutation of `0..dim`.
pub(super) fn inverse_permutation(fwd: &[usize], dim: usize) -> Option<Vec<usize>> {
    if fwd.len() != dim {
        return None;
    }
    let mut inv = vec![usize::MAX; dim];
    for (i, &o) in fwd.iter().enumerate() {
        if o >= dim || inv[o] != usize::MAX {
            return None;
        }
        inv[o] = i;
    }
    Some(inv)
}
