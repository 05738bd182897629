//! The primal-dual interior-point algorithm: setup, main loop, barrier
//! update, KKT assembly and search direction.
//!
//! The line search lives in [`crate::linesearch`], the feasibility restoration
//! phase in [`crate::restoration`], the elastic-mode helpers in
//! [`crate::elastic`], the starting point in [`crate::init`].

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use crate::eval::Evaluator;
use crate::filter::Filter;
use crate::iterate::{norm_inf, Iterate};
use crate::kkt::{Inertia, Kkt};
use crate::settings::Barrier;
use crate::solution::{Info, Solution, Start, Timings};
use crate::{NlpProblem, Settings, SetupError, Status};

/// Damping factor for one-sided bounds (IPOPT `kappa_d`).
pub(crate) const KAPPA_D: f64 = 1e-5;
/// Multiplier safeguard (IPOPT `kappa_sigma`).
pub(crate) const KAPPA_SIGMA: f64 = 1e10;
/// Scaling constant of the optimality error (IPOPT `s_max`).
const S_MAX: f64 = 100.0;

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

/// Outcome of one line search.
pub(crate) enum Step {
    Accepted,
    Failed,
}

/// A sparse primal-dual interior-point solver for one problem shape.
///
/// Create it once per problem structure with [`Solver::new`] (sparsity
/// pattern, AMD ordering, symbolic factorisation and every work vector are
/// set up there), then call [`Solver::solve`] as often as needed with new
/// data, bounds and starting points. `solve` does not allocate.
pub struct Solver {
    pub(crate) settings: Settings,
    pub(crate) n: usize,
    pub(crate) m: usize,
    pub(crate) hess_struct: Vec<(usize, usize)>,
    pub(crate) jac_struct: Vec<(usize, usize)>,
    pub(crate) kkt: Kkt,
    pub(crate) ev: Evaluator,

    // Bounds as given by the problem.
    pub(crate) ux_lo: Vec<f64>,
    pub(crate) ux_hi: Vec<f64>,
    pub(crate) ug_lo: Vec<f64>,
    pub(crate) ug_hi: Vec<f64>,
    // Internal bounds (relaxed; constraint bounds scaled).
    pub(crate) xl: Vec<f64>,
    pub(crate) xu: Vec<f64>,
    pub(crate) gl: Vec<f64>,
    pub(crate) gu: Vec<f64>,
    pub(crate) has_xl: Vec<bool>,
    pub(crate) has_xu: Vec<bool>,
    pub(crate) fixed: Vec<bool>,
    pub(crate) has_gl: Vec<bool>,
    pub(crate) has_gu: Vec<bool>,
    pub(crate) row_eq: Vec<bool>,
    pub(crate) row_free: Vec<bool>,
    pub(crate) row_elastic: Vec<bool>,

    // Function values at the current iterate (scaled).
    pub(crate) f: f64,
    pub(crate) f_valid: bool,
    pub(crate) grad: Vec<f64>,
    pub(crate) g: Vec<f64>,
    pub(crate) jac: Vec<f64>,
    pub(crate) hess: Vec<f64>,
    pub(crate) jtl: Vec<f64>,
    pub(crate) c: Vec<f64>,
    pub(crate) theta: f64,
    // Trial values.
    pub(crate) f_t: f64,
    pub(crate) g_t: Vec<f64>,

    pub(crate) cur: Iterate,
    pub(crate) trial: Iterate,
    pub(crate) dir: Iterate,
    pub(crate) dir_soc: Iterate,

    // KKT work vectors.
    pub(crate) rhs: Vec<f64>,
    pub(crate) r1: Vec<f64>,
    pub(crate) r2_extra: Vec<f64>,
    pub(crate) c_soc: Vec<f64>,
    pub(crate) diag_x: Vec<f64>,
    pub(crate) diag_c: Vec<f64>,
    pub(crate) sig_s: Vec<f64>,
    pub(crate) sig_p: Vec<f64>,
    pub(crate) sig_n: Vec<f64>,
    pub(crate) q_s: Vec<f64>,
    pub(crate) r_p: Vec<f64>,
    pub(crate) r_n: Vec<f64>,

    // Globalisation state.
    pub(crate) filter: Filter,
    pub(crate) filter_saved: Filter,
    pub(crate) mu: f64,
    pub(crate) tau: f64,
    pub(crate) theta_min: f64,
    pub(crate) theta_max: f64,
    pub(crate) delta_w_last: f64,
    pub(crate) last_delta_w: f64,
    pub(crate) force_mu_update: bool,
    /// This solve uses the adaptive barrier rule.
    pub(crate) adaptive: bool,
    /// Adaptive rule in its free mode (false: monotone fallback).
    pub(crate) free_mode: bool,
    /// Reference optimality errors of the adaptive rule's progress test.
    pub(crate) err_refs: [f64; ADAPTIVE_REFS],
    pub(crate) err_refs_len: usize,
    /// Upper bound on μ in the free mode.
    pub(crate) mu_max: f64,
    pub(crate) tiny_steps: usize,
    /// Step sizes of the last accepted step (primal, bound multipliers), for the log.
    pub(crate) last_alpha: (f64, f64),

    // Restoration state.
    pub(crate) resto: bool,
    pub(crate) zeta: f64,
    pub(crate) xr: Vec<f64>,
    pub(crate) dr: Vec<f64>,
    pub(crate) saved_mu: f64,
    pub(crate) saved_theta_min: f64,
    pub(crate) saved_theta_max: f64,
    pub(crate) resto_theta_entry: f64,
    pub(crate) resto_iters: usize,

    pub(crate) time_factor: Duration,
    pub(crate) time_solve: Duration,

    pub(crate) solution: Solution,
    /// The iterate saved when μ first dropped below `warm_start_mu` (see
    /// [`Solver::central_solution`]), problem units.
    pub(crate) central: Solution,
    pub(crate) central_valid: bool,
    /// Set by `save_central` when `Settings::pause_at_central_point` asks the
    /// loop to return [`Status::Paused`] after this iteration's barrier update.
    pause_pending: bool,
    /// Whether the last `solve`/`resume` paused (so `resume` may continue it),
    /// and the iterations and time spent before the pause (the iteration
    /// limit and the wall-clock budget cover the whole solve).
    paused: bool,
    paused_iters: usize,
    paused_elapsed: Duration,
    /// Consecutive acceptable iterations (see `Settings::acceptable_iter`).
    acceptable_count: usize,
    pub(crate) info: Info,
}

impl Solver {
    /// Sets up the solver for the shape of `problem`: reads the Jacobian and
    /// Hessian structures, builds the KKT pattern and its scatter maps, runs
    /// the AMD ordering and the symbolic factorisation, and allocates all
    /// work memory. Bounds and values are read in every `solve`.
    pub fn new<P: NlpProblem + ?Sized>(problem: &P, settings: Settings) -> Result<Self, SetupError> {
        Self::build(problem, settings, None)
    }

    /// As [`Solver::new`], but with a given fill-reducing ordering of the KKT
    /// matrix instead of AMD (the ordering step is most of the setup). The
    /// indices are the KKT's: variables `0..n`, then constraint rows
    /// `n..n + m`; position i is eliminated i-th. A caller that solves a
    /// sequence of related problems (the same variables, more rows) can
    /// extend a previous [`Solver::kkt_ordering`] instead of ordering each
    /// anew. The ordering changes only the factor's fill and rounding, never
    /// the problem; an ordering that is not a permutation is a
    /// `SetupError::Structure`.
    pub fn with_ordering<P: NlpProblem + ?Sized>(
        problem: &P,
        settings: Settings,
        ordering: &[usize],
    ) -> Result<Self, SetupError> {
        Self::build(problem, settings, Some(ordering))
    }

    fn build<P: NlpProblem + ?Sized>(
        problem: &P,
        settings: Settings,
        ordering: Option<&[usize]>,
    ) -> Result<Self, SetupError> {
        let n = problem.num_vars();
        let m = problem.num_cons();
        if n == 0 {
            return Err(SetupError::Structure("problem has no variables".into()));
        }
        let hess_struct = problem.hessian_structure();
        let jac_struct = problem.jacobian_structure();
        for &(r, c) in &hess_struct {
            if r < c {
                return Err(SetupError::Structure(format!("Hessian entry ({r}, {c}) is not in the lower triangle")));
            }
        }
        let kkt = Kkt::new(n, m, &hess_struct, &jac_struct, ordering)?;
        let ev = Evaluator::new(m, &jac_struct);
        let cap = settings.filter_capacity;
        let vn = || vec![0.0; n];
        let vm = || vec![0.0; m];
        Ok(Self {
            n,
            m,
            kkt,
            ev,
            ux_lo: vn(),
            ux_hi: vn(),
            ug_lo: vm(),
            ug_hi: vm(),
            xl: vn(),
            xu: vn(),
            gl: vm(),
            gu: vm(),
            has_xl: vec![false; n],
            has_xu: vec![false; n],
            fixed: vec![false; n],
            has_gl: vec![false; m],
            has_gu: vec![false; m],
            row_eq: vec![false; m],
            row_free: vec![false; m],
            row_elastic: vec![false; m],
            f: 0.0,
            f_valid: false,
            grad: vn(),
            g: vm(),
            jac: vec![0.0; jac_struct.len()],
            hess: vec![0.0; hess_struct.len()],
            jtl: vn(),
            c: vm(),
            theta: 0.0,
            f_t: 0.0,
            g_t: vm(),
            cur: Iterate::new(n, m),
            trial: Iterate::new(n, m),
            dir: Iterate::new(n, m),
            dir_soc: Iterate::new(n, m),
            rhs: vec![0.0; n + m],
            r1: vn(),
            r2_extra: vm(),
            c_soc: vm(),
            diag_x: vn(),
            diag_c: vm(),
            sig_s: vm(),
            sig_p: vm(),
            sig_n: vm(),
            q_s: vm(),
            r_p: vm(),
            r_n: vm(),
            filter: Filter::with_capacity(cap),
            filter_saved: Filter::with_capacity(cap),
            mu: settings.mu_init,
            tau: settings.tau_min,
            theta_min: 0.0,
            theta_max: 0.0,
            delta_w_last: 0.0,
            last_delta_w: 0.0,
            force_mu_update: false,
            adaptive: false,
            free_mode: false,
            err_refs: [0.0; ADAPTIVE_REFS],
            err_refs_len: 0,
            mu_max: 0.0,
            tiny_steps: 0,
            last_alpha: (0.0, 0.0),
            resto: false,
            zeta: 0.0,
            xr: vn(),
            dr: vn(),
            saved_mu: 0.0,
            saved_theta_min: 0.0,
            saved_theta_max: 0.0,
            resto_theta_entry: 0.0,
            resto_iters: 0,
            time_factor: Duration::ZERO,
            time_solve: Duration::ZERO,
            solution: Solution::zeros(n, m),
            central: Solution::zeros(n, m),
            central_valid: false,
            pause_pending: false,
            paused: false,
            paused_iters: 0,
            paused_elapsed: Duration::ZERO,
            acceptable_count: 0,
            info: Info::default(),
            hess_struct,
            jac_struct,
            settings,
        })
    }

    /// Solves the problem from `start`. Can be called any number of times on
    /// the same solver (receding-horizon re-solves); problem values and
    /// bounds may change between calls, the sparsity structure may not.
    ///
    /// `cancel` is polled once per iteration; when it is set the solve stops
    /// with [`Status::Cancelled`] and the current iterate. The wall-clock
    /// budget `Settings::max_time` is checked at the same place.
    ///
    /// The result is in [`Solver::solution`]; the returned [`Info`] is also
    /// available as [`Solver::info`].
    pub fn solve<P: NlpProblem + ?Sized>(&mut self, problem: &mut P, start: &Start<'_>, cancel: &AtomicBool) -> Info {
        let t0 = Instant::now();
        self.ev.reset();
        let (fact0, solves0) = self.begin_call();
        self.central_valid = false;
        self.pause_pending = false;
        self.paused_iters = 0;
        self.paused_elapsed = Duration::ZERO;
        let (status, iters) = self.run(problem, start, cancel, t0);
        self.end_call(problem, status, iters, t0, fact0, solves0)
    }

    /// Continues a solve that returned [`Status::Paused`] from the iterate
    /// it paused at, with the same barrier parameter, filter and settings
    /// (a pause does not change the iteration path: a paused and resumed
    /// solve takes exactly the steps of one that did not pause). The
    /// returned [`Info`] counts this call's iterations and time only.
    /// Without a preceding pause it returns [`Status::Unsolved`] at once.
    pub fn resume<P: NlpProblem + ?Sized>(&mut self, problem: &mut P, cancel: &AtomicBool) -> Info {
        let t0 = Instant::now();
        if !self.paused {
            self.info.status = Status::Unsolved;
            self.info.iterations = 0;
            return self.info;
        }
        self.ev.reset_counts();
        let (fact0, solves0) = self.begin_call();
        let (status, iters) = self.iterate(problem, cancel, t0);
        self.end_call(problem, status, iters, t0, fact0, solves0)
    }

    /// Per-call counters start at zero (`Info` reports one call); returns
    /// the factorisation and solve counts to subtract at the end.
    fn begin_call(&mut self) -> (usize, usize) {
        self.time_factor = Duration::ZERO;
        self.time_solve = Duration::ZERO;
        self.resto_iters = 0;
        (self.kkt.factorizations, self.kkt.solves)
    }

    fn end_call<P: NlpProblem + ?Sized>(
        &mut self,
        problem: &mut P,
        status: Status,
        iters: usize,
        t0: Instant,
        fact0: usize,
        solves0: usize,
    ) -> Info {
        self.paused = status == Status::Paused;
        if self.paused {
            self.paused_iters += iters;
            self.paused_elapsed += t0.elapsed();
        }
        self.finish(problem, status, iters);
        self.info.factorizations = self.kkt.factorizations - fact0;
        self.info.kkt_solves = self.kkt.solves - solves0;
        self.info.timings = Timings {
            total: t0.elapsed(),
            evaluation: self.ev.time,
            factorization: self.time_factor,
            kkt_solve: self.time_solve,
        };
        self.info
    }

    /// The solution of the last `solve` (problem units, IPOPT sign convention).
    pub fn solution(&self) -> &Solution {
        &self.solution
    }

    /// A well-centred point of the last `solve` for warm-starting a related
    /// problem: the iterate at which the monotone barrier update first took
    /// μ below `warm_start_mu` (the barrier problem solved to κ_ε·μ there, so
    /// every bound pair has slack × multiplier ≈ μ ≥ `warm_start_mu`), in
    /// problem units. None unless [`Settings::keep_central_point`] is set,
    /// or if μ never crossed `warm_start_mu` (e.g. a warm start that stopped
    /// at once, or the adaptive barrier rule's free mode throughout).
    pub fn central_solution(&self) -> Option<&Solution> {
        self.central_valid.then_some(&self.central)
    }

    /// The report of the last `solve`.
    pub fn info(&self) -> &Info {
        &self.info
    }

    /// The settings in use.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// Mutable access to the settings (takes effect at the next `solve`;
    /// `filter_capacity` is fixed at construction).
    pub fn settings_mut(&mut self) -> &mut Settings {
        &mut self.settings
    }

    /// Number of variables.
    pub fn num_vars(&self) -> usize {
        self.n
    }

    /// Number of constraints.
    pub fn num_cons(&self) -> usize {
        self.m
    }

    /// Nonzeros of the (upper triangle of the) KKT matrix and of its factor.
    pub fn kkt_nonzeros(&self) -> (usize, usize) {
        (self.kkt.nnz(), self.kkt.factor_nnz())
    }

    /// The KKT ordering in use (see [`Solver::with_ordering`]); `None` when
    /// the factorisation uses no permutation.
    pub fn kkt_ordering(&self) -> Option<&[usize]> {
        self.kkt.ordering()
    }

    // ------------------------------------------------------------------
    // Row / variable classification helpers.

    /// Inequality row with a slack variable.
    #[inline]
    pub(crate) fn is_ineq(&self, i: usize) -> bool {
        !self.row_eq[i] && !self.row_free[i]
    }

    /// Row carrying elastic variables in the current phase.
    #[inline]
    pub(crate) fn has_pn(&self, i: usize) -> bool {
        self.has_pn_in(i, self.resto)
    }

    #[inline]
    pub(crate) fn has_pn_in(&self, i: usize, resto: bool) -> bool {
        !self.row_free[i] && (resto || self.row_elastic[i])
    }

    /// Objective factor σ and ℓ1 penalty ρ of the current phase.
    #[inline]
    pub(crate) fn sigma_rho(&self, resto: bool) -> (f64, f64) {
        if resto {
            (0.0, self.settings.restoration_penalty)
        } else {
            (1.0, self.settings.elastic_penalty)
        }
    }

    // ------------------------------------------------------------------
    // Main loop.

    fn run<P: NlpProblem + ?Sized>(
        &mut self,
        prob: &mut P,
        start: &Start<'_>,
        cancel: &AtomicBool,
        t0: Instant,
    ) -> (Status, usize) {
        if let Err(status) = self.initialize(prob, start) {
            return (status, 0);
        }
        self.adaptive = match self.settings.barrier {
            Barrier::Monotone => false,
            Barrier::Adaptive => true,
            Barrier::AdaptiveWarm => matches!(start, Start::Warm(_)),
        };
        self.free_mode = self.adaptive;
        self.err_refs_len = 0;

        if self.adaptive {
            // IPOPT's mu_max_fact (1000) × the starting complementarity, at most 1e5.
            self.mu_max = (1e3 * self.avg_complementarity(None)).max(self.mu).min(1e5);
        }
        self.acceptable_count = 0;
        self.iterate(prob, cancel, t0)
    }

    /// The iteration loop from the current iterate (after `initialize`, or
    /// where a pause left it).
    fn iterate<P: NlpProblem + ?Sized>(&mut self, prob: &mut P, cancel: &AtomicBool, t0: Instant) -> (Status, usize) {
        let iter0 = self.paused_iters;
        let (status, iter) = self.iterate_from(prob, cancel, t0, iter0);
        (status, iter - iter0)
    }

    /// The loop itself. It counts from `iter0` (the iterations before a
    /// pause) so that `max_iter` covers the whole solve and every return
    /// stays a plain `(status, iter)`; `iterate` subtracts `iter0`.
    fn iterate_from<P: NlpProblem + ?Sized>(
        &mut self,
        prob: &mut P,
        cancel: &AtomicBool,
        t0: Instant,
        iter0: usize,
    ) -> (Status, usize) {
        let mut iter = iter0;
        loop {
            self.update_residuals();
            let err = self.errors(0.0);
            self.info.overall_error = err.overall;
            self.info.dual_infeasibility = err.dual_u;
            self.info.complementarity = err.compl_u;
            if !self.resto {
                if err.overall <= self.settings.tolerance
                    && err.dual_u <= self.settings.dual_inf_tol
                    && err.primal_u <= self.settings.constr_viol_tol
                    && err.compl_u <= self.settings.compl_inf_tol
                {
                    return (Status::Solved, iter);
                }
                if self.is_acceptable(&err) {
                    self.acceptable_count += 1;
                    if self.settings.acceptable_iter > 0 && self.acceptable_count >= self.settings.acceptable_iter {
                        return (Status::AlmostSolved, iter);
                    }
                } else {
                    self.acceptable_count = 0;
                }
            } else if err.overall <= self.settings.tolerance.max(1e-2 * self.mu_min()) {
                // The restoration problem converged: a stationary point of the
                // constraint violation.
                if self.violation_orig_inf() > self.settings.constr_viol_tol {
                    return (Status::Infeasible, iter);
                }
                self.exit_restoration(prob);
                continue;
            }
            if cancel.load(Ordering::Relaxed) {
                return (Status::Cancelled, iter);
            }
            if let Some(budget) = self.settings.max_time {
                if t0.elapsed() + self.paused_elapsed >= budget {
                    return (Status::MaxTime, iter);
                }
            }
            if iter >= self.settings.max_iter {
                return (Status::MaxIterations, iter);
            }

            let free = self.adaptive && !self.resto && self.adaptive_mode(err.overall);
            if !free {
                self.update_barrier();
                if self.pause_pending {
                    // The central point was just saved (it is this iterate):
                    // hand control back; `resume` goes on from here.
                    self.pause_pending = false;
                    return (Status::Paused, iter);
                }
            }

            // Hessian of the Lagrangian of the current phase.
            let (sigma, _) = self.sigma_rho(self.resto);
            self.ev.hessian(prob, &self.cur.x, sigma, &self.cur.lam, &mut self.hess);
            if self.hess.iter().any(|v| !v.is_finite()) {
                return (Status::NumericalError, iter);
            }
            self.assemble_kkt();
            if !self.factorize_kkt() {
                return (Status::NumericalError, iter);
            }
            if free {
                self.probing_mu();
            }
            self.compute_rhs();
            self.solve_direction(false);

            iter += 1;
            if self.resto {
                self.resto_iters += 1;
            }
            match self.line_search(prob) {
                Step::Accepted => {
                    if self.resto {
                        self.check_restoration_exit(prob);
                    }
                }
                Step::Failed => {
                    if self.resto {
                        self.update_residuals();
                        return if self.violation_orig_inf() > self.settings.constr_viol_tol {
                            (Status::RestorationFailed, iter)
                        } else {
                            (Status::NumericalError, iter)
                        };
                    }
                    self.enter_restoration(prob);
                }
            }
            if self.tiny_steps >= 3 {
                // Stalled at the minimal barrier parameter.
                self.update_residuals();
                let err = self.errors(0.0);
                return if self.is_acceptable(&err) && !self.resto {
                    (Status::AlmostSolved, iter)
                } else {
                    (Status::NumericalError, iter)
                };
            }
            if self.settings.verbose {
                self.print_iter(iter);
            }
        }
    }

    fn is_acceptable(&self, err: &Errors) -> bool {
        err.overall <= self.settings.acceptable_tolerance
            && err.primal_u <= self.settings.acceptable_constr_viol_tol
            && err.compl_u <= 1e-2
            && err.dual_u <= 1e10
    }

    pub(crate) fn mu_min(&self) -> f64 {
        self.settings.tolerance.min(self.settings.compl_inf_tol) / (self.settings.barrier_tol_factor + 1.0)
    }

    fn print_iter(&self, iter: usize) {
        let err = self.errors(0.0);
        eprintln!(
            "{:4}{} f={:+.6e} θ={:.2e} err={:.2e} μ={:.1e} δw={:.1e} α={:.1e}/{:.1e}",
            iter,
            if self.resto { "r" } else { " " },
            self.f / self.ev.obj_scale,
            self.theta,
            err.overall,
            self.mu,
            self.last_delta_w,
            self.last_alpha.0,
            self.last_alpha.1
        );
    }

    /// Monotone Fiacco-McCormick barrier update (IPOPT), repeated while the
    /// barrier subproblem is solved to `κ_ε μ`.
    fn update_barrier(&mut self) {
        let mu_min = self.mu_min();
        for _ in 0..20 {
            if self.mu <= mu_min {
                self.force_mu_update = false;
                break;
            }
            let e_mu = self.errors(self.mu).overall;
            if !(self.force_mu_update || e_mu <= self.settings.barrier_tol_factor * self.mu) {
                break;
            }
            self.force_mu_update = false;
            let new_mu = (self.settings.mu_linear_decrease * self.mu)
                .min(self.mu.powf(self.settings.mu_superlinear_decrease))
                .max(mu_min);
            if self.settings.keep_central_point
                && !self.resto
                && !self.central_valid
                && new_mu < self.settings.warm_start_mu
            {
                self.save_central();
            }
            self.mu = new_mu;
            self.tau = self.settings.tau_min.max(1.0 - self.mu);
            self.filter.clear();
        }
    }

    /// Progress test of the adaptive rule (IPOPT's `kkt-error`
    /// globalisation): records `err` as a reference when it is below
    /// `ADAPTIVE_RED_FACT` × the largest of the last references, switches to
    /// the monotone fallback (from the current μ) when the free mode makes
    /// no such progress, and back to the free mode when it does. Returns
    /// whether the free mode is on.
    fn adaptive_mode(&mut self, err: f64) -> bool {
        let max_ref = self.err_refs[..self.err_refs_len].iter().fold(0.0f64, |a, &b| a.max(b));
        let progress = self.err_refs_len == 0 || err <= ADAPTIVE_RED_FACT * max_ref;
        if progress {
            if self.err_refs_len < ADAPTIVE_REFS {
                self.err_refs[self.err_refs_len] = err;
                self.err_refs_len += 1;
            } else {
                self.err_refs.copy_within(1.., 0);
                self.err_refs[ADAPTIVE_REFS - 1] = err;
            }
            if !self.free_mode {
                self.free_mode = true;
            }
        } else if self.free_mode {
            // The monotone fallback continues from the current μ (IPOPT
            // restarts it at 0.8 × the average complementarity, which
            // raised μ again in the refinement rounds: 996 instead of 949
            // iterations over the 24 one-shots).
            self.free_mode = false;
            self.force_mu_update = false;
        }
        self.free_mode
    }

    /// Probing oracle (IPOPT `mu_oracle = probing`), after the KKT matrix is
    /// factorised: the affine-scaling direction (μ = 0) and its largest steps
    /// to the boundary give the complementarity μ_aff it would reach; then
    /// μ = σ·μ_avg with σ = min(σ_max, (μ_aff/μ_avg)³), within [μ_min, μ_max].
    /// One extra KKT solve (no factorisation). With a primal affine step
    /// below `AFFINE_STEP_MIN` (or no bound pairs) the monotone rule is
    /// applied instead.
    fn probing_mu(&mut self) {
        let avg = self.avg_complementarity(None);
        if !(avg > 0.0) || !avg.is_finite() {
            self.update_barrier();
            return;
        }
        let (mu_old, tau_old) = (self.mu, self.tau);
        self.mu = 0.0;
        self.tau = 1.0;
        self.compute_rhs();
        self.solve_direction(false);
        let ap = self.ftb_primal(&self.dir);
        let ad = self.ftb_dual(&self.dir);
        self.tau = tau_old;
        if ap < AFFINE_STEP_MIN {
            self.mu = mu_old;
            self.update_barrier();
            return;
        }
        let aff = self.avg_complementarity(Some((ap, ad)));
        let sigma = (aff / avg).powi(3).min(SIGMA_MAX);
        let mu = (sigma * avg).max(self.mu_min()).min(self.mu_max);
        self.mu = if mu.is_finite() { mu } else { mu_old };
        self.tau = self.settings.tau_min.max(1.0 - self.mu);
        if self.mu != mu_old {
            self.filter.clear();
        }
        self.force_mu_update = false;
    }

    /// Average complementarity (slack × multiplier) over all bound pairs of
    /// the current iterate, or of the point reached by the primal step
    /// `alpha.0` and multiplier step `alpha.1` along `self.dir`.
    pub(crate) fn avg_complementarity(&self, alpha: Option<(f64, f64)>) -> f64 {
        let (it, d) = (&self.cur, &self.dir);
        let (ap, ad) = alpha.unwrap_or((0.0, 0.0));
        let mut sum = 0.0;
        let mut count = 0usize;
        let stepped = alpha.is_some();
        let mut add = |sl: f64, dsl: f64, z: f64, dz: f64| {
            sum += if stepped { (sl + ap * dsl) * (z + ad * dz) } else { sl * z };
            count += 1;
        };
        for j in 0..self.n {
            if self.fixed[j] {
                continue;
            }
            if self.has_xl[j] {
                add(it.x[j] - self.xl[j], d.x[j], it.zl[j], d.zl[j]);
            }
            if self.has_xu[j] {
                add(self.xu[j] - it.x[j], -d.x[j], it.zu[j], d.zu[j]);
            }
        }
        for i in 0..self.m {
            if self.is_ineq(i) {
                if self.has_gl[i] {
                    add(it.s[i] - self.gl[i], d.s[i], it.vl[i], d.vl[i]);
                }
                if self.has_gu[i] {
                    add(self.gu[i] - it.s[i], -d.s[i], it.vu[i], d.vu[i]);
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

    // ------------------------------------------------------------------
    // Residuals and optimality error.

    /// Recomputes `c = g − s − p + n`, θ = ‖c‖₁ and `Jᵀλ` at the current iterate.
    pub(crate) fn update_residuals(&mut self) {
        let mut theta = 0.0;
        let m = self.m;
        let resto = self.resto;
        // `row_residual` on pre-sliced arrays (bounds checks out of the loop).
        let (row_free, row_elastic, g) = (&self.row_free[..m], &self.row_elastic[..m], &self.g[..m]);
        let (s, p, nn) = (&self.cur.s[..m], &self.cur.p[..m], &self.cur.nn[..m]);
        let c = &mut self.c[..m];
        for i in 0..m {
            let r = row_residual(row_free[i], resto || row_elastic[i], g[i], s[i], p[i], nn[i]);
            c[i] = r;
            theta += r.abs();
        }
        self.theta = theta;
        self.jtl.iter_mut().for_each(|v| *v = 0.0);
        let (jtl, lam, jac) = (&mut self.jtl[..self.n], &self.cur.lam[..m], &self.jac[..self.jac_struct.len()]);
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
        row_residual(self.row_free[i], resto || self.row_elastic[i], g[i], it.s[i], it.p[i], it.nn[i])
    }

    /// θ = ‖g − s − p + n‖₁ of iterate `it` with values `g` in phase `resto`.
    pub(crate) fn theta_of(&self, g: &[f64], it: &Iterate, resto: bool) -> f64 {
        // `row_residual` on pre-sliced arrays (bounds checks out of the
        // loop), summed in the same order.
        let m = self.m;
        let (row_free, row_elastic, g) = (&self.row_free[..m], &self.row_elastic[..m], &g[..m]);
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
        let (sigma, rho) = self.sigma_rho(self.resto);
        let it = &self.cur;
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
            &self.fixed[..n],
            &self.grad[..n],
            &self.jtl[..n],
            &self.has_xl[..n],
            &self.has_xu[..n],
            &self.xl[..n],
            &self.xu[..n],
        );
        let (x, zl, zu) = (&it.x[..n], &it.zl[..n], &it.zu[..n]);
        for j in 0..n {
            if fixed[j] {
                continue;
            }
            let mut r = sigma * grad[j] + jtl[j] - zl[j] + zu[j];
            if self.resto {
                r += self.zeta * self.dr[j] * self.dr[j] * (x[j] - self.xr[j]);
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
        let (row_free, row_eq, row_elastic, con_scale, c) =
            (&self.row_free[..m], &self.row_eq[..m], &self.row_elastic[..m], &self.ev.con_scale[..m], &self.c[..m]);
        let (has_gl, has_gu, gl, gu) = (&self.has_gl[..m], &self.has_gu[..m], &self.gl[..m], &self.gu[..m]);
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
            if self.resto || row_elastic[i] {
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
            if self.row_free[i] {
                continue;
            }
            let gi = self.g[i] / self.ev.con_scale[i];
            v = v.max(self.ug_lo[i] - gi).max(gi - self.ug_hi[i]);
        }
        v.max(0.0)
    }

    // ------------------------------------------------------------------
    // KKT system.

    /// Fills the diagonals (Σx, eliminated slack blocks) and assembles K.
    fn assemble_kkt(&mut self) {
        let it = &self.cur;
        let (n, m) = (self.n, self.m);
        // Slices of the loop's length up front (bounds checks out of the
        // loops, as in `solve_direction`).
        let (fixed, has_xl, has_xu, xl, xu) =
            (&self.fixed[..n], &self.has_xl[..n], &self.has_xu[..n], &self.xl[..n], &self.xu[..n]);
        let (x, zl, zu) = (&it.x[..n], &it.zl[..n], &it.zu[..n]);
        let diag_x = &mut self.diag_x[..n];
        for j in 0..n {
            if fixed[j] {
                diag_x[j] = 1.0;
                continue;
            }
            let mut d = 0.0;
            if has_xl[j] {
                d += zl[j] / (x[j] - xl[j]);
            }
            if has_xu[j] {
                d += zu[j] / (xu[j] - x[j]);
            }
            if self.resto {
                d += self.zeta * self.dr[j] * self.dr[j];
            }
            diag_x[j] = d;
        }
        let (row_free, row_eq, row_elastic) = (&self.row_free[..m], &self.row_eq[..m], &self.row_elastic[..m]);
        let (has_gl, has_gu, gl, gu) = (&self.has_gl[..m], &self.has_gu[..m], &self.gl[..m], &self.gu[..m]);
        let (s, vl, vu, p, nn, zp, zn) =
            (&it.s[..m], &it.vl[..m], &it.vu[..m], &it.p[..m], &it.nn[..m], &it.zp[..m], &it.zn[..m]);
        let (sig_s, sig_p, sig_n, diag_c) =
            (&mut self.sig_s[..m], &mut self.sig_p[..m], &mut self.sig_n[..m], &mut self.diag_c[..m]);
        let resto = self.resto;
        for i in 0..m {
            if row_free[i] {
                diag_c[i] = -1.0;
                continue;
            }
            let mut dd = 0.0;
            // `is_ineq(i)`; the row is not free here.
            if !row_eq[i] {
                let mut sg = 0.0;
                if has_gl[i] {
                    sg += vl[i] / (s[i] - gl[i]);
                }
                if has_gu[i] {
                    sg += vu[i] / (gu[i] - s[i]);
                }
                let sg = sg.max(1e-200);
                sig_s[i] = sg;
                dd += 1.0 / sg;
            } else {
                sig_s[i] = 0.0;
            }
            // `has_pn(i)`; the row is not free here.
            if resto || row_elastic[i] {
                let sp = zp[i] / p[i];
                let sn = zn[i] / nn[i];
                sig_p[i] = sp;
                sig_n[i] = sn;
                dd += 1.0 / sp + 1.0 / sn;
            } else {
                sig_p[i] = 0.0;
                sig_n[i] = 0.0;
            }
            diag_c[i] = -dd;
        }
        let hess = if self.hess.is_empty() { None } else { Some(&self.hess[..]) };
        self.kkt.assemble(hess, &self.jac, &self.diag_x, &self.diag_c);
    }

    /// Factorises K with IPOPT's inertia correction (Algorithm IC).
    fn factorize_kkt(&mut self) -> bool {
        let t = Instant::now();
        let ok = self.factorize_inner();
        self.time_factor += t.elapsed();
        ok
    }

    fn factorize_inner(&mut self) -> bool {
        const DW_MIN: f64 = 1e-20;
        const DW_0: f64 = 1e-4;
        const DW_MAX: f64 = 1e40;
        const KW_MINUS: f64 = 1.0 / 3.0;
        const KW_PLUS: f64 = 8.0;
        const KW_PLUS_BAR: f64 = 100.0;
        let st = self.settings.static_regularization;
        let mut dc = st;
        // An attempt that must stop at a zero pivot is not made: the outcome
        // (`Singular`) and everything after it are the same without it.
        let first = if self.kkt.zero_shift_fails() { Inertia::Singular } else { self.kkt.factorize(0.0, dc, st) };
        if first == Inertia::Correct {
            self.last_delta_w = 0.0;
            return true;
        }
        if first == Inertia::Singular {
            dc = st + 1e-8 * self.mu.powf(0.25);
        }
        let mut dw = if self.delta_w_last == 0.0 { DW_0 } else { (KW_MINUS * self.delta_w_last).max(DW_MIN) };
        loop {
            if self.kkt.factorize(dw, dc, st) == Inertia::Correct {
                self.delta_w_last = dw;
                self.last_delta_w = dw;
                return true;
            }
            dw *= if self.delta_w_last == 0.0 { KW_PLUS_BAR } else { KW_PLUS };
            if dw > DW_MAX {
                return false;
            }
        }
    }

    /// Right-hand side parts that do not depend on the constraint residual.
    fn compute_rhs(&mut self) {
        let mu = self.mu;
        let (sigma, rho) = self.sigma_rho(self.resto);
        let it = &self.cur;
        let (n, m) = (self.n, self.m);
        // Slices of the loop's length up front (bounds checks out of the
        // loops, as in `solve_direction`).
        let (fixed, grad, jtl, has_xl, has_xu, xl, xu) = (
            &self.fixed[..n],
            &self.grad[..n],
            &self.jtl[..n],
            &self.has_xl[..n],
            &self.has_xu[..n],
            &self.xl[..n],
            &self.xu[..n],
        );
        let x = &it.x[..n];
        let r1 = &mut self.r1[..n];
        for j in 0..n {
            if fixed[j] {
                r1[j] = 0.0;
                continue;
            }
            let mut r = sigma * grad[j] + jtl[j];
            if self.resto {
                r += self.zeta * self.dr[j] * self.dr[j] * (x[j] - self.xr[j]);
            }
            r += barrier_grad(x[j], xl[j], xu[j], has_xl[j], has_xu[j], mu);
            r1[j] = -r;
        }
        let (row_free, row_eq, row_elastic) = (&self.row_free[..m], &self.row_eq[..m], &self.row_elastic[..m]);
        let (has_gl, has_gu, gl, gu) = (&self.has_gl[..m], &self.has_gu[..m], &self.gl[..m], &self.gu[..m]);
        let (lam, s, p, nn) = (&it.lam[..m], &it.s[..m], &it.p[..m], &it.nn[..m]);
        let (sig_s, sig_p, sig_n) = (&self.sig_s[..m], &self.sig_p[..m], &self.sig_n[..m]);
        let (q_s, r_p, r_n, r2) = (&mut self.q_s[..m], &mut self.r_p[..m], &mut self.r_n[..m], &mut self.r2_extra[..m]);
        let resto = self.resto;
        for i in 0..m {
            if row_free[i] {
                r2[i] = 0.0;
                continue;
            }
            let mut e = 0.0;
            // `is_ineq(i)`; the row is not free here.
            if !row_eq[i] {
                let q = lam[i] - barrier_grad(s[i], gl[i], gu[i], has_gl[i], has_gu[i], mu);
                q_s[i] = q;
                e += q / sig_s[i];
            }
            // `has_pn(i)`; the row is not free here.
            if resto || row_elastic[i] {
                let rp = rho - lam[i] - mu / p[i];
                let rn = rho + lam[i] - mu / nn[i];
                r_p[i] = rp;
                r_n[i] = rn;
                e += -rp / sig_p[i] + rn / sig_n[i];
            }
            r2[i] = e;
        }
    }

    /// Solves for the full primal-dual direction into `dir` (or `dir_soc`
    /// with the second-order-correction residual `c_soc`).
    pub(crate) fn solve_direction(&mut self, soc: bool) {
        let t = Instant::now();
        let n = self.n;
        self.rhs[..n].copy_from_slice(&self.r1);
        {
            let c = if soc { &self.c_soc } else { &self.c };
            for i in 0..self.m {
                self.rhs[n + i] = if self.row_free[i] { 0.0 } else { -c[i] + self.r2_extra[i] };
            }
        }
        // The probing oracle's affine direction is only an estimate: no
        // iterative refinement (μ = 0 marks it).
        let refine = if self.mu == 0.0 { 0 } else { self.settings.refinement_steps };
        self.kkt.solve(&mut self.rhs, refine);
        self.time_solve += t.elapsed();

        let mu = self.mu;
        let mut d = if soc {
            std::mem::replace(&mut self.dir_soc, Iterate::new(0, 0))
        } else {
            std::mem::replace(&mut self.dir, Iterate::new(0, 0))
        };
        let it = &self.cur;
        // Slices of the loop's length up front: the bounds checks leave the
        // loops (one per array instead of one per entry and array).
        let (fixed, has_xl, has_xu, xl, xu) =
            (&self.fixed[..n], &self.has_xl[..n], &self.has_xu[..n], &self.xl[..n], &self.xu[..n]);
        let (x, zl, zu, rx) = (&it.x[..n], &it.zl[..n], &it.zu[..n], &self.rhs[..n]);
        let (dxv, dzl, dzu) = (&mut d.x[..n], &mut d.zl[..n], &mut d.zu[..n]);
        for j in 0..n {
            let dx = if fixed[j] { 0.0 } else { rx[j] };
            dxv[j] = dx;
            dzl[j] = if has_xl[j] {
                let sl = x[j] - xl[j];
                mu / sl - zl[j] - zl[j] / sl * dx
            } else {
                0.0
            };
            dzu[j] = if has_xu[j] {
                let su = xu[j] - x[j];
                mu / su - zu[j] + zu[j] / su * dx
            } else {
                0.0
            };
        }
        let m = self.m;
        let resto = self.resto;
        let (row_free, row_eq, row_elastic) = (&self.row_free[..m], &self.row_eq[..m], &self.row_elastic[..m]);
        let (has_gl, has_gu, gl, gu) = (&self.has_gl[..m], &self.has_gu[..m], &self.gl[..m], &self.gu[..m]);
        let (q_s, sig_s, r_p, r_n, sig_p, sig_n) =
            (&self.q_s[..m], &self.sig_s[..m], &self.r_p[..m], &self.r_n[..m], &self.sig_p[..m], &self.sig_n[..m]);
        let (is, ivl, ivu, ip, inn, izp, izn) =
            (&it.s[..m], &it.vl[..m], &it.vu[..m], &it.p[..m], &it.nn[..m], &it.zp[..m], &it.zn[..m]);
        let rl = &self.rhs[n..n + m];
        let Iterate { lam: dlam, s: dsv, vl: dvl, vu: dvu, p: dpv, nn: dnv, zp: dzp, zn: dzn, .. } = &mut d;
        let (dlam, dsv, dvl, dvu) = (&mut dlam[..m], &mut dsv[..m], &mut dvl[..m], &mut dvu[..m]);
        let (dpv, dnv, dzp, dzn) = (&mut dpv[..m], &mut dnv[..m], &mut dzp[..m], &mut dzn[..m]);
        for i in 0..m {
            if row_free[i] {
                dlam[i] = 0.0;
                dsv[i] = 0.0;
                dvl[i] = 0.0;
                dvu[i] = 0.0;
                dpv[i] = 0.0;
                dnv[i] = 0.0;
                dzp[i] = 0.0;
                dzn[i] = 0.0;
                continue;
            }
            let dl = rl[i];
            dlam[i] = dl;
            // `is_ineq(i)`; the row is not free here.
            let ineq = !row_eq[i];
            let ds = if ineq { (dl + q_s[i]) / sig_s[i] } else { 0.0 };
            dsv[i] = ds;
            dvl[i] = if ineq && has_gl[i] {
                let el = is[i] - gl[i];
                mu / el - ivl[i] - ivl[i] / el * ds
            } else {
                0.0
            };
            dvu[i] = if ineq && has_gu[i] {
                let eu = gu[i] - is[i];
                mu / eu - ivu[i] + ivu[i] / eu * ds
            } else {
                0.0
            };
            // `has_pn(i)`; the row is not free here.
            if resto || row_elastic[i] {
                let dp = (dl - r_p[i]) / sig_p[i];
                let dn = (-dl - r_n[i]) / sig_n[i];
                dpv[i] = dp;
                dnv[i] = dn;
                dzp[i] = mu / ip[i] - izp[i] - izp[i] / ip[i] * dp;
                dzn[i] = mu / inn[i] - izn[i] - izn[i] / inn[i] * dn;
            } else {
                dpv[i] = 0.0;
                dnv[i] = 0.0;
                dzp[i] = 0.0;
                dzn[i] = 0.0;
            }
        }
        if soc {
            self.dir_soc = d;
        } else {
            self.dir = d;
        }
    }

    /// Least-squares estimate of the constraint multipliers at the current
    /// point: `[[I, Jᵀ], [J, −E]] [w; λ] = [−(σ∇f − z_L + z_U); v_L − v_U]`
    /// with `E` the identity on inequality rows. Rejected (λ = 0) if
    /// ‖λ‖∞ > 1000 (IPOPT `constr_mult_init_max`).
    pub(crate) fn least_squares_multipliers(&mut self) {
        self.cur.lam.iter_mut().for_each(|l| *l = 0.0);
        if self.m == 0 {
            return;
        }
        let n = self.n;
        let (sigma, _) = self.sigma_rho(self.resto);
        for j in 0..n {
            self.diag_x[j] = 1.0;
        }
        for i in 0..self.m {
            self.diag_c[i] = if self.row_free[i] || self.is_ineq(i) { -1.0 } else { 0.0 };
        }
        self.kkt.assemble(None, &self.jac, &self.diag_x, &self.diag_c);
        let st = self.settings.static_regularization.max(1e-12);
        let t = Instant::now();
        let inertia = self.kkt.factorize(0.0, st, st);
        self.time_factor += t.elapsed();
        if inertia != Inertia::Correct {
            return;
        }
        let it = &self.cur;
        for j in 0..n {
            self.rhs[j] = if self.fixed[j] { 0.0 } else { -(sigma * self.grad[j] - it.zl[j] + it.zu[j]) };
        }
        for i in 0..self.m {
            self.rhs[n + i] = if self.is_ineq(i) { it.vl[i] - it.vu[i] } else { 0.0 };
        }
        let t = Instant::now();
        self.kkt.solve(&mut self.rhs, self.settings.refinement_steps);
        self.time_solve += t.elapsed();
        let lam = &self.rhs[n..];
        if norm_inf(lam) <= 1e3 && lam.iter().all(|v| v.is_finite()) {
            for i in 0..self.m {
                self.cur.lam[i] = if self.row_free[i] { 0.0 } else { lam[i] };
            }
        }
    }

    /// Safeguard `μ/(κσ d) <= z <= κσ μ/d` on all bound multipliers.
    pub(crate) fn clip_multipliers(&mut self) {
        let mu = self.mu;
        let clip = |z: &mut f64, d: f64| {
            let d = d.max(1e-300);
            *z = z.clamp(mu / (KAPPA_SIGMA * d), KAPPA_SIGMA * mu / d);
        };
        let it = &mut self.cur;
        let (n, m) = (self.n, self.m);
        // Slices of the loop's length up front (bounds checks out of the
        // loops, as in `solve_direction`).
        let (fixed, has_xl, has_xu, xl, xu) =
            (&self.fixed[..n], &self.has_xl[..n], &self.has_xu[..n], &self.xl[..n], &self.xu[..n]);
        let Iterate { x, zl, zu, s, vl, vu, p, nn, zp, zn, .. } = it;
        let (x, zl, zu) = (&x[..n], &mut zl[..n], &mut zu[..n]);
        for j in 0..n {
            if fixed[j] {
                continue;
            }
            if has_xl[j] {
                clip(&mut zl[j], x[j] - xl[j]);
            }
            if has_xu[j] {
                clip(&mut zu[j], xu[j] - x[j]);
            }
        }
        let (row_free, row_eq, row_elastic) = (&self.row_free[..m], &self.row_eq[..m], &self.row_elastic[..m]);
        let (has_gl, has_gu, gl, gu) = (&self.has_gl[..m], &self.has_gu[..m], &self.gl[..m], &self.gu[..m]);
        let (s, vl, vu) = (&s[..m], &mut vl[..m], &mut vu[..m]);
        let (p, nn, zp, zn) = (&p[..m], &nn[..m], &mut zp[..m], &mut zn[..m]);
        let resto = self.resto;
        for i in 0..m {
            if !row_eq[i] && !row_free[i] {
                if has_gl[i] {
                    clip(&mut vl[i], s[i] - gl[i]);
                }
                if has_gu[i] {
                    clip(&mut vu[i], gu[i] - s[i]);
                }
            }
            if !row_free[i] && (resto || row_elastic[i]) {
                clip(&mut zp[i], p[i]);
                clip(&mut zn[i], nn[i]);
            }
        }
    }

    // ------------------------------------------------------------------
    // Result.

    fn finish<P: NlpProblem + ?Sized>(&mut self, prob: &mut P, status: Status, iters: usize) {
        let a = self.ev.obj_scale;
        if !self.f_valid {
            self.f = self.ev.objective(prob, &self.cur.x);
            self.f_valid = true;
        }
        self.update_residuals();
        let mut status = status;
        let viol = self.violation_total_inf();
        if matches!(status, Status::Solved | Status::AlmostSolved)
            && self.settings.elastic
            && viol > self.settings.constr_viol_tol
        {
            status = Status::SolvedElastic;
        }
        let sol = &mut self.solution;
        sol.x.copy_from_slice(&self.cur.x);
        for i in 0..self.m {
            sol.lambda[i] = if self.row_free[i] { 0.0 } else { self.cur.lam[i] * self.ev.con_scale[i] / a };
        }
        for j in 0..self.n {
            if self.fixed[j] {
                let r = (self.grad[j] + self.jtl[j]) / a;
                sol.z_l[j] = r.max(0.0);
                sol.z_u[j] = (-r).max(0.0);
            } else {
                sol.z_l[j] = if self.has_xl[j] { self.cur.zl[j] / a } else { 0.0 };
                sol.z_u[j] = if self.has_xu[j] { self.cur.zu[j] / a } else { 0.0 };
            }
        }
        let mut elastic = 0.0;
        if !self.resto {
            for i in 0..self.m {
                if self.has_pn(i) {
                    elastic += (self.cur.p[i] + self.cur.nn[i]) / self.ev.con_scale[i];
                }
            }
        }
        let info = &mut self.info;
        info.status = status;
        info.iterations = iters;
        info.restoration_iterations = self.resto_iters;
        info.objective = self.f / a;
        info.primal_infeasibility = viol;
        info.mu = self.mu;
        info.regularization = self.last_delta_w;
        info.elastic_violation = elastic;
        info.evaluations = self.ev.counts;
    }

    /// Copies the current iterate into `central` (problem units).
    #[cold]
    #[inline(never)]
    fn save_central(&mut self) {
        let a = self.ev.obj_scale;
        let c = &mut self.central;
        c.x.copy_from_slice(&self.cur.x);
        for i in 0..self.m {
            c.lambda[i] = if self.row_free[i] { 0.0 } else { self.cur.lam[i] * self.ev.con_scale[i] / a };
        }
        for j in 0..self.n {
            c.z_l[j] = if self.has_xl[j] { self.cur.zl[j] / a } else { 0.0 };
            c.z_u[j] = if self.has_xu[j] { self.cur.zu[j] / a } else { 0.0 };
        }
        self.central_valid = true;
        self.pause_pending = self.settings.pause_at_central_point;
    }

    /// Max violation of constraint and variable bounds (problem units).
    fn violation_total_inf(&self) -> f64 {
        let mut v = self.violation_orig_inf();
        for j in 0..self.n {
            let x = self.cur.x[j];
            v = v.max(self.ux_lo[j] - x).max(x - self.ux_hi[j]);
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
