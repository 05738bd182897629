//! Feasibility restoration phase (Wächter & Biegler 2006, §3.3).
//!
//! When the filter line search cannot find an acceptable step, the solver
//! switches to the restoration problem
//!
//! ```text
//!   min  ρ_R Σ (p_i + n_i) + ζ/2 ‖D_R (x − x_R)‖²
//!   s.t. g(x) − s − p + n = 0,  bounds on x and s,  p, n >= 0
//! ```
//!
//! with `x_R` the point where restoration started, `ζ = √μ`,
//! `D_R = diag(min(1, 1/|x_R|))`. It is solved by the *same* interior-point
//! iteration and the *same* KKT pattern (the elastic variables are
//! eliminated into the diagonal of the constraint block, see `elastic.rs`),
//! with its own filter and barrier parameter `μ_R = max(μ, ‖c‖∞)`.
//! Restoration ends as soon as the point is acceptable to the original
//! filter and the violation has dropped to `0.9 θ_R`. If instead the
//! restoration problem converges at a point that is not feasible, the
//! problem is declared locally infeasible.

use crate::iterate::norm_inf;
use crate::solver::Solver;
use crate::NlpProblem;

const KAPPA_RESTO: f64 = 0.9;

impl Solver {
    pub(crate) fn enter_restoration<P: NlpProblem + ?Sized>(&mut self, _prob: &mut P) {
        let theta = self.theta;
        let phi = self.phi_of(&self.cur, self.f, self.mu, false);
        // Augment the original filter with the current point so restoration
        // has to leave it.
        self.filter.add((1.0 - 1e-5) * theta, phi - 1e-8 * theta);
        std::mem::swap(&mut self.filter, &mut self.filter_saved);
        self.filter.clear();
        self.saved_mu = self.mu;
        self.saved_theta_min = self.theta_min;
        self.saved_theta_max = self.theta_max;
        self.resto_theta_entry = theta;
        self.xr.copy_from_slice(&self.cur.x);
        for j in 0..self.n {
            self.dr[j] = 1.0 / self.cur.x[j].abs().max(1.0);
        }
        self.zeta = self.mu.sqrt();
        let cmax = (0..self.m)
            .filter(|&i| !self.row_free[i])
            .map(|i| (self.g[i] - self.cur.s[i]).abs())
            .fold(0.0f64, f64::max);
        let mu_r = self.mu.max(cmax);
        self.resto = true;
        self.mu = mu_r;
        self.tau = self.settings.tau_min.max(1.0 - mu_r);
        let rho = self.settings.restoration_penalty;
        self.init_elastic_rows(rho, mu_r, true);
        let it = &mut self.cur;
        it.lam.iter_mut().for_each(|l| *l = 0.0);
        for z in it.zl.iter_mut().chain(it.zu.iter_mut()).chain(it.vl.iter_mut()).chain(it.vu.iter_mut()) {
            *z = z.min(rho);
        }
        self.delta_w_last = 0.0;
        self.update_residuals();
        self.theta_max = 1e4 * self.theta.max(1.0);
        self.theta_min = 1e-4 * self.theta.max(1.0);
    }

    /// After an accepted restoration step: return to the original problem if
    /// the point is acceptable to the original filter.
    pub(crate) fn check_restoration_exit<P: NlpProblem + ?Sized>(&mut self, prob: &mut P) {
        let theta_o = self.theta_of(&self.g, &self.cur, false);
        if theta_o > KAPPA_RESTO * self.resto_theta_entry || theta_o > self.saved_theta_max {
            return;
        }
        self.f = self.ev.objective(prob, &self.cur.x);
        self.f_valid = true;
        let phi_o = self.phi_of(&self.cur, self.f, self.saved_mu, false);
        if !phi_o.is_finite() || !self.filter_saved.acceptable(theta_o, phi_o) {
            return;
        }
        self.exit_restoration(prob);
    }

    /// Switches back to the original problem at the current point.
    pub(crate) fn exit_restoration<P: NlpProblem + ?Sized>(&mut self, prob: &mut P) {
        if !self.f_valid {
            self.f = self.ev.objective(prob, &self.cur.x);
            self.f_valid = true;
        }
        self.resto = false;
        std::mem::swap(&mut self.filter, &mut self.filter_saved);
        self.mu = self.saved_mu;
        self.tau = self.settings.tau_min.max(1.0 - self.mu);
        self.theta_min = self.saved_theta_min;
        self.theta_max = self.saved_theta_max;
        self.delta_w_last = 0.0;
        // Elastic rows keep their p, n; the others drop the restoration ones.
        let mu = self.mu;
        for i in 0..self.m {
            if self.has_pn_in(i, false) {
                self.cur.zp[i] = mu / self.cur.p[i];
                self.cur.zn[i] = mu / self.cur.nn[i];
            } else {
                self.cur.p[i] = 0.0;
                self.cur.nn[i] = 0.0;
                self.cur.zp[i] = 0.0;
                self.cur.zn[i] = 0.0;
            }
        }
        // Reset overly large bound multipliers (IPOPT bound_mult_reset_threshold).
        let it = &mut self.cur;
        let zmax = norm_inf(&it.zl).max(norm_inf(&it.zu)).max(norm_inf(&it.vl)).max(norm_inf(&it.vu));
        if zmax > 1e3 {
            for j in 0..self.n {
                if self.has_xl[j] {
                    it.zl[j] = 1.0;
                }
                if self.has_xu[j] {
                    it.zu[j] = 1.0;
                }
            }
            for i in 0..self.m {
                if !self.row_eq[i] && !self.row_free[i] {
                    if self.has_gl[i] {
                        it.vl[i] = 1.0;
                    }
                    if self.has_gu[i] {
                        it.vu[i] = 1.0;
                    }
                }
            }
        }
        self.least_squares_multipliers();
        self.clip_multipliers();
        self.update_residuals();
    }
}
