//! Assembly of the KKT values: which triplets enter (masks), the plan of
//! first contributions per value slot, and the scatter of Hessian,
//! Jacobian and diagonal values into the pattern.

use super::Kkt;

impl Kkt {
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
    pub(super) fn plan_assembly(&mut self) {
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
}
