//! The primal-dual interior-point solver: the [`Solver`] and its parts.
//!
//! The solver is built of a few typed parts, each in its own file with the
//! steps that work on it:
//!
//! | file | part | steps |
//! |---|---|---|
//! | `setup.rs` | — | [`Solver::new`], [`Solver::with_ordering`]: structure, KKT pattern, work memory |
//! | `bounds.rs` | [`Bounds`](bounds::Bounds) | the problem's bounds, their internal (relaxed, scaled) form, row and variable classes |
//! | `start.rs` | — | bounds classification, scaling and the starting point (cold or warm) |
//! | `variables.rs` | [`Variables`](variables::Variables) | the current and trial iterates and the search directions |
//! | `residuals.rs` | [`Values`](residuals::Values) | function values, constraint residual, θ, optimality error |
//! | `iteration.rs` | — | the main loop and its termination tests |
//! | `barrier.rs` | [`BarrierState`](barrier::BarrierState) | barrier parameter μ: monotone and adaptive rules, probing oracle |
//! | `direction.rs` | [`Newton`](direction::Newton) | KKT assembly, inertia correction, right-hand side, Newton step |
//! | `multipliers.rs` | — | least-squares constraint multipliers, multiplier safeguard |
//! | `linesearch.rs` | [`LineSearchState`](linesearch::LineSearchState) | filter line search with second-order corrections |
//! | `restoration.rs` | [`Restoration`](restoration::Restoration) | feasibility restoration phase |
//! | `elastic.rs` | — | elastic (ℓ1-penalised) rows |
//! | `report.rs` | [`CallState`](report::CallState) | per-call counters and pause state; the solution and [`Info`] |
//!
//! The sparse KKT matrix and its LDLᵀ factorisation are [`crate::kkt`].

mod barrier;
mod bounds;
mod direction;
mod elastic;
mod iteration;
mod linesearch;
mod multipliers;
mod report;
mod residuals;
mod restoration;
mod setup;
mod start;
mod variables;

use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use crate::eval::Evaluator;
use crate::kkt::Kkt;
use crate::solution::{Info, Solution, Start, Timings};
use crate::{NlpProblem, Settings, Status};

use barrier::BarrierState;
use bounds::Bounds;
use direction::Newton;
use linesearch::LineSearchState;
use report::CallState;
use residuals::Values;
use restoration::Restoration;
use variables::Variables;

/// A sparse primal-dual interior-point solver for one problem shape.
///
/// Create it once per problem structure with [`Solver::new`] (sparsity
/// pattern, AMD ordering, symbolic factorisation and every work vector are
/// set up there), then call [`Solver::solve`] as often as needed with new
/// data, bounds and starting points. `solve` does not allocate.
pub struct Solver {
    pub(crate) settings: Settings,
    /// Number of variables and of constraint rows.
    pub(crate) n: usize,
    pub(crate) m: usize,
    /// The problem's Hessian (lower triangle) and Jacobian triplet structures.
    pub(crate) hess_struct: Vec<(usize, usize)>,
    pub(crate) jac_struct: Vec<(usize, usize)>,
    /// The reduced KKT matrix and its factorisation.
    pub(crate) kkt: Kkt,
    /// Scaled, counted and timed problem evaluation.
    pub(crate) ev: Evaluator,
    pub(crate) bounds: Bounds,
    pub(crate) values: Values,
    pub(crate) vars: Variables,
    pub(crate) newton: Newton,
    pub(crate) barrier: BarrierState,
    pub(crate) ls: LineSearchState,
    pub(crate) restoration: Restoration,
    pub(crate) call: CallState,
    /// The result of the last call (problem units).
    pub(crate) solution: Solution,
    /// The iterate saved when μ first dropped below `warm_start_mu` (see
    /// [`Solver::central_solution`]), problem units, and whether it is set.
    pub(crate) central: Solution,
    pub(crate) central_valid: bool,
    /// The report of the last call.
    pub(crate) info: Info,
}

impl Solver {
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
        self.call.pause_pending = false;
        self.call.paused_iters = 0;
        self.call.paused_elapsed = Duration::ZERO;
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
        if !self.call.paused {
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
        self.call.time_factor = Duration::ZERO;
        self.call.time_solve = Duration::ZERO;
        self.restoration.iters = 0;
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
        self.call.paused = status == Status::Paused;
        if self.call.paused {
            self.call.paused_iters += iters;
            self.call.paused_elapsed += t0.elapsed();
        }
        self.finish(problem, status, iters);
        self.info.factorizations = self.kkt.factorizations - fact0;
        self.info.kkt_solves = self.kkt.solves - solves0;
        self.info.timings = Timings {
            total: t0.elapsed(),
            evaluation: self.ev.time,
            factorization: self.call.time_factor,
            kkt_solve: self.call.time_solve,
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
}
