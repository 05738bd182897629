//! Filter line search with second-order corrections (Wächter & Biegler 2006,
//! Algorithm A, steps A-4 … A-8).

use crate::iterate::{axpy_into, Iterate};
use crate::solver::{Solver, Step, KAPPA_D};
use crate::NlpProblem;

const GAMMA_THETA: f64 = 1e-5;
const GAMMA_PHI: f64 = 1e-8;
const DELTA: f64 = 1.0;
const S_THETA: f64 = 1.1;
const S_PHI: f64 = 2.3;
const ETA_PHI: f64 = 1e-8;
const GAMMA_ALPHA: f64 = 0.05;
const KAPPA_SOC: f64 = 0.99;

/// Result of the acceptance test of a trial point.
enum Accept {
    No,
    /// Accepted; `true` if the filter must be augmented (h-type iteration).
    Yes(bool),
}

impl Solver {
    /// Barrier function φ of iterate `it` with (scaled) objective value `f`
    /// for phase `resto` and barrier parameter `mu`.
    pub(crate) fn phi_of(&self, it: &Iterate, f: f64, mu: f64, resto: bool) -> f64 {
        let (sigma, rho) = self.sigma_rho(resto);
        let mut phi = if sigma != 0.0 { sigma * f } else { 0.0 };
        let mut bar = 0.0;
        let mut damp = 0.0;
        for j in 0..self.n {
            if self.fixed[j] {
                continue;
            }
            let (l, u) = (self.has_xl[j], self.has_xu[j]);
            if l {
                let d = it.x[j] - self.xl[j];
                bar += d.ln();
                if !u {
                    damp += d;
                }
            }
            if u {
                let d = self.xu[j] - it.x[j];
                bar += d.ln();
                if !l {
                    damp += d;
                }
            }
            if resto {
                let t = self.dr[j] * (it.x[j] - self.xr[j]);
                phi += 0.5 * self.zeta * t * t;
            }
        }
        for i in 0..self.m {
            if self.row_free[i] {
                continue;
            }
            if self.is_ineq(i) {
                let (l, u) = (self.has_gl[i], self.has_gu[i]);
                if l {
                    let d = it.s[i] - self.gl[i];
                    bar += d.ln();
                    if !u {
                        damp += d;
                    }
                }
                if u {
                    let d = self.gu[i] - it.s[i];
                    bar += d.ln();
                    if !l {
                        damp += d;
                    }
                }
            }
            if self.has_pn_in(i, resto) {
                phi += rho * (it.p[i] + it.nn[i]);
                bar += it.p[i].ln() + it.nn[i].ln();
            }
        }
        phi - mu * bar + KAPPA_D * mu * damp
    }

    /// Directional derivative ∇φᵀd of the current phase's barrier function
    /// at the current iterate along `self.dir`.
    fn dphi(&self) -> f64 {
        let (sigma, rho) = self.sigma_rho(self.resto);
        let (it, d, mu) = (&self.cur, &self.dir, self.mu);
        let mut v = 0.0;
        for j in 0..self.n {
            if self.fixed[j] {
                continue;
            }
            let mut gj = sigma * self.grad[j] + self.barrier_grad_x(j, it, mu);
            if self.resto {
                gj += self.zeta * self.dr[j] * self.dr[j] * (it.x[j] - self.xr[j]);
            }
            v += gj * d.x[j];
        }
        for i in 0..self.m {
            if self.is_ineq(i) {
                v += self.barrier_grad_s(i, it, mu) * d.s[i];
            }
            if self.has_pn(i) {
                v += (rho - mu / it.p[i]) * d.p[i] + (rho - mu / it.nn[i]) * d.nn[i];
            }
        }
        v
    }

    /// Largest α ∈ (0, 1] keeping all primal slacks above (1 − τ)× their
    /// current values (fraction-to-the-boundary rule).
    pub(crate) fn ftb_primal(&self, d: &Iterate) -> f64 {
        let (it, tau) = (&self.cur, self.tau);
        let mut a = 1.0f64;
        let mut lim = |slack: f64, ds: f64| {
            if ds < 0.0 {
                a = a.min(-tau * slack / ds);
            }
        };
        for j in 0..self.n {
            if self.has_xl[j] {
                lim(it.x[j] - self.xl[j], d.x[j]);
            }
            if self.has_xu[j] {
                lim(self.xu[j] - it.x[j], -d.x[j]);
            }
        }
        for i in 0..self.m {
            if self.is_ineq(i) {
                if self.has_gl[i] {
                    lim(it.s[i] - self.gl[i], d.s[i]);
                }
                if self.has_gu[i] {
                    lim(self.gu[i] - it.s[i], -d.s[i]);
                }
            }
            if self.has_pn(i) {
                lim(it.p[i], d.p[i]);
                lim(it.nn[i], d.nn[i]);
            }
        }
        a
    }

    /// Fraction-to-the-boundary step for the bound multipliers.
    pub(crate) fn ftb_dual(&self, d: &Iterate) -> f64 {
        let (it, tau) = (&self.cur, self.tau);
        let mut a = 1.0f64;
        let mut lim = |z: f64, dz: f64| {
            if dz < 0.0 {
                a = a.min(-tau * z / dz);
            }
        };
        for j in 0..self.n {
            if self.has_xl[j] {
                lim(it.zl[j], d.zl[j]);
            }
            if self.has_xu[j] {
                lim(it.zu[j], d.zu[j]);
            }
        }
        for i in 0..self.m {
            if self.is_ineq(i) {
                if self.has_gl[i] {
                    lim(it.vl[i], d.vl[i]);
                }
                if self.has_gu[i] {
                    lim(it.vu[i], d.vu[i]);
                }
            }
            if self.has_pn(i) {
                lim(it.zp[i], d.zp[i]);
                lim(it.zn[i], d.zn[i]);
            }
        }
        a
    }

    /// Sets the primal part of `self.trial` to `cur + alpha * d`, evaluates
    /// f (normal phase only) and g there. Returns false on non-finite values.
    fn make_trial<P: NlpProblem + ?Sized>(&mut self, prob: &mut P, alpha: f64, soc: bool) -> bool {
        {
            let d = if soc { &self.dir_soc } else { &self.dir };
            axpy_into(&mut self.trial.x, &self.cur.x, alpha, &d.x);
            axpy_into(&mut self.trial.s, &self.cur.s, alpha, &d.s);
            axpy_into(&mut self.trial.p, &self.cur.p, alpha, &d.p);
            axpy_into(&mut self.trial.nn, &self.cur.nn, alpha, &d.nn);
        }
        for j in 0..self.n {
            if self.fixed[j] {
                self.trial.x[j] = self.cur.x[j];
            }
        }
        if !self.resto {
            self.f_t = self.ev.objective(prob, &self.trial.x);
            if !self.f_t.is_finite() {
                return false;
            }
        }
        self.ev.constraints(prob, &self.trial.x, &mut self.g_t);
        for i in 0..self.m {
            if !self.g_t[i].is_finite() {
                return false;
            }
            if self.row_free[i] {
                self.trial.s[i] = self.g_t[i];
            }
        }
        true
    }

    fn acceptance(&self, theta: f64, phi: f64, dphi: f64, alpha: f64, theta_t: f64, phi_t: f64) -> Accept {
        if !(theta_t <= self.theta_max) || !phi_t.is_finite() {
            return Accept::No;
        }
        if !self.filter.acceptable(theta_t, phi_t) {
            return Accept::No;
        }
        let switching = dphi < 0.0 && alpha * (-dphi).powf(S_PHI) > DELTA * theta.powf(S_THETA);
        if switching && theta <= self.theta_min {
            // f-type iteration: Armijo condition on φ.
            let slack = 10.0 * f64::EPSILON * phi.abs();
            if phi_t - phi <= ETA_PHI * alpha * dphi + slack {
                Accept::Yes(false)
            } else {
                Accept::No
            }
        } else if theta_t <= (1.0 - GAMMA_THETA) * theta || phi_t <= phi - GAMMA_PHI * theta {
            Accept::Yes(true)
        } else {
            Accept::No
        }
    }

    /// Trial point θ and φ.
    fn trial_measures(&self) -> (f64, f64) {
        let theta_t = self.theta_of(&self.g_t, &self.trial, self.resto);
        let phi_t = self.phi_of(&self.trial, self.f_t, self.mu, self.resto);
        (theta_t, phi_t)
    }

    /// Backtracking filter line search along `self.dir` (with second-order
    /// corrections). On success the current iterate is updated and the
    /// derivatives are evaluated at the new point.
    pub(crate) fn line_search<P: NlpProblem + ?Sized>(&mut self, prob: &mut P) -> Step {
        let theta = self.theta;
        let f_cur = if self.resto { 0.0 } else { self.f };
        let phi = self.phi_of(&self.cur, f_cur, self.mu, self.resto);
        let dphi = self.dphi();
        let alpha_max = self.ftb_primal(&self.dir);
        let alpha_z = self.ftb_dual(&self.dir);

        // Tiny step: accept without line search, then decrease μ.
        let mut tiny = true;
        for j in 0..self.n {
            if (alpha_max * self.dir.x[j]).abs() > 10.0 * f64::EPSILON * (1.0 + self.cur.x[j].abs()) {
                tiny = false;
                break;
            }
        }
        if tiny && theta <= 1e-4 {
            if self.make_trial(prob, alpha_max, false) {
                self.tiny_steps += 1;
                self.force_mu_update = true;
                self.accept(prob, alpha_max, alpha_z, false, None, theta, phi);
                return Step::Accepted;
            }
        } else {
            self.tiny_steps = 0;
        }

        let alpha_min = if dphi < 0.0 {
            let a = GAMMA_THETA.min(GAMMA_PHI * theta / -dphi);
            if theta <= self.theta_min {
                GAMMA_ALPHA * a.min(DELTA * theta.powf(S_THETA) / (-dphi).powf(S_PHI))
            } else {
                GAMMA_ALPHA * a
            }
        } else {
            GAMMA_ALPHA * GAMMA_THETA
        }
        .max(1e-16);

        let mut alpha = alpha_max;
        let mut first = true;
        loop {
            if self.make_trial(prob, alpha, false) {
                let (theta_t, phi_t) = self.trial_measures();
                if let Accept::Yes(aug) = self.acceptance(theta, phi, dphi, alpha, theta_t, phi_t) {
                    self.accept(prob, alpha, alpha_z, false, Some(aug), theta, phi);
                    return Step::Accepted;
                }
                if first
                    && self.settings.second_order_correction
                    && self.m > 0
                    && theta_t >= theta
                    && self.try_soc(prob, alpha, theta, phi, dphi, theta_t)
                {
                    return Step::Accepted;
                }
            }
            first = false;
            alpha *= 0.5;
            if alpha < alpha_min {
                return Step::Failed;
            }
        }
    }

    /// Second-order corrections (Algorithm A, A-5.5 … ).
    #[allow(clippy::too_many_arguments)]
    fn try_soc<P: NlpProblem + ?Sized>(
        &mut self,
        prob: &mut P,
        alpha: f64,
        theta: f64,
        phi: f64,
        dphi: f64,
        theta_t0: f64,
    ) -> bool {
        let mut alpha_soc = alpha;
        let mut theta_old = theta_t0;
        // c_soc = α c(x_k) + c(x_trial)
        for i in 0..self.m {
            let ct = self.residual_row(i, &self.g_t, &self.trial, self.resto);
            self.c_soc[i] = alpha_soc * self.c[i] + ct;
        }
        for _ in 0..self.settings.max_soc {
            self.solve_direction(true);
            alpha_soc = self.ftb_primal(&self.dir_soc);
            if !self.make_trial(prob, alpha_soc, true) {
                return false;
            }
            let (theta_t, phi_t) = self.trial_measures();
            if let Accept::Yes(aug) = self.acceptance(theta, phi, dphi, alpha, theta_t, phi_t) {
                let az = self.ftb_dual(&self.dir_soc);
                self.accept(prob, alpha_soc, az, true, Some(aug), theta, phi);
                return true;
            }
            if theta_t > KAPPA_SOC * theta_old {
                return false;
            }
            theta_old = theta_t;
            for i in 0..self.m {
                let ct = self.residual_row(i, &self.g_t, &self.trial, self.resto);
                self.c_soc[i] = alpha_soc * self.c_soc[i] + ct;
            }
        }
        false
    }

    /// Moves to the trial point: primal from `self.trial`, λ with the primal
    /// step, bound multipliers with `alpha_z`; evaluates ∇f and J.
    #[allow(clippy::too_many_arguments)]
    fn accept<P: NlpProblem + ?Sized>(
        &mut self,
        prob: &mut P,
        alpha: f64,
        alpha_z: f64,
        soc: bool,
        augment: Option<bool>,
        theta: f64,
        phi: f64,
    ) {
        self.last_alpha = (alpha, alpha_z);
        if augment == Some(true) {
            self.filter.add((1.0 - GAMMA_THETA) * theta, phi - GAMMA_PHI * theta);
        }
        std::mem::swap(&mut self.cur.x, &mut self.trial.x);
        std::mem::swap(&mut self.cur.s, &mut self.trial.s);
        std::mem::swap(&mut self.cur.p, &mut self.trial.p);
        std::mem::swap(&mut self.cur.nn, &mut self.trial.nn);
        std::mem::swap(&mut self.g, &mut self.g_t);
        {
            let d = if soc { &self.dir_soc } else { &self.dir };
            let it = &mut self.cur;
            for (l, dl) in it.lam.iter_mut().zip(&d.lam) {
                *l += alpha * dl;
            }
            let upd = |z: &mut [f64], dz: &[f64]| {
                for (z, dz) in z.iter_mut().zip(dz) {
                    *z += alpha_z * dz;
                }
            };
            upd(&mut it.zl, &d.zl);
            upd(&mut it.zu, &d.zu);
            upd(&mut it.vl, &d.vl);
            upd(&mut it.vu, &d.vu);
            upd(&mut it.zp, &d.zp);
            upd(&mut it.zn, &d.zn);
        }
        if self.resto {
            self.f_valid = false;
        } else {
            self.f = self.f_t;
            self.f_valid = true;
        }
        self.ev.gradient(prob, &self.cur.x, &mut self.grad);
        self.ev.jacobian(prob, &self.cur.x, &mut self.jac);
        self.clip_multipliers();
    }
}
