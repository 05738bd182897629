//! Bounds classification, scaling and the starting point (cold or warm).

use crate::iterate::norm_inf;
use crate::solution::Start;
use crate::solver::Solver;
use crate::{NlpProblem, Status};

/// Pushes `x` into `[lo, hi]` by IPOPT's rule with relative push `k1`
/// and interval fraction `k2`.
fn push_into(x: f64, lo: f64, hi: f64, k1: f64, k2: f64) -> f64 {
    let (hl, hu) = (lo.is_finite(), hi.is_finite());
    match (hl, hu) {
        (true, true) => {
            let w = hi - lo;
            let pl = (k1 * lo.abs().max(1.0)).min(k2 * w);
            let pu = (k1 * hi.abs().max(1.0)).min(k2 * w);
            let (a, b) = (lo + pl, hi - pu);
            if a > b {
                0.5 * (lo + hi)
            } else {
                x.clamp(a, b)
            }
        }
        (true, false) => x.max(lo + k1 * lo.abs().max(1.0)),
        (false, true) => x.min(hi - k1 * hi.abs().max(1.0)),
        (false, false) => x,
    }
}

impl Solver {
    /// Reads the bounds, classifies variables and rows, builds the starting
    /// iterate and evaluates the problem there.
    pub(crate) fn initialize<P: NlpProblem + ?Sized>(
        &mut self,
        prob: &mut P,
        start: &Start<'_>,
    ) -> Result<(), Status> {
        let (n, m) = (self.n, self.m);
        prob.bounds(&mut self.ux_lo, &mut self.ux_hi, &mut self.ug_lo, &mut self.ug_hi);
        let relax = self.settings.bound_relax_factor;
        for j in 0..n {
            let (lo, hi) = (self.ux_lo[j], self.ux_hi[j]);
            self.fixed[j] = lo.is_finite() && hi.is_finite() && hi - lo <= 1e-14 * lo.abs().max(1.0);
            self.has_xl[j] = lo.is_finite() && !self.fixed[j];
            self.has_xu[j] = hi.is_finite() && !self.fixed[j];
            self.xl[j] = lo - relax * lo.abs().max(1.0);
            self.xu[j] = hi + relax * hi.abs().max(1.0);
        }
        for i in 0..m {
            let (lo, hi) = (self.ug_lo[i], self.ug_hi[i]);
            self.row_eq[i] = lo.is_finite() && hi.is_finite() && hi - lo <= 1e-14 * lo.abs().max(1.0);
            self.row_free[i] = !lo.is_finite() && !hi.is_finite();
            self.has_gl[i] = lo.is_finite() && !self.row_eq[i];
            self.has_gu[i] = hi.is_finite() && !self.row_eq[i];
            self.row_elastic[i] = self.settings.elastic
                && !self.row_free[i]
                && (!self.row_eq[i] || self.settings.elastic_equalities);
        }
        self.kkt.set_masks(&self.hess_struct, &self.jac_struct, &self.fixed, &self.row_free);

        // Primal starting point.
        let warm = match start {
            Start::Cold(x0) => {
                assert_eq!(x0.len(), n, "starting point has the wrong length");
                self.cur.x.copy_from_slice(x0);
                None
            }
            Start::Warm(sol) => {
                assert_eq!(sol.x.len(), n, "warm start x has the wrong length");
                assert_eq!(sol.lambda.len(), m, "warm start lambda has the wrong length");
                assert_eq!(sol.z_l.len(), n, "warm start z_l has the wrong length");
                assert_eq!(sol.z_u.len(), n, "warm start z_u has the wrong length");
                self.cur.x.copy_from_slice(&sol.x);
                Some(*sol)
            }
        };
        let (k1, k2) = if warm.is_some() {
            (self.settings.warm_start_bound_push, self.settings.warm_start_bound_push)
        } else {
            (self.settings.bound_push, self.settings.bound_frac)
        };
        for j in 0..n {
            self.cur.x[j] = if self.fixed[j] {
                self.ux_lo[j]
            } else {
                let lo = if self.has_xl[j] { self.xl[j] } else { f64::NEG_INFINITY };
                let hi = if self.has_xu[j] { self.xu[j] } else { f64::INFINITY };
                push_into(self.cur.x[j], lo, hi, k1, k2)
            };
        }
        if self.cur.x.iter().any(|v| !v.is_finite()) {
            return Err(Status::NumericalError);
        }

        // Derivatives at x0 (unscaled), then scaling.
        self.ev.gradient(prob, &self.cur.x, &mut self.grad);
        self.ev.jacobian(prob, &self.cur.x, &mut self.jac);
        if self.settings.scaling {
            self.ev.compute_scaling(&mut self.grad, &mut self.jac, 100.0);
        }
        for i in 0..m {
            let d = self.ev.con_scale[i];
            let (lo, hi) = (self.ug_lo[i] * d, self.ug_hi[i] * d);
            if self.row_eq[i] {
                self.gl[i] = lo;
                self.gu[i] = lo;
            } else {
                self.gl[i] = lo - relax * lo.abs().max(1.0);
                self.gu[i] = hi + relax * hi.abs().max(1.0);
            }
        }
        self.f = self.ev.objective(prob, &self.cur.x);
        self.f_valid = true;
        self.ev.constraints(prob, &self.cur.x, &mut self.g);
        if !self.f.is_finite()
            || self.g.iter().any(|v| !v.is_finite())
            || self.grad.iter().any(|v| !v.is_finite())
            || self.jac.iter().any(|v| !v.is_finite())
        {
            return Err(Status::NumericalError);
        }

        // Barrier parameter.
        self.mu = if warm.is_some() { self.settings.warm_start_mu } else { self.settings.mu_init };
        self.tau = self.settings.tau_min.max(1.0 - self.mu);
        self.resto = false;
        self.delta_w_last = 0.0;
        self.last_delta_w = 0.0;
        self.force_mu_update = false;
        self.tiny_steps = 0;

        // Slacks.
        for i in 0..m {
            self.cur.s[i] = if self.row_free[i] {
                self.g[i]
            } else if self.row_eq[i] {
                self.gl[i]
            } else {
                let lo = if self.has_gl[i] { self.gl[i] } else { f64::NEG_INFINITY };
                let hi = if self.has_gu[i] { self.gu[i] } else { f64::INFINITY };
                push_into(self.g[i], lo, hi, k1, k2)
            };
        }

        // Multipliers.
        let a = self.ev.obj_scale;
        let it = &mut self.cur;
        match warm {
            None => {
                for j in 0..n {
                    it.zl[j] = if self.has_xl[j] { 1.0 } else { 0.0 };
                    it.zu[j] = if self.has_xu[j] { 1.0 } else { 0.0 };
                }
                for i in 0..m {
                    let ineq = !self.row_eq[i] && !self.row_free[i];
                    it.vl[i] = if ineq && self.has_gl[i] { 1.0 } else { 0.0 };
                    it.vu[i] = if ineq && self.has_gu[i] { 1.0 } else { 0.0 };
                    it.lam[i] = 0.0;
                }
            }
            Some(sol) => {
                let push = self.settings.warm_start_mult_push;
                for j in 0..n {
                    it.zl[j] = if self.has_xl[j] { (sol.z_l[j] * a).max(push) } else { 0.0 };
                    it.zu[j] = if self.has_xu[j] { (sol.z_u[j] * a).max(push) } else { 0.0 };
                }
                for i in 0..m {
                    let l = if self.row_free[i] {
                        0.0
                    } else {
                        sol.lambda[i] * a / self.ev.con_scale[i]
                    };
                    it.lam[i] = if l.is_finite() { l } else { 0.0 };
                    let ineq = !self.row_eq[i] && !self.row_free[i];
                    it.vl[i] = if ineq && self.has_gl[i] { (-it.lam[i]).max(push) } else { 0.0 };
                    it.vu[i] = if ineq && self.has_gu[i] { it.lam[i].max(push) } else { 0.0 };
                }
            }
        }
        for i in 0..m {
            self.cur.p[i] = 0.0;
            self.cur.nn[i] = 0.0;
            self.cur.zp[i] = 0.0;
            self.cur.zn[i] = 0.0;
        }
        if warm.is_none() && self.settings.least_squares_init {
            self.least_squares_multipliers();
        }
        // Elastic variables: closed-form initialisation (elastic.rs).
        let (_, rho) = self.sigma_rho(false);
        let mu = self.mu;
        self.init_elastic_rows(rho, mu, false);

        self.filter.clear();
        self.update_residuals();
        self.theta_max = 1e4 * self.theta.max(1.0);
        self.theta_min = 1e-4 * self.theta.max(1.0);
        debug_assert!(norm_inf(&self.cur.x).is_finite());
        Ok(())
    }
}
