//! Filter line search with second-order corrections (Wächter & Biegler 2006,
//! Algorithm A, steps A-4 … A-8).

use super::barrier::{barrier_grad, KAPPA_D};
use super::Solver;
use crate::filter::Filter;
use crate::iterate::{axpy_into, Iterate};
use crate::NlpProblem;

/// Outcome of one line search.
pub(crate) enum Step {
    /// A trial point was accepted and is the new iterate.
    Accepted,
    /// No acceptable step: the caller enters the restoration phase.
    Failed,
}

/// The filter and the state of the line search between iterations.
pub(crate) struct LineSearchState {
    /// The filter of the current phase (preallocated).
    pub filter: Filter,
    /// Switching-condition threshold θ_min and filter ceiling θ_max.
    pub theta_min: f64,
    pub theta_max: f64,
    /// Consecutive tiny steps (three end the solve).
    pub tiny_steps: usize,
    /// Step sizes of the last accepted step (primal, bound multipliers), for the log.
    pub last_alpha: (f64, f64),
}

impl LineSearchState {
    /// An empty filter with room for `filter_capacity` entries.
    pub fn new(filter_capacity: usize) -> Self {
        Self {
            filter: Filter::with_capacity(filter_capacity),
            theta_min: 0.0,
            theta_max: 0.0,
            tiny_steps: 0,
            last_alpha: (0.0, 0.0),
        }
    }
}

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

/// Σ ln d_k over the barrier terms of φ with a single `ln`: every positive
/// normal d_k = 2^e · m (m ∈ [1, 2)) adds e to an exact integer exponent sum
/// and multiplies m into a running product kept in [1, 2) by exact halvings,
/// so the product can neither overflow nor underflow, and
/// Σ ln d_k = ln(Π m) + (Σ e) ln 2. One libm `ln` per term was most of φ's
/// cost (hundreds of terms, φ evaluated at every iterate and trial point).
/// The result differs from the term-wise sum by rounding only: the product
/// carries a relative error of about k·ε for k factors, i.e. an absolute
/// error of about k·ε in the sum, the same order as the k roundings of the
/// term-wise sum. Zero, negative, subnormal and non-finite terms take the
/// term-wise `ln` (so −∞ / NaN propagate exactly as before).
struct LogSum {
    mant: f64,
    exp: i64,
    rest: f64,
}

impl LogSum {
    #[inline]
    fn new() -> Self {
        LogSum { mant: 1.0, exp: 0, rest: 0.0 }
    }
    #[inline]
    fn add(&mut self, d: f64) {
        const MANT_BITS: u64 = (1 << 52) - 1;
        const ONE_BITS: u64 = 0x3ff << 52;
        let b = d.to_bits();
        // Biased exponent with the sign bit on top: 1..=0x7fe exactly for
        // positive normal finite d.
        let be = b >> 52;
        if be.wrapping_sub(1) < 0x7fe {
            self.exp += be as i64 - 1023;
            self.mant *= f64::from_bits((b & MANT_BITS) | ONE_BITS);
            if self.mant >= 2.0 {
                self.mant *= 0.5;
                self.exp += 1;
            }
        } else {
            self.rest += d.ln();
        }
    }
    #[inline]
    fn value(&self) -> f64 {
        self.mant.ln() + self.exp as f64 * std::f64::consts::LN_2 + self.rest
    }
}

impl Solver {
    /// Barrier function φ of iterate `it` with (scaled) objective value `f`
    /// for phase `resto` and barrier parameter `mu`.
    pub(crate) fn phi_of(&self, it: &Iterate, f: f64, mu: f64, resto: bool) -> f64 {
        let (sigma, rho) = self.sigma_rho(resto);
        let mut phi = if sigma != 0.0 { sigma * f } else { 0.0 };
        let mut bar = LogSum::new();
        let mut damp = 0.0;
        // Every array re-sliced to its exact length first so the loops run
        // without bounds checks (they were a third of φ's cost). The terms
        // are accumulated in the same order as the plain loops: φ gets the
        // restoration terms over j, then the ρ terms over i; `bar` and
        // `damp` are separate sums.
        let n = self.n;
        let (fixed, hxl, hxu) = (&self.bounds.fixed[..n], &self.bounds.has_xl[..n], &self.bounds.has_xu[..n]);
        let (x, xl, xu) = (&it.x[..n], &self.bounds.xl[..n], &self.bounds.xu[..n]);
        for j in 0..n {
            if fixed[j] {
                continue;
            }
            let (l, u) = (hxl[j], hxu[j]);
            if l {
                let d = x[j] - xl[j];
                bar.add(d);
                if !u {
                    damp += d;
                }
            }
            if u {
                let d = xu[j] - x[j];
                bar.add(d);
                if !l {
                    damp += d;
                }
            }
        }
        if resto {
            let (dr, xr) = (&self.restoration.dr[..n], &self.restoration.xr[..n]);
            for j in 0..n {
                if !fixed[j] {
                    let t = dr[j] * (x[j] - xr[j]);
                    phi += 0.5 * self.restoration.zeta * t * t;
                }
            }
        }
        let m = self.m;
        let (free, eq, elastic) = (&self.bounds.row_free[..m], &self.bounds.row_eq[..m], &self.bounds.row_elastic[..m]);
        let (hgl, hgu, gl, gu) =
            (&self.bounds.has_gl[..m], &self.bounds.has_gu[..m], &self.bounds.gl[..m], &self.bounds.gu[..m]);
        let (s, pp, nn) = (&it.s[..m], &it.p[..m], &it.nn[..m]);
        for i in 0..m {
            // As `row_free`, `is_ineq` and `has_pn_in`.
            if free[i] {
                continue;
            }
            if !eq[i] {
                let (l, u) = (hgl[i], hgu[i]);
                if l {
                    let d = s[i] - gl[i];
                    bar.add(d);
                    if !u {
                        damp += d;
                    }
                }
                if u {
                    let d = gu[i] - s[i];
                    bar.add(d);
                    if !l {
                        damp += d;
                    }
                }
            }
            if resto || elastic[i] {
                phi += rho * (pp[i] + nn[i]);
                bar.add(pp[i]);
                bar.add(nn[i]);
            }
        }
        phi - mu * bar.value() + KAPPA_D * mu * damp
    }

    /// Directional derivative ∇φᵀd of the current phase's barrier function
    /// at the current iterate along `self.vars.dir`.
    ///
    /// The arrays are re-sliced to their lengths first (no bounds checks)
    /// and the barrier gradients come from the always-inlined
    /// [`barrier_grad`] (the methods `barrier_grad_x` / `barrier_grad_s`
    /// were not inlined here: a call per term).
    fn dphi(&self) -> f64 {
        let (sigma, rho) = self.sigma_rho(self.restoration.active);
        let (it, d, mu) = (&self.vars.cur, &self.vars.dir, self.barrier.mu);
        let n = self.n;
        let (fixed, hxl, hxu, xl, xu) = (
            &self.bounds.fixed[..n],
            &self.bounds.has_xl[..n],
            &self.bounds.has_xu[..n],
            &self.bounds.xl[..n],
            &self.bounds.xu[..n],
        );
        let (x, dx, grad) = (&it.x[..n], &d.x[..n], &self.values.grad[..n]);
        let mut v = 0.0;
        for j in 0..n {
            if fixed[j] {
                continue;
            }
            let b = barrier_grad(x[j], xl[j], xu[j], hxl[j], hxu[j], mu);
            let mut gj = sigma * grad[j] + b;
            if self.restoration.active {
                gj += self.restoration.zeta
                    * self.restoration.dr[j]
                    * self.restoration.dr[j]
                    * (x[j] - self.restoration.xr[j]);
            }
            v += gj * dx[j];
        }
        let m = self.m;
        let (free, eq, elastic) = (&self.bounds.row_free[..m], &self.bounds.row_eq[..m], &self.bounds.row_elastic[..m]);
        let (hgl, hgu, gl, gu) =
            (&self.bounds.has_gl[..m], &self.bounds.has_gu[..m], &self.bounds.gl[..m], &self.bounds.gu[..m]);
        let (s, ds) = (&it.s[..m], &d.s[..m]);
        let (p, nn, dp, dnn) = (&it.p[..m], &it.nn[..m], &d.p[..m], &d.nn[..m]);
        for i in 0..m {
            if free[i] {
                continue; // neither is_ineq nor has_pn
            }
            if !eq[i] {
                v += barrier_grad(s[i], gl[i], gu[i], hgl[i], hgu[i], mu) * ds[i];
            }
            if self.restoration.active || elastic[i] {
                v += (rho - mu / p[i]) * dp[i] + (rho - mu / nn[i]) * dnn[i];
            }
        }
        v
    }

    /// Largest α ∈ (0, 1] keeping all primal slacks above (1 − τ)× their
    /// current values (fraction-to-the-boundary rule). Arrays re-sliced to
    /// their lengths (no bounds checks); the same tests in the same order.
    pub(crate) fn ftb_primal(&self, d: &Iterate) -> f64 {
        let (it, tau) = (&self.vars.cur, self.barrier.tau);
        let mut a = 1.0f64;
        let mut lim = |slack: f64, ds: f64| {
            if ds < 0.0 {
                a = a.min(-tau * slack / ds);
            }
        };
        let n = self.n;
        let (hxl, hxu, xl, xu) =
            (&self.bounds.has_xl[..n], &self.bounds.has_xu[..n], &self.bounds.xl[..n], &self.bounds.xu[..n]);
        let (x, dx) = (&it.x[..n], &d.x[..n]);
        for j in 0..n {
            if hxl[j] {
                lim(x[j] - xl[j], dx[j]);
            }
            if hxu[j] {
                lim(xu[j] - x[j], -dx[j]);
            }
        }
        let m = self.m;
        let (free, eq, elastic) = (&self.bounds.row_free[..m], &self.bounds.row_eq[..m], &self.bounds.row_elastic[..m]);
        let (hgl, hgu, gl, gu) =
            (&self.bounds.has_gl[..m], &self.bounds.has_gu[..m], &self.bounds.gl[..m], &self.bounds.gu[..m]);
        let (s, ds) = (&it.s[..m], &d.s[..m]);
        let (p, nn, dp, dnn) = (&it.p[..m], &it.nn[..m], &d.p[..m], &d.nn[..m]);
        for i in 0..m {
            if free[i] {
                continue; // neither is_ineq nor has_pn
            }
            if !eq[i] {
                if hgl[i] {
                    lim(s[i] - gl[i], ds[i]);
                }
                if hgu[i] {
                    lim(gu[i] - s[i], -ds[i]);
                }
            }
            if self.restoration.active || elastic[i] {
                lim(p[i], dp[i]);
                lim(nn[i], dnn[i]);
            }
        }
        a
    }

    /// Fraction-to-the-boundary step for the bound multipliers (arrays
    /// re-sliced as in `ftb_primal`).
    pub(crate) fn ftb_dual(&self, d: &Iterate) -> f64 {
        let (it, tau) = (&self.vars.cur, self.barrier.tau);
        let mut a = 1.0f64;
        let mut lim = |z: f64, dz: f64| {
            if dz < 0.0 {
                a = a.min(-tau * z / dz);
            }
        };
        let n = self.n;
        let (hxl, hxu) = (&self.bounds.has_xl[..n], &self.bounds.has_xu[..n]);
        let (zl, zu, dzl, dzu) = (&it.zl[..n], &it.zu[..n], &d.zl[..n], &d.zu[..n]);
        for j in 0..n {
            if hxl[j] {
                lim(zl[j], dzl[j]);
            }
            if hxu[j] {
                lim(zu[j], dzu[j]);
            }
        }
        let m = self.m;
        let (free, eq, elastic) = (&self.bounds.row_free[..m], &self.bounds.row_eq[..m], &self.bounds.row_elastic[..m]);
        let (hgl, hgu) = (&self.bounds.has_gl[..m], &self.bounds.has_gu[..m]);
        let (vl, vu, dvl, dvu) = (&it.vl[..m], &it.vu[..m], &d.vl[..m], &d.vu[..m]);
        let (zp, zn, dzp, dzn) = (&it.zp[..m], &it.zn[..m], &d.zp[..m], &d.zn[..m]);
        for i in 0..m {
            if free[i] {
                continue; // neither is_ineq nor has_pn
            }
            if !eq[i] {
                if hgl[i] {
                    lim(vl[i], dvl[i]);
                }
                if hgu[i] {
                    lim(vu[i], dvu[i]);
                }
            }
            if self.restoration.active || elastic[i] {
                lim(zp[i], dzp[i]);
                lim(zn[i], dzn[i]);
            }
        }
        a
    }

    /// Sets the primal part of `self.vars.trial` to `cur + alpha * d`, evaluates
    /// f (normal phase only) and g there. Returns false on non-finite values.
    fn make_trial<P: NlpProblem + ?Sized>(&mut self, prob: &mut P, alpha: f64, soc: bool) -> bool {
        {
            let d = if soc { &self.vars.dir_soc } else { &self.vars.dir };
            axpy_into(&mut self.vars.trial.x, &self.vars.cur.x, alpha, &d.x);
            axpy_into(&mut self.vars.trial.s, &self.vars.cur.s, alpha, &d.s);
            axpy_into(&mut self.vars.trial.p, &self.vars.cur.p, alpha, &d.p);
            axpy_into(&mut self.vars.trial.nn, &self.vars.cur.nn, alpha, &d.nn);
        }
        for j in 0..self.n {
            if self.bounds.fixed[j] {
                self.vars.trial.x[j] = self.vars.cur.x[j];
            }
        }
        if !self.restoration.active {
            self.values.f_t = self.ev.objective(prob, &self.vars.trial.x);
            if !self.values.f_t.is_finite() {
                return false;
            }
        }
        self.ev.constraints(prob, &self.vars.trial.x, &mut self.values.g_t);
        for i in 0..self.m {
            if !self.values.g_t[i].is_finite() {
                return false;
            }
            if self.bounds.row_free[i] {
                self.vars.trial.s[i] = self.values.g_t[i];
            }
        }
        true
    }

    fn acceptance(&self, theta: f64, phi: f64, dphi: f64, alpha: f64, theta_t: f64, phi_t: f64) -> Accept {
        if !(theta_t <= self.ls.theta_max) || !phi_t.is_finite() {
            return Accept::No;
        }
        if !self.ls.filter.acceptable(theta_t, phi_t) {
            return Accept::No;
        }
        let switching = dphi < 0.0 && alpha * (-dphi).powf(S_PHI) > DELTA * theta.powf(S_THETA);
        if switching && theta <= self.ls.theta_min {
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

    /// Trial point θ and φ. θ as `theta_of` (the same terms summed the same
    /// way, `residual_row` written out on re-sliced arrays: it was not
    /// inlined, a call per row).
    fn trial_measures(&self) -> (f64, f64) {
        let m = self.m;
        let (free, elastic, resto) =
            (&self.bounds.row_free[..m], &self.bounds.row_elastic[..m], self.restoration.active);
        let (g, it) = (&self.values.g_t[..m], &self.vars.trial);
        let (s, p, nn) = (&it.s[..m], &it.p[..m], &it.nn[..m]);
        let theta_t: f64 = (0..m)
            .map(|i| {
                if free[i] {
                    return 0.0;
                }
                let mut r = g[i] - s[i];
                if resto || elastic[i] {
                    r += nn[i] - p[i];
                }
                r.abs()
            })
            .sum();
        debug_assert_eq!(
            theta_t.to_bits(),
            self.theta_of(&self.values.g_t, &self.vars.trial, self.restoration.active).to_bits()
        );
        let phi_t = self.phi_of(&self.vars.trial, self.values.f_t, self.barrier.mu, self.restoration.active);
        (theta_t, phi_t)
    }

    /// Backtracking filter line search along `self.vars.dir` (with second-order
    /// corrections). On success the current iterate is updated and the
    /// derivatives are evaluated at the new point.
    pub(crate) fn line_search<P: NlpProblem + ?Sized>(&mut self, prob: &mut P) -> Step {
        let theta = self.values.theta;
        let f_cur = if self.restoration.active { 0.0 } else { self.values.f };
        let phi = self.phi_of(&self.vars.cur, f_cur, self.barrier.mu, self.restoration.active);
        let dphi = self.dphi();
        let alpha_max = self.ftb_primal(&self.vars.dir);
        let alpha_z = self.ftb_dual(&self.vars.dir);

        // Tiny step: accept without line search, then decrease μ.
        let mut tiny = true;
        for j in 0..self.n {
            if (alpha_max * self.vars.dir.x[j]).abs() > 10.0 * f64::EPSILON * (1.0 + self.vars.cur.x[j].abs()) {
                tiny = false;
                break;
            }
        }
        if tiny && theta <= 1e-4 {
            if self.make_trial(prob, alpha_max, false) {
                self.ls.tiny_steps += 1;
                self.barrier.force_mu_update = true;
                self.accept(prob, alpha_max, alpha_z, false, None, theta, phi);
                return Step::Accepted;
            }
        } else {
            self.ls.tiny_steps = 0;
        }

        let alpha_min = if dphi < 0.0 {
            let a = GAMMA_THETA.min(GAMMA_PHI * theta / -dphi);
            if theta <= self.ls.theta_min {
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
            let ct = self.residual_row(i, &self.values.g_t, &self.vars.trial, self.restoration.active);
            self.newton.c_soc[i] = alpha_soc * self.values.c[i] + ct;
        }
        for _ in 0..self.settings.max_soc {
            self.solve_direction(true);
            alpha_soc = self.ftb_primal(&self.vars.dir_soc);
            if !self.make_trial(prob, alpha_soc, true) {
                return false;
            }
            let (theta_t, phi_t) = self.trial_measures();
            if let Accept::Yes(aug) = self.acceptance(theta, phi, dphi, alpha, theta_t, phi_t) {
                let az = self.ftb_dual(&self.vars.dir_soc);
                self.accept(prob, alpha_soc, az, true, Some(aug), theta, phi);
                return true;
            }
            if theta_t > KAPPA_SOC * theta_old {
                return false;
            }
            theta_old = theta_t;
            for i in 0..self.m {
                let ct = self.residual_row(i, &self.values.g_t, &self.vars.trial, self.restoration.active);
                self.newton.c_soc[i] = alpha_soc * self.newton.c_soc[i] + ct;
            }
        }
        false
    }

    /// Moves to the trial point: primal from `self.vars.trial`, λ with the primal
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
        self.ls.last_alpha = (alpha, alpha_z);
        if augment == Some(true) {
            self.ls.filter.add((1.0 - GAMMA_THETA) * theta, phi - GAMMA_PHI * theta);
        }
        std::mem::swap(&mut self.vars.cur.x, &mut self.vars.trial.x);
        std::mem::swap(&mut self.vars.cur.s, &mut self.vars.trial.s);
        std::mem::swap(&mut self.vars.cur.p, &mut self.vars.trial.p);
        std::mem::swap(&mut self.vars.cur.nn, &mut self.vars.trial.nn);
        std::mem::swap(&mut self.values.g, &mut self.values.g_t);
        {
            let d = if soc { &self.vars.dir_soc } else { &self.vars.dir };
            let it = &mut self.vars.cur;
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
        if self.restoration.active {
            self.values.f_valid = false;
        } else {
            self.values.f = self.values.f_t;
            self.values.f_valid = true;
        }
        self.ev.gradient(prob, &self.vars.cur.x, &mut self.values.grad);
        self.ev.jacobian(prob, &self.vars.cur.x, &mut self.values.jac);
        self.clip_multipliers();
    }
}
