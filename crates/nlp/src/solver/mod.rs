//! The primal-dual interior-point solver: the [`Solver`] and its parts.
//!
//! The solver is built of a few typed parts, each in its own file with the
//! steps that work on it:
//!
//! | file | part | steps |
//! |---|---|---|
//! | `setup.rs` | — | [`Solver::new`], [`Solver::with_ordering`]: structure, KKT pattern, work memory |
//! | `bounds.rs` | [`Bounds`] | the problem's bounds, their internal (relaxed, scaled) form, row and variable classes |
//! | `start.rs` | — | bounds classification, scaling and the starting point (cold or warm) |
//! | `variables.rs` | [`Variables`] | the current and trial iterates and the search directions |
//! | `residuals.rs` | [`Values`] | function values, constraint residual, θ, optimality error |
//! | `iteration.rs` | — | the main loop and its termination tests |
//! | `barrier.rs` | [`BarrierState`] | barrier parameter μ: monotone and adaptive rules, probing oracle |
//! | `direction.rs` | [`Newton`] | KKT assembly, inertia correction, right-hand side, Newton step |
//! | `multipliers.rs` | — | least-squares constraint multipliers, multiplier safeguard |
//! | `linesearch.rs` | [`LineSearchState`] | filter line search with second-order corrections |
//! | `restoration.rs` | [`Restoration`] | feasibility restoration phase |
//! | `elastic.rs` | — | elastic (ℓ1-penalised) rows |
//! | `report.rs` | [`CallState`] | per-call counters and pause state; the solution and [`Info`] |
//!
//! The sparse KKT matrix and its LDLᵀ factorisation are `crate::kkt`.
//!
//! ## The algorithm
//!
//! ### Internal formulation
//!
//! Every constraint row with `g_lo < g_hi` gets a slack `s_i` with bounds
//! `[g_lo, g_hi]` and the constraint `g_i(x) − s_i = 0`; equality rows keep
//! `s_i = g_lo` fixed; rows with no finite bound are ignored (λ = 0).
//! Variables with `x_lo == x_hi` are removed from the step computation
//! (IPOPT's `make_parameter`). All other bounds are relaxed by
//! `bound_relax_factor` (1e-8, relative) and handled by log barriers with
//! primal-dual multipliers (z for x-bounds, v for slack bounds).
//! Objective and constraints are scaled by IPOPT's gradient-based rule
//! (max gradient 100 at the starting point); everything reported is
//! unscaled.
//!
//! ### The KKT system
//!
//! The Newton step of the barrier problem is computed from the *reduced*
//! symmetric indefinite system of dimension `n + m`
//!
//! ```text
//!   [ W + Σx + δw I          Jᵀ      ] [Δx]   [ −(∇φ + Jᵀλ)            ]
//!   [      J           −(D + δc I)   ] [Δλ] = [ −c + (eliminated terms) ]
//! ```
//!
//! `W` is the Hessian of the Lagrangian supplied by the problem, `Σx` the
//! primal-dual barrier Hessian of the variable bounds, and `D` diagonal: the
//! slack, bound-multiplier (and elastic) variables are eliminated row by row
//! (`D_i = 1/Σs_i (+ 1/Σp_i + 1/Σn_i)`, 0 for equalities). The pattern —
//! Hessian triplets, Jacobian triplets and the *full diagonal* (so no
//! structurally zero pivot exists) — is built once in [`Solver::new`], with
//! scatter maps from the problem's triplet order into the CSC value array;
//! the AMD ordering and symbolic Cholesky analysis (simplicial or
//! supernodal, chosen by faer) are done once too. Every iteration only
//! scatters values and runs faer's numeric LDLᵀ (no pivoting) into
//! preallocated storage with a preallocated `MemBuffer`.
//!
//! ### Regularisation and inertia
//!
//! The constraint block always carries a static regularisation
//! `δc = static_regularization` (1e-7), which makes the no-pivoting LDLᵀ
//! well defined for any ordering; iterative refinement against the
//! unregularised matrix removes its effect on the step. The inertia is read
//! from the signs of D: the step is accepted only with exactly `n` positive
//! and `m` negative pivots (which guarantees a descent direction for the
//! barrier problem, the reduced Hessian being positive definite). Otherwise
//! IPOPT's Algorithm IC increases `δw` (first trial 1e-4 or `δw_last/3`,
//! then ×100 / ×8); a singular matrix also adds `δc = 1e-8 μ^{1/4}`.
//!
//! ### Globalisation
//!
//! * barrier update: monotone Fiacco–McCormick,
//!   `μ ← max(μ_min, min(κ_μ μ, μ^θ_μ))` once the barrier problem is solved
//!   to `κ_ε μ` (repeated while it holds), `τ = max(τ_min, 1 − μ)`; or,
//!   with [`Settings::barrier`] = [`Barrier::Adaptive`](crate::Barrier::Adaptive) (or `AdaptiveWarm`
//!   for warm starts only), IPOPT's adaptive rule with the probing oracle
//!   and a KKT-error progress test falling back to the monotone rule;
//! * fraction-to-the-boundary rule for primal and (separately) bound
//!   multiplier steps; multiplier safeguard `κ_σ = 1e10`;
//! * filter line search (θ = ‖c‖₁, φ = barrier function with one-sided
//!   bound damping), switching condition / Armijo for f-type steps,
//!   sufficient decrease otherwise, second-order corrections (up to 4) when
//!   the first trial increases θ, tiny-step detection;
//! * feasibility restoration phase (IPOPT's ℓ1 restoration problem with
//!   proximal term) solved by the same iteration and the same KKT pattern;
//!   if it converges to an infeasible stationary point of the violation the
//!   status is [`Status::Infeasible`].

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
use crate::solution::{Info, Solution, Start};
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
