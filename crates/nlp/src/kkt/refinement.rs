//! Solving with the factor: iterative refinement against the matrix
//! without the static part of δc.

use super::ldlt::LdltBackend;
use super::Kkt;

impl Kkt {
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

    /// One solve with the factor, in place.
    pub(super) fn raw_solve(&mut self, rhs: &mut [f64]) {
        self.backend.solve(&self.l_values, rhs);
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
