//! The barrier parameter μ: the monotone Fiacco–McCormick rule, the
//! adaptive rule with its progress test and the probing oracle, and the
//! barrier terms' gradient shared by residuals and line search.

use super::Solver;
use crate::Settings;

/// Damping factor for one-sided bounds (IPOPT `kappa_d`).
pub(crate) const KAPPA_D: f64 = 1e-5;

/// Number of reference errors of the adaptive rule's progress test (IPOPT
/// `adaptive_mu_kkterror_red_iters`).
const ADAPTIVE_REFS: usize = 4;
/// Required reduction against the largest reference (IPOPT `adaptive_mu_kkterror_red_fact`).
const ADAPTIVE_RED_FACT: f64 = 0.9999;
/// Largest centring parameter of the probing oracle (IPOPT `sigma_max`).
const SIGMA_MAX: f64 = 100.0;

/// Smallest primal affine step the probing oracle trusts: a warm start
/// whose new rows are violated blocks the affine step at their slacks, and
/// the oracle would then drive μ towards 0 (μ_aff ≈ 0 from the multiplier
/// step alone); below this step the monotone rule decides that iteration.
const AFFINE_STEP_MIN: f64 = 0.5;

/// The barrier parameter and the state of the rule that updates it.
pub(crate) struct BarrierState {
    /// The barrier parameter μ.
    pub mu: f64,
    /// Fraction-to-the-boundary parameter τ = max(τ_min, 1 − μ).
    pub tau: f64,
    /// Decrease μ at the next monotone update even if the barrier problem
    /// is not yet solved to κ_ε μ (set by the line search on tiny steps).
    pub force_mu_update: bool,
    /// This solve uses the adaptive barrier rule.
    pub adaptive: bool,
    /// Adaptive rule in its free mode (false: monotone fallback).
    pub free_mode: bool,
    /// Reference optimality errors of the adaptive rule's progress test.
    pub err_refs: [f64; ADAPTIVE_REFS],
    pub err_refs_len: usize,
    /// Upper bound on μ in the free mode.
    pub mu_max: f64,
}

impl BarrierState {
    /// The state before the first solve (μ = `mu_init`, τ = `tau_min`).
    pub fn new(settings: &Settings) -> Self {
        Self {
            mu: settings.mu_init,
            tau: settings.tau_min,
            force_mu_update: false,
            adaptive: false,
            free_mode: false,
            err_refs: [0.0; ADAPTIVE_REFS],
            err_refs_len: 0,
            mu_max: 0.0,
        }
    }
}

impl Solver {
    pub(crate) fn mu_min(&self) -> f64 {
        self.settings.tolerance.min(self.settings.compl_inf_tol) / (self.settings.barrier_tol_factor + 1.0)
    }

    /// Monotone Fiacco-McCormick barrier update (IPOPT), repeated while the
    /// barrier subproblem is solved to `κ_ε μ`.
    pub(super) fn update_barrier(&mut self) {
        let mu_min = self.mu_min();
        for _ in 0..20 {
            if self.barrier.mu <= mu_min {
                self.barrier.force_mu_update = false;
                break;
            }
            let e_mu = self.errors(self.barrier.mu).overall;
            if !(self.barrier.force_mu_update || e_mu <= self.settings.barrier_tol_factor * self.barrier.mu) {
                break;
            }
            self.barrier.force_mu_update = false;
            let new_mu = (self.settings.mu_linear_decrease * self.barrier.mu)
                .min(self.barrier.mu.powf(self.settings.mu_superlinear_decrease))
                .max(mu_min);
            if self.settings.keep_central_point
                && !self.restoration.active
                && !self.central_valid
                && new_mu < self.settings.warm_start_mu
            {
                self.save_central();
            }
            self.barrier.mu = new_mu;
            self.barrier.tau = self.settings.tau_min.max(1.0 - self.barrier.mu);
            self.ls.filter.clear();
        }
    }

    /// Progress test of the adaptive rule (IPOPT's `kkt-error`
    /// globalisation): records `err` as a reference when it is below
    /// `ADAPTIVE_RED_FACT` × the largest of the last references, switches to
    /// the monotone fallback (from the current μ) when the free mode makes
    /// no such progress, and back to the free mode when it does. Returns
    /// whether the free mode is on.
    pub(super) fn adaptive_mode(&mut self, err: f64) -> bool {
        let max_ref = self.barrier.err_refs[..self.barrier.err_refs_len].iter().fold(0.0f64, |a, &b| a.max(b));
        let progress = self.barrier.err_refs_len == 0 || err <= ADAPTIVE_RED_FACT * max_ref;
        if progress {
            if self.barrier.err_refs_len < ADAPTIVE_REFS {
                self.barrier.err_refs[self.barrier.err_refs_len] = err;
                self.barrier.err_refs_len += 1;
            } else {
                self.barrier.err_refs.copy_within(1.., 0);
                self.barrier.err_refs[ADAPTIVE_REFS - 1] = err;
            }
            if !self.barrier.free_mode {
                self.barrier.free_mode = true;
            }
        } else if self.barrier.free_mode {
            // The monotone fallback continues from the current μ (IPOPT
            // restarts it at 0.8 × the average complementarity, which
            // raised μ again in the refinement rounds and cost iterations).
            self.barrier.free_mode = false;
            self.barrier.force_mu_update = false;
        }
        self.barrier.free_mode
    }

    /// Probing oracle (IPOPT `mu_oracle = probing`), after the KKT matrix is
    /// factorised: the affine-scaling direction (μ = 0) and its largest steps
    /// to the boundary give the complementarity μ_aff it would reach; then
    /// μ = σ·μ_avg with σ = min(σ_max, (μ_aff/μ_avg)³), within [μ_min, μ_max].
    /// One extra KKT solve (no factorisation). With a primal affine step
    /// below `AFFINE_STEP_MIN` (or no bound pairs) the monotone rule is
    /// applied instead.
    pub(super) fn probing_mu(&mut self) {
        let avg = self.avg_complementarity(None);
        if !(avg > 0.0) || !avg.is_finite() {
            self.update_barrier();
            return;
        }
        let (mu_old, tau_old) = (self.barrier.mu, self.barrier.tau);
        self.barrier.mu = 0.0;
        self.barrier.tau = 1.0;
        self.compute_rhs();
        self.solve_direction(false);
        let ap = self.ftb_primal(&self.vars.dir);
        let ad = self.ftb_dual(&self.vars.dir);
        self.barrier.tau = tau_old;
        if ap < AFFINE_STEP_MIN {
            self.barrier.mu = mu_old;
            self.update_barrier();
            return;
        }
        let aff = self.avg_complementarity(Some((ap, ad)));
        let sigma = (aff / avg).powi(3).min(SIGMA_MAX);
        let mu = (sigma * avg).max(self.mu_min()).min(self.barrier.mu_max);
        self.barrier.mu = if mu.is_finite() { mu } else { mu_old };
        self.barrier.tau = self.settings.tau_min.max(1.0 - self.barrier.mu);
        if self.barrier.mu != mu_old {
            self.ls.filter.clear();
        }
        self.barrier.force_mu_update = false;
    }

    /// Average complementarity (slack × multiplier) over all bound pairs of
    /// the current iterate, or of the point reached by the primal step
    /// `alpha.0` and multiplier step `alpha.1` along `self.vars.dir`.
    pub(crate) fn avg_complementarity(&self, alpha: Option<(f64, f64)>) -> f64 {
        let (it, d) = (&self.vars.cur, &self.vars.dir);
        let (ap, ad) = alpha.unwrap_or((0.0, 0.0));
        let mut sum = 0.0;
        let mut count = 0usize;
        let stepped = alpha.is_some();
        let mut add = |sl: f64, dsl: f64, z: f64, dz: f64| {
            sum += if stepped { (sl + ap * dsl) * (z + ad * dz) } else { sl * z };
            count += 1;
        };
        for j in 0..self.n {
            if self.bounds.fixed[j] {
                continue;
            }
            if self.bounds.has_xl[j] {
                add(it.x[j] - self.bounds.xl[j], d.x[j], it.zl[j], d.zl[j]);
            }
            if self.bounds.has_xu[j] {
                add(self.bounds.xu[j] - it.x[j], -d.x[j], it.zu[j], d.zu[j]);
            }
        }
        for i in 0..self.m {
            if self.is_ineq(i) {
                if self.bounds.has_gl[i] {
                    add(it.s[i] - self.bounds.gl[i], d.s[i], it.vl[i], d.vl[i]);
                }
                if self.bounds.has_gu[i] {
                    add(self.bounds.gu[i] - it.s[i], -d.s[i], it.vu[i], d.vu[i]);
                }
            }
            if self.has_pn(i) {
                add(it.p[i], d.p[i], it.zp[i], d.zp[i]);
                add(it.nn[i], d.nn[i], it.zn[i], d.zn[i]);
            }
        }
        if count == 0 {
            0.0
        } else {
            sum / count as f64
        }
    }
}

/// ∂/∂v of the barrier terms of one variable or slack `v` with bounds
/// `lo`/`hi` (present where `has_l`/`has_u`), including the one-sided
/// damping κ_d·μ. One definition for the residuals and the line search's
/// directional derivative, which must agree to the bit.
#[inline(always)]
pub(crate) fn barrier_grad(v: f64, lo: f64, hi: f64, has_l: bool, has_u: bool, mu: f64) -> f64 {
    let mut b = 0.0;
    if has_l {
        b -= mu / (v - lo);
    }
    if has_u {
        b += mu / (hi - v);
    }
    if has_l && !has_u {
        b += KAPPA_D * mu;
    } else if has_u && !has_l {
        b -= KAPPA_D * mu;
    }
    b
}
