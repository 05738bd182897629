//! Residuals and optimality error: the constraint residual `c`, θ = ‖c‖₁,
//! `Jᵀλ`, the components of the optimality error, and the violation of the
//! original constraints.

use super::Solver;
use crate::iterate::Iterate;

/// The problem's values at the current iterate (scaled) and at the trial
/// point, and the residuals derived from them.
pub(crate) struct Values {
    /// Objective at the current iterate, and whether it is up to date.
    pub f: f64,
    pub f_valid: bool,
    /// Objective gradient, constraint values, Jacobian and Hessian values
    /// (the problem's triplet order).
    pub grad: Vec<f64>,
    pub g: Vec<f64>,
    pub jac: Vec<f64>,
    pub hess: Vec<f64>,
    /// `Jᵀλ` at the current iterate.
    pub jtl: Vec<f64>,
    /// Constraint residual `g − s − p + n`.
    pub c: Vec<f64>,
    /// θ = ‖c‖₁.
    pub theta: f64,
    /// Objective and constraint values at the trial point.
    pub f_t: f64,
    pub g_t: Vec<f64>,
}

impl Values {
    /// Zeroed storage for `n` variables, `m` rows, `nj` Jacobian and `nh`
    /// Hessian entries.
    pub fn new(n: usize, m: usize, nj: usize, nh: usize) -> Self {
        Self {
            f: 0.0,
            f_valid: false,
            grad: vec![0.0; n],
            g: vec![0.0; m],
            jac: vec![0.0; nj],
            hess: vec![0.0; nh],
            jtl: vec![0.0; n],
            c: vec![0.0; m],
            theta: 0.0,
            f_t: 0.0,
            g_t: vec![0.0; m],
        }
    }
}

/// Scaling constant of the optimality error (IPOPT `s_max`).
const S_MAX: f64 = 100.0;

/// Components of the optimality error at the current iterate.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Errors {
    /// Scaled overall error `max(dual/s_d, primal, compl/s_c)`.
    pub overall: f64,
    /// Dual infeasibility, problem units.
    pub dual_u: f64,
    /// Residual of the (relaxed) constraints, problem units.
    pub primal_u: f64,
    /// Complementarity, problem units.
    pub compl_u: f64,
}

impl Solver {
    /// Recomputes `c = g − s − p + n`, θ = ‖c‖₁ and `Jᵀλ` at the current iterate.
    pub(crate) fn update_residuals(&mut self) {
        let mut theta = 0.0;
        let m = self.m;
        let resto = self.restoration.active;
        // `row_residual` on pre-sliced arrays (bounds checks out of the loop).
        let (row_free, row_elastic, g) =
            (&self.bounds.row_free[..m], &self.bounds.row_elastic[..m], &self.values.g[..m]);
        let (s, p, nn) = (&self.vars.cur.s[..m], &self.vars.cur.p[..m], &self.vars.cur.nn[..m]);
        let c = &mut self.values.c[..m];
        for i in 0..m {
            let r = row_residual(row_free[i], resto || row_elastic[i], g[i], s[i], p[i], nn[i]);
            c[i] = r;
            theta += r.abs();
        }
        self.values.theta = theta;
        self.values.jtl.iter_mut().for_each(|v| *v = 0.0);
        let (jtl, lam, jac) =
            (&mut self.values.jtl[..self.n], &self.vars.cur.lam[..m], &self.values.jac[..self.jac_struct.len()]);
        // SAFETY: `jac_struct` was checked in `Kkt::new` (every (r, col) has
        // r < m and col < n), and `jac` is sliced to its length just above.
        unsafe {
            for (k, &(r, col)) in self.jac_struct.iter().enumerate() {
                *jtl.get_unchecked_mut(col) += *jac.get_unchecked(k) * *lam.get_unchecked(r);
            }
        }
    }

    /// Constraint residual of row `i` for iterate `it` with values `g`.
    #[inline]
    pub(crate) fn residual_row(&self, i: usize, g: &[f64], it: &Iterate, resto: bool) -> f64 {
        row_residual(self.bounds.row_free[i], resto || self.bounds.row_elastic[i], g[i], it.s[i], it.p[i], it.nn[i])
    }

    /// θ = ‖g − s − p + n‖₁ of iterate `it` with values `g` in phase `resto`.
    pub(crate) fn theta_of(&self, g: &[f64], it: &Iterate, resto: bool) -> f64 {
        // `row_residual` on pre-sliced arrays (bounds checks out of the
        // loop), summed in the same order.
        let m = self.m;
        let (row_free, row_elastic, g) = (&self.bounds.row_free[..m], &self.bounds.row_elastic[..m], &g[..m]);
        let (s, p, nn) = (&it.s[..m], &it.p[..m], &it.nn[..m]);
        let mut theta = 0.0;
        for i in 0..m {
            theta += row_residual(row_free[i], resto || row_elastic[i], g[i], s[i], p[i], nn[i]).abs();
        }
        theta
    }

    /// Optimality error of the current phase's barrier problem with
    /// parameter `mu` (0 for the overall optimality error).
    pub(crate) fn errors(&self, mu: f64) -> Errors {
        let a = self.ev.obj_scale;
        let (sigma, rho) = self.sigma_rho(self.restoration.active);
        let it = &self.vars.cur;
        // The unscaled dual error is max |r| / a (or max |r|·d / a): divided
        // once at the end, the same value (rounding is monotone) without a
        // division per entry.
        let mut dual = 0.0f64;
        let mut dual_u = 0.0f64;
        let mut dual_x = 0.0f64;
        let mut compl = 0.0f64;
        let mut primal = 0.0f64;
        let mut primal_u = 0.0f64;
        let mut zsum = 0.0;
        let mut zcount = 0usize;
        let mut lsum = 0.0;
        // Slices of the loop's length up front (bounds checks out of the
        // loops, as in `solve_direction`).
        let (n, m) = (self.n, self.m);
        let (fixed, grad, jtl, has_xl, has_xu, xl, xu) = (
            &self.bounds.fixed[..n],
            &self.values.grad[..n],
            &self.values.jtl[..n],
            &self.bounds.has_xl[..n],
            &self.bounds.has_xu[..n],
            &self.bounds.xl[..n],
            &self.bounds.xu[..n],
        );
        let (x, zl, zu) = (&it.x[..n], &it.zl[..n], &it.zu[..n]);
        for j in 0..n {
            if fixed[j] {
                continue;
            }
            let mut r = sigma * grad[j] + jtl[j] - zl[j] + zu[j];
            if self.restoration.active {
                r += self.restoration.zeta
                    * self.restoration.dr[j]
                    * self.restoration.dr[j]
                    * (x[j] - self.restoration.xr[j]);
            }
            dual = dual.max(r.abs());
            dual_x = dual_x.max(r.abs());
            if has_xl[j] {
                compl = compl.max(((x[j] - xl[j]) * zl[j] - mu).abs());
                zsum += zl[j];
                zcount += 1;
            }
            if has_xu[j] {
                compl = compl.max(((xu[j] - x[j]) * zu[j] - mu).abs());
                zsum += zu[j];
                zcount += 1;
            }
        }
        let (row_free, row_eq, row_elastic, con_scale, c) = (
            &self.bounds.row_free[..m],
            &self.bounds.row_eq[..m],
            &self.bounds.row_elastic[..m],
            &self.ev.con_scale[..m],
            &self.values.c[..m],
        );
        let (has_gl, has_gu, gl, gu) =
            (&self.bounds.has_gl[..m], &self.bounds.has_gu[..m], &self.bounds.gl[..m], &self.bounds.gu[..m]);
        let (lam, s, vl, vu, p, nn, zp, zn) =
            (&it.lam[..m], &it.s[..m], &it.vl[..m], &it.vu[..m], &it.p[..m], &it.nn[..m], &it.zp[..m], &it.zn[..m]);
        for i in 0..m {
            if row_free[i] {
                continue;
            }
            let d = con_scale[i];
            lsum += lam[i].abs();
            primal = primal.max(c[i].abs());
            primal_u = primal_u.max(c[i].abs() / d);
            // `is_ineq(i)`; the row is not free here.
            if !row_eq[i] {
                let r = -lam[i] - vl[i] + vu[i];
                dual = dual.max(r.abs());
                dual_u = dual_u.max(r.abs() * d);
                if has_gl[i] {
                    compl = compl.max(((s[i] - gl[i]) * vl[i] - mu).abs());
                    zsum += vl[i];
                    zcount += 1;
                }
                if has_gu[i] {
                    compl = compl.max(((gu[i] - s[i]) * vu[i] - mu).abs());
                    zsum += vu[i];
                    zcount += 1;
                }
            }
            // `has_pn(i)`; the row is not free here.
            if self.restoration.active || row_elastic[i] {
                let rp = rho - lam[i] - zp[i];
                let rn = rho + lam[i] - zn[i];
                dual = dual.max(rp.abs()).max(rn.abs());
                dual_u = dual_u.max(rp.abs() * d).max(rn.abs() * d);
                compl = compl.max((p[i] * zp[i] - mu).abs());
                compl = compl.max((nn[i] * zn[i] - mu).abs());
                zsum += zp[i] + zn[i];
                zcount += 2;
            }
        }
        let s_d = ((lsum + zsum) / ((self.m + zcount).max(1) as f64)).max(S_MAX) / S_MAX;
        let s_c = (zsum / (zcount.max(1) as f64)).max(S_MAX) / S_MAX;
        Errors {
            overall: (dual / s_d).max(primal).max(compl / s_c),
            // `dual_x` is max |r| over the variables, `dual_u` max |r|·d
            // over the rows.
            dual_u: (dual_x / a).max(dual_u / a),
            primal_u,
            compl_u: compl / a,
        }
    }

    /// Max violation of the *original* constraints (without the restoration
    /// variables; elastic variables do count as violation), problem units.
    pub(crate) fn violation_orig_inf(&self) -> f64 {
        let mut v = 0.0f64;
        for i in 0..self.m {
            if self.bounds.row_free[i] {
                continue;
            }
            let gi = self.values.g[i] / self.ev.con_scale[i];
            v = v.max(self.bounds.ug_lo[i] - gi).max(gi - self.bounds.ug_hi[i]);
        }
        v.max(0.0)
    }
}

/// Constraint residual g − s (− p + n on a row with elastic variables) of
/// one row; 0 on a free row. Shared by `residual_row`, `update_residuals`
/// and `theta_of`.
#[inline(always)]
fn row_residual(free: bool, elastic: bool, g: f64, s: f64, p: f64, nn: f64) -> f64 {
    if free {
        return 0.0;
    }
    let mut r = g - s;
    if elastic {
        r += nn - p;
    }
    r
}
