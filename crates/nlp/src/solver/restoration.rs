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

use super::Solver;
use crate::filter::Filter;
use crate::iterate::norm_inf;
use crate::NlpProblem;

/// The state of the restoration phase.
pub(crate) struct Restoration {
    /// The iteration is solving the restoration problem.
    pub active: bool,
    /// Weight ζ = √μ of the proximal term, its reference point x_R and
    /// scaling D_R.
    pub zeta: f64,
    pub xr: Vec<f64>,
    pub dr: Vec<f64>,
    /// The original problem's filter, μ, θ_min and θ_max, saved on entry.
    pub saved_filter: Filter,
    pub saved_mu: f64,
    pub saved_theta_min: f64,
    pub saved_theta_max: f64,
    /// θ of the original problem when restoration started.
    pub theta_entry: f64,
    /// Restoration iterations in this call.
    pub iters: usize,
}

impl Restoration {
    /// Inactive, with storage for `n` variables and a filter of
    /// `filter_capacity` entries.
    pub fn new(n: usize, filter_capacity: usize) -> Self {
        Self {
            active: false,
            zeta: 0.0,
            xr: vec![0.0; n],
            dr: vec![0.0; n],
            saved_filter: Filter::with_capacity(filter_capacity),
            saved_mu: 0.0,
            saved_theta_min: 0.0,
            saved_theta_max: 0.0,
            theta_entry: 0.0,
            iters: 0,
        }
    }
}

const KAPPA_RESTO: f64 = 0.9;

impl Solver {
    pub(crate) fn enter_restoration<P: NlpProblem + ?Sized>(&mut self, _prob: &mut P) {
        let theta = self.values.theta;
        let phi = self.phi_of(&self.vars.cur, self.values.f, self.barrier.mu, false);
        // Augment the original filter with the current point so restoration
        // has to leave it.
        self.ls.filter.add((1.0 - 1e-5) * theta, phi - 1e-8 * theta);
        std::mem::swap(&mut self.ls.filter, &mut self.restoration.saved_filter);
        self.ls.filter.clear();
        self.restoration.saved_mu = self.barrier.mu;
        self.restoration.saved_theta_min = self.ls.theta_min;
        self.restoration.saved_theta_max = self.ls.theta_max;
        self.restoration.theta_entry = theta;
        self.restoration.xr.copy_from_slice(&self.vars.cur.x);
        for j in 0..self.n {
            self.restoration.dr[j] = 1.0 / self.vars.cur.x[j].abs().max(1.0);
        }
        self.restoration.zeta = self.barrier.mu.sqrt();
        let cmax = (0..self.m)
            .filter(|&i| !self.bounds.row_free[i])
            .map(|i| (self.values.g[i] - self.vars.cur.s[i]).abs())
            .fold(0.0f64, f64::max);
        let mu_r = self.barrier.mu.max(cmax);
        self.restoration.active = true;
        self.barrier.mu = mu_r;
        self.barrier.tau = self.settings.tau_min.max(1.0 - mu_r);
        let rho = self.settings.restoration_penalty;
        self.init_elastic_rows(rho, mu_r, true);
        let it = &mut self.vars.cur;
        it.lam.iter_mut().for_each(|l| *l = 0.0);
        for z in it.zl.iter_mut().chain(it.zu.iter_mut()).chain(it.vl.iter_mut()).chain(it.vu.iter_mut()) {
            *z = z.min(rho);
        }
        self.newton.delta_w_last = 0.0;
        self.update_residuals();
        self.ls.theta_max = 1e4 * self.values.theta.max(1.0);
        self.ls.theta_min = 1e-4 * self.values.theta.max(1.0);
    }

    /// After an accepted restoration step: return to the original problem if
    /// the point is acceptable to the original filter.
    pub(crate) fn check_restoration_exit<P: NlpProblem + ?Sized>(&mut self, prob: &mut P) {
        let theta_o = self.theta_of(&self.values.g, &self.vars.cur, false);
        if theta_o > KAPPA_RESTO * self.restoration.theta_entry || theta_o > self.restoration.saved_theta_max {
            return;
        }
        self.values.f = self.ev.objective(prob, &self.vars.cur.x);
        self.values.f_valid = true;
        let phi_o = self.phi_of(&self.vars.cur, self.values.f, self.restoration.saved_mu, false);
        if !phi_o.is_finite() || !self.restoration.saved_filter.acceptable(theta_o, phi_o) {
            return;
        }
        self.exit_restoration(prob);
    }

    /// Switches back to the original problem at the current point.
    pub(crate) fn exit_restoration<P: NlpProblem + ?Sized>(&mut self, prob: &mut P) {
        if !self.values.f_valid {
            self.values.f = self.ev.objective(prob, &self.vars.cur.x);
            self.values.f_valid = true;
        }
        self.restoration.active = false;
        std::mem::swap(&mut self.ls.filter, &mut self.restoration.saved_filter);
        self.barrier.mu = self.restoration.saved_mu;
        self.barrier.tau = self.settings.tau_min.max(1.0 - self.barrier.mu);
        self.ls.theta_min = self.restoration.saved_theta_min;
        self.ls.theta_max = self.restoration.saved_theta_max;
        self.newton.delta_w_last = 0.0;
        // Elastic rows keep their p, n; the others drop the restoration ones.
        let mu = self.barrier.mu;
        for i in 0..self.m {
            if self.has_pn_in(i, false) {
                self.vars.cur.zp[i] = mu / self.vars.cur.p[i];
                self.vars.cur.zn[i] = mu / self.vars.cur.nn[i];
            } else {
                self.vars.cur.p[i] = 0.0;
                self.vars.cur.nn[i] = 0.0;
                self.vars.cur.zp[i] = 0.0;
                self.vars.cur.zn[i] = 0.0;
            }
        }
        // Reset overly large bound multipliers (IPOPT bound_mult_reset_threshold).
        let it = &mut self.vars.cur;
        let zmax = norm_inf(&it.zl).max(norm_inf(&it.zu)).max(norm_inf(&it.vl)).max(norm_inf(&it.vu));
        if zmax > 1e3 {
            for j in 0..self.n {
                if self.bounds.has_xl[j] {
                    it.zl[j] = 1.0;
                }
                if self.bounds.has_xu[j] {
                    it.zu[j] = 1.0;
                }
            }
            for i in 0..self.m {
                if !self.bounds.row_eq[i] && !self.bounds.row_free[i] {
                    if self.bounds.has_gl[i] {
                        it.vl[i] = 1.0;
                    }
                    if self.bounds.has_gu[i] {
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
