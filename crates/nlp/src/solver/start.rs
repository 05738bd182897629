//! Bounds classification, scaling and the starting point (cold or warm).

use super::Solver;
use crate::iterate::norm_inf;
use crate::solution::Start;
use crate::{NlpProblem, Status};

/// Distance of a new row's slack from its bound on a warm start, in units of
/// sqrt(μ). A row whose multiplier is NaN in the warm [`Solution`](crate::Solution)
/// (no estimate: a row added since the previous solve) gets the slack
/// max(g, lo + δ), δ = 0.3·sqrt(μ), and the central-path multiplier
/// v = μ/(s − lo) (v ≈ 1e-2 and Σ = v/(s − lo) ≈ 10 for a violated row at
/// μ = 1e-5), instead of the rule for carried-over rows (slack g pushed to
/// the bound + 1e-6, multiplier max(∓λ, 1e-6) = 1e-6). With v = 1e-6 a new
/// row is either far too soft (satisfied, a little inside its bound: the
/// first Newton steps run far through it, cut to α ≈ 7e-3) or its slack
/// blocks the step (violated, slack at the bound). On the clearance
/// refinement rounds (horizon-ocp `solve_ocp`, which also warm-starts from
/// `Solver::central_solution`) the central start takes far fewer
/// iterations, and 0.3 took the fewest of the factors tried (0.1, 0.3,
/// 0.5, 1); the figures are in the bench log.
const NEW_ROW_PUSH: f64 = 0.3;

/// Slack and bound multipliers (s, v_L, v_U) of an inequality row without a
/// multiplier estimate at g = `g` (see [`NEW_ROW_PUSH`]); `lo`/`hi` are the
/// finite bounds.
#[cold]
#[inline(never)]
fn central_row_start(g: f64, lo: Option<f64>, hi: Option<f64>, mu: f64) -> (f64, f64, f64) {
    let delta = NEW_ROW_PUSH * mu.sqrt();
    let s = match (lo, hi) {
        (Some(lo), None) => g.max(lo + delta),
        (None, Some(hi)) => g.min(hi - delta),
        (Some(lo), Some(hi)) => {
            let d = delta.min(0.25 * (hi - lo));
            g.clamp(lo + d, hi - d)
        }
        (None, None) => g,
    };
    (s, lo.map_or(0.0, |lo| mu / (s - lo)), hi.map_or(0.0, |hi| mu / (hi - s)))
}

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
    pub(crate) fn initialize<P: NlpProblem + ?Sized>(&mut self, prob: &mut P, start: &Start<'_>) -> Result<(), Status> {
        let (n, m) = (self.n, self.m);
        prob.bounds(&mut self.bounds.ux_lo, &mut self.bounds.ux_hi, &mut self.bounds.ug_lo, &mut self.bounds.ug_hi);
        let relax = self.settings.bound_relax_factor;
        for j in 0..n {
            let (lo, hi) = (self.bounds.ux_lo[j], self.bounds.ux_hi[j]);
            self.bounds.fixed[j] = lo.is_finite() && hi.is_finite() && hi - lo <= 1e-14 * lo.abs().max(1.0);
            self.bounds.has_xl[j] = lo.is_finite() && !self.bounds.fixed[j];
            self.bounds.has_xu[j] = hi.is_finite() && !self.bounds.fixed[j];
            self.bounds.xl[j] = lo - relax * lo.abs().max(1.0);
            self.bounds.xu[j] = hi + relax * hi.abs().max(1.0);
        }
        for i in 0..m {
            let (lo, hi) = (self.bounds.ug_lo[i], self.bounds.ug_hi[i]);
            self.bounds.row_eq[i] = lo.is_finite() && hi.is_finite() && hi - lo <= 1e-14 * lo.abs().max(1.0);
            self.bounds.row_free[i] = !lo.is_finite() && !hi.is_finite();
            self.bounds.has_gl[i] = lo.is_finite() && !self.bounds.row_eq[i];
            self.bounds.has_gu[i] = hi.is_finite() && !self.bounds.row_eq[i];
            self.bounds.row_elastic[i] = self.settings.elastic
                && !self.bounds.row_free[i]
                && (!self.bounds.row_eq[i] || self.settings.elastic_equalities);
        }
        self.kkt.set_masks(&self.hess_struct, &self.jac_struct, &self.bounds.fixed, &self.bounds.row_free);

        // Primal starting point.
        let warm = match start {
            Start::Cold(x0) => {
                assert_eq!(x0.len(), n, "starting point has the wrong length");
                self.vars.cur.x.copy_from_slice(x0);
                None
            }
            Start::Warm(sol) => {
                assert_eq!(sol.x.len(), n, "warm start x has the wrong length");
                assert_eq!(sol.lambda.len(), m, "warm start lambda has the wrong length");
                assert_eq!(sol.z_l.len(), n, "warm start z_l has the wrong length");
                assert_eq!(sol.z_u.len(), n, "warm start z_u has the wrong length");
                self.vars.cur.x.copy_from_slice(&sol.x);
                Some(*sol)
            }
        };
        let (k1, k2) = if warm.is_some() {
            (self.settings.warm_start_bound_push, self.settings.warm_start_bound_push)
        } else {
            (self.settings.bound_push, self.settings.bound_frac)
        };
        for j in 0..n {
            self.vars.cur.x[j] = if self.bounds.fixed[j] {
                self.bounds.ux_lo[j]
            } else {
                let lo = if self.bounds.has_xl[j] { self.bounds.xl[j] } else { f64::NEG_INFINITY };
                let hi = if self.bounds.has_xu[j] { self.bounds.xu[j] } else { f64::INFINITY };
                push_into(self.vars.cur.x[j], lo, hi, k1, k2)
            };
        }
        if self.vars.cur.x.iter().any(|v| !v.is_finite()) {
            return Err(Status::NumericalError);
        }

        // Derivatives at x0 (unscaled), then scaling.
        self.ev.gradient(prob, &self.vars.cur.x, &mut self.values.grad);
        self.ev.jacobian(prob, &self.vars.cur.x, &mut self.values.jac);
        if self.settings.scaling {
            self.ev.compute_scaling(&mut self.values.grad, &mut self.values.jac, 100.0);
        }
        for i in 0..m {
            let d = self.ev.con_scale[i];
            let (lo, hi) = (self.bounds.ug_lo[i] * d, self.bounds.ug_hi[i] * d);
            if self.bounds.row_eq[i] {
                self.bounds.gl[i] = lo;
                self.bounds.gu[i] = lo;
            } else {
                self.bounds.gl[i] = lo - relax * lo.abs().max(1.0);
                self.bounds.gu[i] = hi + relax * hi.abs().max(1.0);
            }
        }
        self.values.f = self.ev.objective(prob, &self.vars.cur.x);
        self.values.f_valid = true;
        self.ev.constraints(prob, &self.vars.cur.x, &mut self.values.g);
        if !self.values.f.is_finite()
            || self.values.g.iter().any(|v| !v.is_finite())
            || self.values.grad.iter().any(|v| !v.is_finite())
            || self.values.jac.iter().any(|v| !v.is_finite())
        {
            return Err(Status::NumericalError);
        }

        // Barrier parameter.
        self.barrier.mu = if warm.is_some() { self.settings.warm_start_mu } else { self.settings.mu_init };
        self.barrier.tau = self.settings.tau_min.max(1.0 - self.barrier.mu);
        self.restoration.active = false;
        self.newton.delta_w_last = 0.0;
        self.newton.last_delta_w = 0.0;
        self.barrier.force_mu_update = false;
        self.ls.tiny_steps = 0;

        // Slacks.
        for i in 0..m {
            self.vars.cur.s[i] = if self.bounds.row_free[i] {
                self.values.g[i]
            } else if self.bounds.row_eq[i] {
                self.bounds.gl[i]
            } else {
                let lo = if self.bounds.has_gl[i] { self.bounds.gl[i] } else { f64::NEG_INFINITY };
                let hi = if self.bounds.has_gu[i] { self.bounds.gu[i] } else { f64::INFINITY };
                push_into(self.values.g[i], lo, hi, k1, k2)
            };
        }

        // Multipliers.
        let a = self.ev.obj_scale;
        let it = &mut self.vars.cur;
        match warm {
            None => {
                for j in 0..n {
                    it.zl[j] = if self.bounds.has_xl[j] { 1.0 } else { 0.0 };
                    it.zu[j] = if self.bounds.has_xu[j] { 1.0 } else { 0.0 };
                }
                for i in 0..m {
                    let ineq = !self.bounds.row_eq[i] && !self.bounds.row_free[i];
                    it.vl[i] = if ineq && self.bounds.has_gl[i] { 1.0 } else { 0.0 };
                    it.vu[i] = if ineq && self.bounds.has_gu[i] { 1.0 } else { 0.0 };
                    it.lam[i] = 0.0;
                }
            }
            Some(sol) => {
                let push = self.settings.warm_start_mult_push;
                for j in 0..n {
                    it.zl[j] = if self.bounds.has_xl[j] { (sol.z_l[j] * a).max(push) } else { 0.0 };
                    it.zu[j] = if self.bounds.has_xu[j] { (sol.z_u[j] * a).max(push) } else { 0.0 };
                }
                // NaN propagates through the sum: one addition per row tells
                // whether any row lacks an estimate.
                let mut probe = 0.0f64;
                for i in 0..m {
                    let l = if self.bounds.row_free[i] { 0.0 } else { sol.lambda[i] * a / self.ev.con_scale[i] };
                    it.lam[i] = if l.is_finite() { l } else { 0.0 };
                    probe += l;
                    let ineq = !self.bounds.row_eq[i] && !self.bounds.row_free[i];
                    it.vl[i] = if ineq && self.bounds.has_gl[i] { (-it.lam[i]).max(push) } else { 0.0 };
                    it.vu[i] = if ineq && self.bounds.has_gu[i] { it.lam[i].max(push) } else { 0.0 };
                }
                // Rows without an estimate (NaN λ, e.g. rows added since the
                // previous solve): slack and multiplier on the central path
                // (a second pass only when there may be such rows, which
                // keeps the common warm start as cheap as before).
                if !probe.is_finite() {
                    for i in 0..m {
                        if sol.lambda[i].is_nan() && !self.bounds.row_eq[i] && !self.bounds.row_free[i] {
                            let lo = self.bounds.has_gl[i].then_some(self.bounds.gl[i]);
                            let hi = self.bounds.has_gu[i].then_some(self.bounds.gu[i]);
                            (it.s[i], it.vl[i], it.vu[i]) =
                                central_row_start(self.values.g[i], lo, hi, self.barrier.mu);
                        }
                    }
                }
            }
        }
        for i in 0..m {
            self.vars.cur.p[i] = 0.0;
            self.vars.cur.nn[i] = 0.0;
            self.vars.cur.zp[i] = 0.0;
            self.vars.cur.zn[i] = 0.0;
        }
        if warm.is_none() && self.settings.least_squares_init {
            self.least_squares_multipliers();
        }
        // Elastic variables: closed-form initialisation (elastic.rs).
        let (_, rho) = self.sigma_rho(false);
        let mu = self.barrier.mu;
        self.init_elastic_rows(rho, mu, false);

        self.ls.filter.clear();
        self.update_residuals();
        self.ls.theta_max = 1e4 * self.values.theta.max(1.0);
        self.ls.theta_min = 1e-4 * self.values.theta.max(1.0);
        debug_assert!(norm_inf(&self.vars.cur.x).is_finite());
        Ok(())
    }
}
