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

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::perm::PermRef;
use faer::sparse::linalg::amd;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, supernodal, CholeskySymbolicParams, LdltRef, SymbolicCholesky, SymbolicCholeskyRaw,
    SymmetricOrdering,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};

use crate::SetupError;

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
    /// (an empty row of L in the fast factorisation): their pivot is their
    /// own diagonal value, whatever the other values are.
    leaf_vars: Vec<usize>,
    /// Perturbations in the current factorisation.
    delta_w: f64,
    delta_c: f64,
    /// Part of `delta_c` that iterative refinement removes again.
    static_c: f64,
    /// faer's factorisation, when ours is not used (`fast` is `None`).
    faer: Option<FaerLdl>,
    l_values: Vec<f64>,
    res: Vec<f64>,
    corr: Vec<f64>,
    rhs0: Vec<f64>,
    /// Scratch for the fast triangular solves.
    work: Vec<f64>,
    /// Number of numeric factorisations done so far.
    pub factorizations: usize,
    /// Number of (refined) solves done so far.
    pub solves: usize,
    factored: bool,
    /// Precomputed permutation/pattern data for the simplicial numeric LDLᵀ
    /// (None for a supernodal symbolic factorisation, which goes to faer).
    fast: Option<FastLdl>,
}

/// faer's symbolic factorisation for the supernodal case and its scratch.
struct FaerLdl {
    symbolic: SymbolicCholesky<usize>,
    buf: MemBuffer,
}

impl FaerLdl {
    fn new(a: SymbolicSparseColMatRef<'_, usize>, fwd: &[usize], inv: &[usize]) -> Result<Self, SetupError> {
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

/// Everything faer's simplicial numeric LDLᵀ recomputes on every call
/// (the permuted matrix P A Pᵀ and, per row k, the elimination reach = the
/// pattern of row k of L), computed once from the symbolic factorisation.
/// The numeric factor is written in faer's layout (column k of L starts with
/// D_k, then the strictly lower rows in ascending order). The triangular
/// solves repeat faer's operations in faer's order (bitwise-equal result,
/// unit-tested) without its per-entry iterator and bounds-check cost.
struct FastLdl {
    /// Upper triangle of P A Pᵀ by column: row index and source position in
    /// `Kkt::values`.
    b_col_ptr: Vec<usize>,
    b_row: Vec<usize>,
    b_src: Vec<usize>,
    /// L pattern (copy of the symbolic one).
    l_col_ptr: Vec<usize>,
    l_row: Vec<usize>,
    /// Row patterns of L (strictly lower part), in faer's `ereach` order.
    r_ptr: Vec<usize>,
    r_col: Vec<usize>,
    /// Fill-reducing permutation: new index i is old `fwd[i]`.
    fwd: Vec<usize>,
    /// Length of the source value array (`Kkt::values`) the `b_src` indices
    /// point into.
    src_len: usize,
    /// Scratch: dense work vector and per-column fill pointers.
    x: Vec<f64>,
    cur: Vec<usize>,
}

impl FastLdl {
    /// The symbolic analysis for the ordering `fwd` (new index i is old
    /// `fwd[i]`, `inv` its inverse) of the upper-triangle pattern
    /// (`col_ptr`, `row_idx`): P A Pᵀ, its elimination tree, the row
    /// patterns of L in faer's `ereach` order and the column pattern of L,
    /// the same as faer's simplicial symbolic factorisation (unit-tested),
    /// which computed the permuted matrix and the reaches a second time.
    fn new(dim: usize, col_ptr: &[usize], row_idx: &[usize], fwd: Vec<usize>, inv: &[usize]) -> Option<Self> {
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
        let f = FastLdl {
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
    fn supernodal_pays(&self) -> bool {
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
    }

    /// Up-looking numeric LDLᵀ of P A Pᵀ into `l` (faer's simplicial layout);
    /// false on a zero or non-finite pivot (as faer's `ZeroPivot`).
    ///
    /// Indexing is unchecked: this is the innermost loop of every solver
    /// iteration and the bounds checks cost about a third of it. Soundness
    /// rests on `valid` (checked once in `new`) and the two length asserts.
    fn factorize(&mut self, values: &[f64], l: &mut [f64]) -> bool {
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
    /// `work` is scratch of length dim.
    fn solve(&self, l: &[f64], rhs: &mut [f64], work: &mut [f64]) {
        let dim = self.cur.len();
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
}

/// The inverse of `fwd` if it is a permutation of `0..dim`.
fn inverse_permutation(fwd: &[usize], dim: usize) -> Option<Vec<usize>> {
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
        let nnz = row_idx.len();
        let find = |r: usize, c: usize| -> usize {
            let slice = &row_idx[col_ptr[c]..col_ptr[c + 1]];
            col_ptr[c] + slice.binary_search(&r).expect("entry in pattern")
        };
        let hess_map: Vec<usize> = hess.iter().map(|&(r, c)| find(r.min(c), r.max(c))).collect();
        let jac_map: Vec<usize> = jac.iter().map(|&(r, c)| find(c, n + r)).collect();
        let diag: Vec<usize> = (0..dim).map(|k| find(k, k)).collect();

        let sym = SymbolicSparseColMatRef::new_checked(dim, dim, &col_ptr, None, &row_idx);
        // The fill-reducing ordering: the caller's, or faer's AMD (with the
        // parameters faer's symbolic factorisation would pass it).
        let (fwd, inv) = match ordering {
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
        };
        // Our own simplicial analysis, unless the factor is dense enough
        // for faer's supernodal one (faer's rule).
        let fast = FastLdl::new(dim, &col_ptr, &row_idx, fwd.clone(), &inv).filter(|f| !f.supernodal_pays());
        let faer = match fast {
            Some(_) => None,
            None => Some(FaerLdl::new(sym, &fwd, &inv)?),
        };
        let l_values = vec![
            0.0;
            fast.as_ref()
                .map_or_else(|| faer.as_ref().map_or(0, |f| f.symbolic.len_val()), |f| f.l_row.len())
        ];
        let leaf_vars = match &fast {
            Some(f) => (0..dim).filter(|&i| f.r_ptr[i] == f.r_ptr[i + 1] && f.fwd[i] < n).map(|i| f.fwd[i]).collect(),
            None => Vec::new(),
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
            faer,
            l_values,
            res: vec![0.0; dim],
            corr: vec![0.0; dim],
            rhs0: vec![0.0; dim],
            work: vec![0.0; dim],
            factorizations: 0,
            solves: 0,
            factored: false,
            fast,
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
        match (&self.fast, &self.faer) {
            (Some(f), _) => Some(&f.fwd),
            (None, Some(f)) => f.symbolic.perm().map(|p| p.arrays().0),
            (None, None) => None,
        }
    }

    /// Sets which Hessian/Jacobian triplets enter the matrix: triplets touching
    /// fixed variables or free constraint rows are dropped (those rows and
    /// columns become identity / −identity).
    pub fn set_masks(
        &mut self,
        hess: &[(usize, usize)],
        jac: &[(usize, usize)],
        var_fixed: &[bool],
        row_free: &[bool],
    ) {
        // Branch-free per triplet (`|` on bools, not `||`: the indices are in
        // range, checked in `new`); this runs on every solve.
        assert_eq!((hess.len(), jac.len()), (self.hess_keep.len(), self.jac_keep.len()));
        let mut changed = false;
        for (&(r, c), keep) in hess.iter().zip(self.hess_keep.iter_mut()) {
            let k = !(var_fixed[r] | var_fixed[c]);
            changed |= *keep != k;
            *keep = k;
        }
        for (&(r, c), keep) in jac.iter().zip(self.jac_keep.iter_mut()) {
            let k = !(var_fixed[c] | row_free[r]);
            changed |= *keep != k;
            *keep = k;
        }
        // Called on every solve (warm re-solves included): re-plan only
        // when a mask changed.
        if changed {
            self.plan_assembly();
        }
    }

    /// Which contribution comes first to each value slot under the current
    /// masks, in `assemble`'s order (Hessian triplets, Jacobian triplets,
    /// `diag_x`, `diag_c`). `assemble` then stores `0.0 + v` for a first
    /// contribution (bitwise what adding it to a zeroed slot gives) and adds
    /// the others, and zeroes only the slots nothing reaches, instead of
    /// zero-filling the whole value array every iteration.
    fn plan_assembly(&mut self) {
        self.covered.iter_mut().for_each(|c| *c = false);
        self.hess_plan.clear();
        for k in 0..self.hess_map.len() {
            if self.hess_keep[k] {
                let slot = self.hess_map[k];
                let first = !std::mem::replace(&mut self.covered[slot], true);
                self.hess_plan.push((k, slot << 1 | usize::from(first)));
            }
        }
        self.jac_plan.clear();
        for k in 0..self.jac_map.len() {
            if self.jac_keep[k] {
                let slot = self.jac_map[k];
                let first = !std::mem::replace(&mut self.covered[slot], true);
                self.jac_plan.push((k, slot << 1 | usize::from(first)));
            }
        }
        for j in 0..self.n {
            self.diag_x_first[j] = !std::mem::replace(&mut self.covered[self.diag[j]], true);
        }
        for i in 0..self.m {
            // No Hessian or Jacobian triplet lies on the (2,2) diagonal.
            debug_assert!(!self.covered[self.diag[self.n + i]]);
            self.covered[self.diag[self.n + i]] = true;
        }
        self.orphans.clear();
        for (p, &c) in self.covered.iter().enumerate() {
            if !c {
                self.orphans.push(p);
            }
        }
    }

    /// Assembles the unperturbed matrix: Hessian values (may be `None` for a
    /// zero Hessian), Jacobian values, and the two diagonals (`diag_x` is added
    /// to the (1,1) block, `diag_c` is the (2,2) block, usually negative).
    pub fn assemble(&mut self, hess: Option<&[f64]>, jac: &[f64], diag_x: &[f64], diag_c: &[f64]) {
        match hess {
            Some(h) if h.len() == self.hess_map.len() => {
                // The plan (`plan_assembly`): same sums in the same order as
                // zero-fill-then-add, without the zero-fill. A first
                // contribution selects 0.0 as its base (bitwise 0.0 + v).
                let values = &mut self.values[..];
                for &p in &self.orphans {
                    values[p] = 0.0;
                }
                assert_eq!(jac.len(), self.jac_map.len());
                // SAFETY: every plan entry (k, slot << 1 | first) comes from
                // `plan_assembly`: k < hess_map.len() == h.len() (the match
                // guard) or k < jac_map.len() == jac.len() (asserted), and
                // slot is a `find` position in the pattern, < values.len().
                // These two loops run on every iteration; the checks were a
                // visible part of them.
                unsafe {
                    for &(k, e) in &self.hess_plan {
                        let slot = values.get_unchecked_mut(e >> 1);
                        let base = if e & 1 != 0 { 0.0 } else { *slot };
                        *slot = base + *h.get_unchecked(k);
                    }
                    for &(k, e) in &self.jac_plan {
                        let slot = values.get_unchecked_mut(e >> 1);
                        let base = if e & 1 != 0 { 0.0 } else { *slot };
                        *slot = base + *jac.get_unchecked(k);
                    }
                }
                let (diag, first) = (&self.diag[..], &self.diag_x_first[..]);
                for j in 0..self.n {
                    let slot = &mut values[diag[j]];
                    let base = if first[j] { 0.0 } else { *slot };
                    *slot = base + diag_x[j];
                }
                for i in 0..self.m {
                    values[diag[self.n + i]] = 0.0 + diag_c[i];
                }
            }
            _ => {
                // No Hessian (the plan assumes one): zero-fill and add.
                self.values.iter_mut().for_each(|v| *v = 0.0);
                if let Some(h) = hess {
                    for k in 0..h.len() {
                        if self.hess_keep[k] {
                            self.values[self.hess_map[k]] += h[k];
                        }
                    }
                }
                for k in 0..jac.len() {
                    if self.jac_keep[k] {
                        self.values[self.jac_map[k]] += jac[k];
                    }
                }
                for j in 0..self.n {
                    self.values[self.diag[j]] += diag_x[j];
                }
                for i in 0..self.m {
                    self.values[self.diag[self.n + i]] += diag_c[i];
                }
            }
        }
        for k in 0..self.dim {
            self.base_diag[k] = self.values[self.diag[k]];
        }
        self.delta_w = 0.0;
        self.delta_c = 0.0;
        self.factored = false;
    }

    /// Factorises `K + diag(δw I, −δc I)`; `static_c <= delta_c` is the part of
    /// `δc` that iterative refinement treats as an error to be removed.
    /// Whether a factorisation with δw = 0 would certainly stop at a zero
    /// pivot: some variable eliminated before all of its neighbours has a
    /// zero diagonal in the assembled matrix (no Hessian term, no bound
    /// term), and the fast factorisation stops there (`Singular`) whatever
    /// the other values. IPOPT's inertia correction tries δw = 0 first (its
    /// pivoting solvers do not stop there); here, on S1, S4 and S5 with every
    /// method, 237 of 464 such attempts stopped at a zero pivot and this
    /// predicted all 237 (and no other). Each stopped early in the
    /// elimination, so skipping them saves only 0.8 % of S5
    /// Hermite-Simpson's instructions, with bitwise the same iterates.
    pub fn zero_shift_fails(&self) -> bool {
        self.leaf_vars.iter().any(|&j| self.base_diag[j] == 0.0)
    }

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
        if let Some(f) = &mut self.fast {
            // No separate finiteness scan of the values here: the fast
            // factorisation gathers every value of the matrix, and a
            // non-finite one always reaches a pivot (a diagonal value is
            // the pivot's start; an off-diagonal x_j of row k enters
            // d_k −= (x_j / D_j)·x_j with D_j finite and nonzero), which
            // then fails its finiteness test: the same `Singular` outcome.
            if !f.factorize(&self.values, &mut self.l_values) {
                self.factored = false;
                return Inertia::Singular;
            }
            return self.finish_factorize();
        }
        if self.values.iter().any(|v| !v.is_finite()) {
            self.factored = false;
            return Inertia::Singular;
        }
        let a = SparseColMatRef::new(
            SymbolicSparseColMatRef::new_checked(self.dim, self.dim, &self.col_ptr, None, &self.row_idx),
            &self.values,
        );
        let Some(faer) = self.faer.as_mut() else {
            self.factored = false;
            return Inertia::Singular;
        };
        let stack = MemStack::new(&mut faer.buf);
        let res = faer.symbolic.factorize_numeric_ldlt(
            &mut self.l_values,
            a,
            Side::Upper,
            LdltRegularization::default(),
            Par::Seq,
            stack,
            Default::default(),
        );
        if res.is_err() {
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
        let raw = match (&self.fast, &self.faer) {
            (Some(f), _) => {
                for k in 0..self.dim {
                    count(self.l_values[f.l_col_ptr[k]]);
                }
                return (pos, neg, zero);
            }
            (None, Some(f)) => f.symbolic.raw(),
            (None, None) => return (0, 0, self.dim),
        };
        match raw {
            SymbolicCholeskyRaw::Simplicial(s) => {
                let cp = s.col_ptr();
                for k in 0..self.dim {
                    count(self.l_values[cp[k]]);
                }
            }
            SymbolicCholeskyRaw::Supernodal(s) => {
                let l = supernodal::SupernodalLdltRef::new(s, &self.l_values);
                for sn in 0..s.n_supernodes() {
                    let v = l.supernode(sn).val();
                    for j in 0..v.ncols() {
                        count(v[(j, j)]);
                    }
                }
            }
        }
        (pos, neg, zero)
    }

    /// y = K_true x, where K_true is the factorised matrix without the static
    /// part of δc.
    fn matvec(&self, x: &[f64], y: &mut [f64]) {
        let dim = self.dim;
        assert!(x.len() == dim && y.len() == dim);
        y.iter_mut().for_each(|v| *v = 0.0);
        let (cp, ri, val) = (&self.col_ptr[..], &self.row_idx[..], &self.values[..]);
        // SAFETY: the pattern is built in `new`: col_ptr has dim + 1
        // monotone entries ending at row_idx.len() == values.len(), every
        // row index is <= its column < dim, and every column holds its
        // diagonal (so `last` >= its start). Each column's rows are sorted,
        // so the diagonal is its last entry: the strictly upper entries
        // first, then the diagonal term, as the branch on r == c did.
        unsafe {
            for c in 0..dim {
                let xc = *x.get_unchecked(c);
                let mut acc = 0.0;
                let last = *cp.get_unchecked(c + 1) - 1;
                for p in *cp.get_unchecked(c)..last {
                    let r = *ri.get_unchecked(p);
                    let v = *val.get_unchecked(p);
                    *y.get_unchecked_mut(r) += v * xc;
                    acc += v * *x.get_unchecked(r);
                }
                debug_assert_eq!(*ri.get_unchecked(last), c);
                acc += *val.get_unchecked(last) * xc;
                *y.get_unchecked_mut(c) += acc;
            }
        }
        if self.static_c != 0.0 {
            for i in self.n..self.dim {
                y[i] += self.static_c * x[i];
            }
        }
    }

    fn raw_solve(&mut self, rhs: &mut [f64]) {
        if let Some(f) = &self.fast {
            f.solve(&self.l_values, rhs, &mut self.work);
            return;
        }
        let Some(faer) = self.faer.as_mut() else { return };
        let ldlt = LdltRef::<usize, f64>::new(&faer.symbolic, &self.l_values);
        let stack = MemStack::new(&mut faer.buf);
        ldlt.solve_in_place_with_conj(Conj::No, MatMut::from_column_major_slice_mut(rhs, self.dim, 1), Par::Seq, stack);
    }

    /// Solves `K_true v = rhs` in place (with up to `refine` steps of
    /// iterative refinement against the matrix without the static part of
    /// δc). Returns the final relative residual.
    pub fn solve(&mut self, rhs: &mut [f64], refine: usize) -> f64 {
        debug_assert!(self.factored);
        self.solves += 1;
        let mut rhs0 = std::mem::take(&mut self.rhs0);
        let mut res = std::mem::take(&mut self.res);
        let mut corr = std::mem::take(&mut self.corr);
        rhs0.copy_from_slice(rhs);
        let bnorm = rhs0.iter().fold(0.0f64, |a, v| a.max(v.abs())).max(1e-300);
        self.raw_solve(rhs);
        let mut rel = f64::INFINITY;
        let dim = self.dim;
        for it in 0..=refine {
            self.matvec(rhs, &mut res);
            let mut rn = 0.0f64;
            // Zipped slices: no bounds checks, the same operations in order.
            for (r, &b) in res[..dim].iter_mut().zip(&rhs0[..dim]) {
                *r = b - *r;
                rn = rn.max(r.abs());
            }
            let new_rel = rn / bnorm;
            if !(new_rel < rel) && it > 0 {
                // Refinement stopped helping: undo the last correction.
                for (v, &c) in rhs[..dim].iter_mut().zip(&corr[..dim]) {
                    *v -= c;
                }
                break;
            }
            rel = new_rel;
            if rel <= 1e-10 || it == refine {
                break;
            }
            corr.copy_from_slice(&res);
            self.raw_solve(&mut corr);
            for (v, &c) in rhs[..dim].iter_mut().zip(&corr[..dim]) {
                *v += c;
            }
        }
        self.rhs0 = rhs0;
        self.res = res;
        self.corr = corr;
        rel
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// K = [[h, 0, 1], [0, h, 1], [1, 1, 0]] (n = 2, m = 1).
    fn small(h: f64) -> Kkt {
        let hess = [(0, 0), (1, 1)];
        let jac = [(0, 0), (0, 1)];
        let mut k = Kkt::new(2, 1, &hess, &jac, None).unwrap();
        k.assemble(Some(&[h, h]), &[1.0, 1.0], &[0.0, 0.0], &[0.0]);
        k
    }

    #[test]
    fn precomputed_ldlt_matches_faer() {
        // A banded, indefinite KKT-like system with some coupling.
        let n = 30;
        let m = 12;
        let mut hess = Vec::new();
        let mut hv = Vec::new();
        for i in 0..n {
            hess.push((i, i));
            hv.push(2.0 + (i as f64 * 0.7).sin());
            if i + 3 < n {
                hess.push((i + 3, i));
                hv.push(0.3 * (i as f64).cos());
            }
        }
        let mut jac = Vec::new();
        let mut jv = Vec::new();
        for r in 0..m {
            for c in [r, 2 * r + 1, (5 * r + 2) % n] {
                jac.push((r, c));
                jv.push(1.0 + 0.1 * (r + c) as f64);
            }
        }
        jac.sort_unstable();
        jac.dedup();
        jv.truncate(jac.len());
        let mut k = Kkt::new(n, m, &hess, &jac, None).unwrap();
        assert!(k.fast.is_some());
        k.assemble(Some(&hv), &jv, &vec![0.1; n], &vec![-1e-3; m]);
        assert_eq!(k.factorize(0.0, 1e-8, 1e-8), Inertia::Correct);
        let fast_l = k.l_values.clone();
        let mut b: Vec<f64> = (0..n + m).map(|i| (i as f64).sin()).collect();
        let mut b2 = b.clone();
        k.solve(&mut b, 0);
        // faer's simplicial symbolic factorisation for the same ordering has
        // our L pattern.
        let fast = k.fast.take();
        let f = fast.as_ref().unwrap();
        let inv = inverse_permutation(&f.fwd, n + m).unwrap();
        let sym = SymbolicSparseColMatRef::new_checked(n + m, n + m, &k.col_ptr, None, &k.row_idx);
        let faer = FaerLdl::new(sym, &f.fwd, &inv).unwrap();
        match faer.symbolic.raw() {
            SymbolicCholeskyRaw::Simplicial(s) => {
                assert_eq!(s.col_ptr(), &f.l_col_ptr[..]);
                assert_eq!(s.row_idx(), &f.l_row[..]);
            }
            SymbolicCholeskyRaw::Supernodal(_) => panic!("faer chose supernodal"),
        }
        k.faer = Some(faer);
        assert_eq!(k.factorize(0.0, 1e-8, 1e-8), Inertia::Correct);
        for (a, r) in fast_l.iter().zip(&k.l_values) {
            assert_eq!(a.to_bits(), r.to_bits(), "{a} vs {r}");
        }
        k.solve(&mut b2, 0);
        for (a, r) in b.iter().zip(&b2) {
            assert!((a - r).abs() <= 1e-10 * (1.0 + r.abs()));
        }
        // The fast triangular solves do faer's operations in faer's order.
        let mut r_faer: Vec<f64> = (0..n + m).map(|i| (i as f64 * 1.3).cos() * 10.0).collect();
        let mut r_fast = r_faer.clone();
        k.raw_solve(&mut r_faer);
        k.fast = fast;
        k.raw_solve(&mut r_fast);
        for (a, r) in r_fast.iter().zip(&r_faer) {
            assert_eq!(a.to_bits(), r.to_bits(), "{a} vs {r}");
        }
        // Wrong inertia is still detected.
        k.assemble(Some(&hv.iter().map(|v| -v).collect::<Vec<_>>()), &jv, &vec![0.0; n], &vec![-1e-3; m]);
        assert_eq!(k.factorize(0.0, 1e-8, 1e-8), Inertia::Wrong);
    }

    #[test]
    fn inertia_and_solve() {
        let mut k = small(2.0);
        assert_eq!(k.factorize(0.0, 1e-8, 1e-8), Inertia::Correct);
        // Exact solution of K v = b for b = (1, 3, 1): v = (0, 1, 1).
        let mut b = [1.0, 3.0, 1.0];
        k.solve(&mut b, 5);
        let want = [0.0, 1.0, 1.0];
        for i in 0..3 {
            assert!((b[i] - want[i]).abs() < 1e-9, "{b:?}");
        }
    }

    #[test]
    fn wrong_inertia_detected_and_fixed_by_delta_w() {
        // Reduced Hessian on the null space of J = [1 1] is h < 0.
        let mut k = small(-1.0);
        assert_eq!(k.factorize(0.0, 1e-8, 1e-8), Inertia::Wrong);
        assert_eq!(k.factorize(2.0, 1e-8, 1e-8), Inertia::Correct);
    }

    /// A dense factor goes to faer's supernodal factorisation (faer's rule):
    /// the same inertia and a solve to the same accuracy.
    #[test]
    fn dense_factor_uses_faer_supernodal() {
        let (n, m) = (150, 10);
        let mut hess = Vec::new();
        let mut hv = Vec::new();
        for c in 0..n {
            for r in c..n {
                hess.push((r, c));
                hv.push(if r == c { n as f64 } else { 0.5 / (1.0 + (r - c) as f64) });
            }
        }
        let mut jac = Vec::new();
        let mut jv = Vec::new();
        for r in 0..m {
            for c in 0..n {
                jac.push((r, c));
                jv.push(((r * n + c) as f64 * 0.37).sin());
            }
        }
        let mut k = Kkt::new(n, m, &hess, &jac, None).unwrap();
        assert!(k.fast.is_none() && k.faer.is_some(), "a dense factor is faer's");
        assert_eq!(k.ordering().map(|o| o.len()), Some(n + m));
        k.assemble(Some(&hv), &jv, &vec![0.0; n], &vec![-1e-3; m]);
        assert_eq!(k.factorize(0.0, 1e-8, 1e-8), Inertia::Correct);
        let b: Vec<f64> = (0..n + m).map(|i| (i as f64 * 0.7).cos()).collect();
        let mut v = b.clone();
        let rel = k.solve(&mut v, 2);
        assert!(rel <= 1e-10, "relative residual {rel}");
    }

    #[test]
    fn zero_shift_failure_is_predicted_exactly() {
        // Zero Hessian: some variable is eliminated first with a zero pivot.
        let mut k = small(0.0);
        assert!(!k.leaf_vars.is_empty());
        assert!(k.zero_shift_fails());
        assert_eq!(k.factorize(0.0, 1e-8, 1e-8), Inertia::Singular);
        // A bound term on both variables: no zero pivot, no prediction.
        k.assemble(Some(&[0.0, 0.0]), &[1.0, 1.0], &[0.5, 0.5], &[0.0]);
        assert!(!k.zero_shift_fails());
        assert_eq!(k.factorize(0.0, 1e-8, 1e-8), Inertia::Correct);
        // Nonzero Hessian: no prediction either.
        let mut k = small(2.0);
        assert!(!k.zero_shift_fails());
        assert_eq!(k.factorize(0.0, 1e-8, 1e-8), Inertia::Correct);
    }

    #[test]
    fn structurally_zero_diagonal_is_fine() {
        // Zero Hessian: the pattern still has the diagonal; a positive δw
        // makes the matrix quasi-definite.
        let mut k = small(0.0);
        assert_eq!(k.factorize(1e-4, 1e-8, 1e-8), Inertia::Correct);
    }
}
