//! Our own simplicial LDLᵀ: an up-looking numeric factorisation with every
//! per-call analysis precomputed, bitwise equal to faer's simplicial one.

use super::ldlt::{LdltBackend, UpperCsc};

/// Everything faer's simplicial numeric LDLᵀ recomputes on every call
/// (the permuted matrix P A Pᵀ and, per row k, the elimination reach = the
/// pattern of row k of L), computed once from the symbolic factorisation.
/// The numeric factor is written in faer's layout (column k of L starts with
/// D_k, then the strictly lower rows in ascending order). The triangular
/// solves repeat faer's operations in faer's order (bitwise-equal result,
/// unit-tested) without its per-entry iterator and bounds-check cost.
pub(crate) struct UpLookingLdl {
    /// Upper triangle of P A Pᵀ by column: row index and source position in
    /// `Kkt`'s value array.
    pub(super) b_col_ptr: Vec<usize>,
    pub(super) b_row: Vec<usize>,
    pub(super) b_src: Vec<usize>,
    /// L pattern (copy of the symbolic one).
    pub(super) l_col_ptr: Vec<usize>,
    pub(super) l_row: Vec<usize>,
    /// Row patterns of L (strictly lower part), in faer's `ereach` order.
    pub(super) r_ptr: Vec<usize>,
    pub(super) r_col: Vec<usize>,
    /// Fill-reducing permutation: new index i is old `fwd[i]`.
    pub(super) fwd: Vec<usize>,
    /// Length of the source value array (`Kkt`'s value array) the `b_src` indices
    /// point into.
    pub(super) src_len: usize,
    /// Scratch: dense work vector and per-column fill pointers.
    pub(super) x: Vec<f64>,
    pub(super) cur: Vec<usize>,
    /// Scratch of the triangular solves.
    pub(super) work: Vec<f64>,
}

impl UpLookingLdl {
    /// The symbolic analysis for the ordering `fwd` (new index i is old
    /// `fwd[i]`, `inv` its inverse) of the upper-triangle pattern
    /// (`col_ptr`, `row_idx`): P A Pᵀ, its elimination tree, the row
    /// patterns of L in faer's `ereach` order and the column pattern of L,
    /// the same as faer's simplicial symbolic factorisation (unit-tested),
    /// which computed the permuted matrix and the reaches a second time.
    pub(super) fn new(
        dim: usize,
        col_ptr: &[usize],
        row_idx: &[usize],
        fwd: Vec<usize>,
        inv: &[usize],
    ) -> Option<Self> {
        let mut cnt = vec![0usize; dim + 1];
        let mut tmp = Vec::with_capacity(row_idx.len());
        for c in 0..dim {
            for p in col_ptr[c]..col_ptr[c + 1] {
                let r = row_idx[p];
                let (nr, nc) = (inv[r], inv[c]);
                let (i, k) = (nr.min(nc), nr.max(nc));
                tmp.push((k, i, p));
                cnt[k + 1] += 1;
            }
        }
        for k in 0..dim {
            cnt[k + 1] += cnt[k];
        }
        let b_col_ptr = cnt.clone();
        let mut b_row = vec![0usize; tmp.len()];
        let mut b_src = vec![0usize; tmp.len()];
        let mut next = cnt;
        for &(k, i, p) in &tmp {
            b_row[next[k]] = i;
            b_src[next[k]] = p;
            next[k] += 1;
        }
        // Elimination tree of P A Pᵀ (Liu's algorithm, path compression
        // through `ancestor`).
        let mut parent = vec![usize::MAX; dim];
        let mut ancestor = vec![usize::MAX; dim];
        for k in 0..dim {
            for p in b_col_ptr[k]..b_col_ptr[k + 1] {
                let mut i = b_row[p];
                while i != usize::MAX && i < k {
                    let up = ancestor[i];
                    ancestor[i] = k;
                    if up == usize::MAX {
                        parent[i] = k;
                    }
                    i = up;
                }
            }
        }
        // Row patterns in faer's `ereach` order (so the numeric factor is
        // bitwise identical to faer's): walk the elimination tree from every
        // entry of column k of P A Pᵀ up to k; later paths come first.
        let mut r_ptr = vec![0usize; dim + 1];
        let mut r_col = Vec::with_capacity(2 * row_idx.len());
        let mut visited = vec![usize::MAX; dim];
        let mut stack = vec![0usize; dim];
        let mut path = Vec::with_capacity(dim);
        for k in 0..dim {
            let mut top = dim;
            visited[k] = k;
            for p in b_col_ptr[k]..b_col_ptr[k + 1] {
                let mut i = b_row[p];
                if i >= k {
                    continue;
                }
                path.clear();
                while visited[i] != k {
                    path.push(i);
                    visited[i] = k;
                    i = parent[i];
                }
                stack[top - path.len()..top].copy_from_slice(&path);
                top -= path.len();
            }
            r_col.extend_from_slice(&stack[top..]);
            r_ptr[k + 1] = r_col.len();
        }
        // Column pattern of L: the diagonal, then the rows whose pattern
        // holds the column, ascending (faer's simplicial layout).
        let mut l_col_ptr = vec![1usize; dim + 1];
        l_col_ptr[0] = 0;
        for &j in &r_col {
            l_col_ptr[j + 1] += 1;
        }
        for k in 0..dim {
            l_col_ptr[k + 1] += l_col_ptr[k];
        }
        let mut l_row = vec![0usize; l_col_ptr[dim]];
        let mut fill: Vec<usize> = l_col_ptr[..dim].to_vec();
        for k in 0..dim {
            l_row[fill[k]] = k;
            fill[k] += 1;
            for &j in &r_col[r_ptr[k]..r_ptr[k + 1]] {
                l_row[fill[j]] = k;
                fill[j] += 1;
            }
        }
        let f = UpLookingLdl {
            b_col_ptr,
            b_row,
            b_src,
            l_col_ptr,
            l_row,
            r_ptr,
            r_col,
            fwd,
            src_len: row_idx.len(),
            x: vec![0.0; dim],
            cur: vec![0; dim],
            work: vec![0.0; dim],
        };
        // The numeric kernels below index without bounds checks; these are
        // the invariants that make that sound (met by construction; checked
        // once, as the kernels' soundness rests on them).
        if f.valid(dim) {
            Some(f)
        } else {
            None
        }
    }

    /// faer's rule for a supernodal factorisation (flops per entry of L
    /// above 40, `SupernodalThreshold::AUTO`): dense enough that its blocked
    /// kernels beat this column-by-column one.
    pub(super) fn supernodal_pays(&self) -> bool {
        let (mut flops, mut nnz) = (0.0f64, 0.0f64);
        for w in self.l_col_ptr.windows(2) {
            let c = (w[1] - w[0]) as f64;
            flops += c + c * (c + 1.0) / 2.0;
            nnz += c;
        }
        flops / nnz.max(1.0) > 40.0
    }

    /// Every index the unchecked kernels use is in range.
    fn valid(&self, dim: usize) -> bool {
        let monotone = |ptr: &[usize], len: usize| {
            ptr.len() == dim + 1 && ptr[0] == 0 && ptr[dim] == len && ptr.windows(2).all(|w| w[0] <= w[1])
        };
        monotone(&self.b_col_ptr, self.b_row.len())
            && self.b_src.len() == self.b_row.len()
            && monotone(&self.r_ptr, self.r_col.len())
            && monotone(&self.l_col_ptr, self.l_row.len())
            // Column j of L starts with its diagonal.
            && (0..dim).all(|j| self.l_col_ptr[j] < self.l_col_ptr[j + 1] && self.l_row[self.l_col_ptr[j]] == j)
            && self.b_row.iter().all(|&r| r < dim)
            && self.b_src.iter().all(|&p| p < self.src_len)
            && self.r_col.iter().all(|&c| c < dim)
            && self.l_row.iter().all(|&r| r < dim)
            && self.fwd.len() == dim
            && self.fwd.iter().all(|&i| i < dim)
            && self.x.len() == dim
            && self.cur.len() == dim
            && self.work.len() == dim
    }

    /// Up-looking numeric LDLᵀ of P A Pᵀ into `l` (faer's simplicial layout);
    /// false on a zero or non-finite pivot (as faer's `ZeroPivot`).
    ///
    /// Indexing is unchecked: this is the innermost loop of every solver
    /// iteration and the bounds checks cost about a third of it. Soundness
    /// rests on `valid` (checked once in `new`) and the two length asserts.
    fn factorize_values(&mut self, values: &[f64], l: &mut [f64]) -> bool {
        let dim = self.cur.len();
        assert_eq!(values.len(), self.src_len);
        assert_eq!(l.len(), self.l_row.len());
        self.cur.copy_from_slice(&self.l_col_ptr[..dim]);
        let x = &mut self.x[..];
        let cur = &mut self.cur[..];
        let (bp, br, bs) = (&self.b_col_ptr[..], &self.b_row[..], &self.b_src[..]);
        let (lp, lr) = (&self.l_col_ptr[..], &self.l_row[..]);
        let (rp, rc) = (&self.r_ptr[..], &self.r_col[..]);
        // SAFETY: see `valid`: every pointer array is monotone and ends at
        // its index array's length, every row/column index is < dim, every
        // source position is < values.len(), and `l` has one value per
        // pattern entry; `cur[j]` stays inside column j of L because the
        // row pattern of k lists exactly the columns j with L[k, j] != 0.
        unsafe {
            for k in 0..dim {
                for p in *bp.get_unchecked(k)..*bp.get_unchecked(k + 1) {
                    *x.get_unchecked_mut(*br.get_unchecked(p)) += *values.get_unchecked(*bs.get_unchecked(p));
                }
                let mut d = *x.get_unchecked(k);
                *x.get_unchecked_mut(k) = 0.0;
                for t in *rp.get_unchecked(k)..*rp.get_unchecked(k + 1) {
                    let j = *rc.get_unchecked(t);
                    let js = *lp.get_unchecked(j);
                    let pos = *cur.get_unchecked(j) + 1;
                    *cur.get_unchecked_mut(j) = pos;
                    debug_assert!(pos < *lp.get_unchecked(j + 1));
                    debug_assert_eq!(*lr.get_unchecked(pos), k);
                    let xj = *x.get_unchecked(j);
                    *x.get_unchecked_mut(j) = 0.0;
                    // As faer: multiply by the reciprocal pivot (bitwise-equal factor).
                    let lkj = xj * l.get_unchecked(js).recip();
                    for q in js + 1..pos {
                        *x.get_unchecked_mut(*lr.get_unchecked(q)) -= *l.get_unchecked(q) * xj;
                    }
                    d -= lkj * xj;
                    *l.get_unchecked_mut(pos) = lkj;
                }
                if d == 0.0 || !d.is_finite() {
                    // Leave the work vector clean for the next call.
                    x.iter_mut().for_each(|v| *v = 0.0);
                    return false;
                }
                *l.get_unchecked_mut(*lp.get_unchecked(k)) = d;
            }
        }
        true
    }

    /// Solves A v = rhs in place with the factor in `l`: the same operations
    /// in the same order as faer's simplicial LDLᵀ solve (permute, unit lower
    /// solve, scaled transposed solve, permute back), so the result is
    /// bitwise equal, without its iterator and bounds-check overhead.
    fn solve_in_place(&mut self, l: &[f64], rhs: &mut [f64]) {
        let dim = self.cur.len();
        let work = &mut self.work[..];
        assert_eq!(l.len(), self.l_row.len());
        assert_eq!(rhs.len(), dim);
        assert_eq!(work.len(), dim);
        let (lp, lr, fwd) = (&self.l_col_ptr[..], &self.l_row[..], &self.fwd[..]);
        // SAFETY: see `valid` (fwd and l_row entries < dim, l_col_ptr
        // monotone ending at l.len()) and the asserts above.
        unsafe {
            for i in 0..dim {
                *work.get_unchecked_mut(i) = *rhs.get_unchecked(*fwd.get_unchecked(i));
            }
            for j in 0..dim {
                let xj = *work.get_unchecked(j);
                for q in *lp.get_unchecked(j) + 1..*lp.get_unchecked(j + 1) {
                    *work.get_unchecked_mut(*lr.get_unchecked(q)) -= *l.get_unchecked(q) * xj;
                }
            }
            for j in (0..dim).rev() {
                let js = *lp.get_unchecked(j);
                let mut acc = 0.0f64;
                for q in (js + 1..*lp.get_unchecked(j + 1)).rev() {
                    acc += *l.get_unchecked(q) * *work.get_unchecked(*lr.get_unchecked(q));
                }
                let d = l.get_unchecked(js).recip();
                *work.get_unchecked_mut(j) = *work.get_unchecked(j) * d - acc;
            }
            for i in 0..dim {
                *rhs.get_unchecked_mut(*fwd.get_unchecked(i)) = *work.get_unchecked(i);
            }
        }
    }

    /// Variables whose column is eliminated before any of its neighbours
    /// (an empty row of L): their pivot is their own diagonal value.
    pub(super) fn leaf_vars(&self, n: usize) -> Vec<usize> {
        let dim = self.fwd.len();
        (0..dim).filter(|&i| self.r_ptr[i] == self.r_ptr[i + 1] && self.fwd[i] < n).map(|i| self.fwd[i]).collect()
    }
}

impl LdltBackend for UpLookingLdl {
    fn factor_len(&self) -> usize {
        self.l_row.len()
    }

    fn ordering(&self) -> Option<&[usize]> {
        Some(&self.fwd)
    }

    /// No separate finiteness scan of the values here: the factorisation
    /// gathers every value of the matrix, and a non-finite one always
    /// reaches a pivot (a diagonal value is the pivot's start; an
    /// off-diagonal x_j of row k enters d_k −= (x_j / D_j)·x_j with D_j
    /// finite and nonzero), which then fails its finiteness test: the same
    /// outcome as a scan.
    #[inline]
    fn factorize(&mut self, a: UpperCsc<'_>, l: &mut [f64]) -> bool {
        self.factorize_values(a.values, l)
    }

    #[inline]
    fn solve(&mut self, l: &[f64], rhs: &mut [f64]) {
        self.solve_in_place(l, rhs);
    }

    fn pivots(&self, l: &[f64], mut f: impl FnMut(f64)) {
        for k in 0..self.fwd.len() {
            f(l[self.l_col_ptr[k]]);
        }
    }
}
