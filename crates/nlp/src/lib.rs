//! # horizon-nlp — sparse nonlinear programming for real-time motion planning
//!
//! A primal-dual interior-point solver in the style of IPOPT
//! (Wächter & Biegler, *Math. Prog.* 106, 2006) on top of faer's sparse
//! LDLᵀ, built for repeated solves of one problem shape without allocation.
//!
//! ```text
//!   minimise    f(x)
//!   subject to  g_lo <= g(x) <= g_hi      (equality where g_lo == g_hi)
//!               x_lo <= x    <= x_hi
//! ```
//!
//! ## Usage
//!
//! ```no_run
//! # use std::sync::atomic::AtomicBool;
//! # use horizon_nlp::*;
//! # fn demo<P: NlpProblem>(mut problem: P, x0: Vec<f64>) -> Result<(), SetupError> {
//! let settings = Settings { tolerance: 1e-8, max_iter: 200, ..Default::default() };
//! let mut solver = Solver::new(&problem, settings)?;   // structure + symbolic analysis, once
//! let cancel = AtomicBool::new(false);
//! let info = solver.solve(&mut problem, &Start::Cold(&x0), &cancel);
//! if info.status.is_success() {
//!     let prev = solver.solution().clone();
//!     // ... new data arrives; re-solve warm, no allocation:
//!     let info = solver.solve(&mut problem, &Start::Warm(&prev), &cancel);
//! }
//! # Ok(()) }
//! ```
//!
//! ## Sign convention
//!
//! IPOPT's: `L = f(x) + λᵀ g(x) − z_Lᵀ(x − x_lo) + z_Uᵀ(x − x_hi)`,
//! `z_L, z_U >= 0`; at a solution `∇f + Jᵀλ − z_L + z_U = 0`. A constraint
//! active at its upper bound has `λ_i >= 0`, at its lower bound `λ_i <= 0`.
//! [`Solution`] holds λ, z_L, z_U in the problem's own units; fixed
//! variables (`x_lo == x_hi`) get the bound multiplier that closes the
//! stationarity residual.
//!
//! ## Internal formulation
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
//! ## The KKT system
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
//! ## Regularisation and inertia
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
//! ## Globalisation
//!
//! * barrier update: monotone Fiacco–McCormick,
//!   `μ ← max(μ_min, min(κ_μ μ, μ^θ_μ))` once the barrier problem is solved
//!   to `κ_ε μ` (repeated while it holds), `τ = max(τ_min, 1 − μ)`; or,
//!   with [`Settings::barrier`] = [`Barrier::Adaptive`] (or `AdaptiveWarm`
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
//!
//! ## Warm start
//!
//! [`Start::Warm`] takes a previous [`Solution`] (x, λ, z_L, z_U). The point
//! is pushed into the bounds only by `warm_start_bound_push`, bound
//! multipliers are floored at `warm_start_mult_push`, slack multipliers are
//! derived from λ, and the barrier parameter starts at `warm_start_mu`
//! (default 1e-5) instead of `mu_init` (0.1), so a good guess is not
//! destroyed by re-centring. From an exact solution the solver stops after
//! at most a few iterations (tested: <= 3).
//!
//! Two aids for warm-starting a *changed* problem (horizon-ocp's clearance
//! refinement rounds add rows between solves):
//! * a NaN in the warm `Solution::lambda` marks a row without an estimate
//!   (a new row); its slack and multiplier start on the central path at
//!   `warm_start_mu` instead of at the bound;
//! * with [`Settings::keep_central_point`] the solver keeps the iterate at
//!   which μ first fell below `warm_start_mu` ([`Solver::central_solution`]):
//!   a well-centred start for the next, related problem, where the
//!   optimum's own multipliers (complementarity ≈ 1e-7) would make the
//!   active rows too stiff to move.
//!
//! ## Elastic mode
//!
//! With `Settings::elastic`, each inequality row (and equality rows if
//! `elastic_equalities`) becomes `g_i(x) − s_i − p_i + n_i = 0` with
//! `p_i, n_i >= 0` and `ρ Σ(p_i + n_i)` added to the objective. The elastic
//! variables are eliminated into `D`, so the shape — and the symbolic
//! factorisation — stays the same. When the original constraints cannot be
//! met (e.g. an obstacle already inside a link's ellipse at the fixed
//! initial state) the result is the least-violating point with status
//! [`Status::SolvedElastic`] and the true violation in
//! [`Info::primal_infeasibility`]; a feasible problem gives
//! [`Status::Solved`] as usual.
//!
//! ## Real-time behaviour
//!
//! * `solve` performs no heap allocation (tested with a counting global
//!   allocator), provided the problem callbacks do not allocate;
//! * the `cancel` flag and `Settings::max_time` are checked at the start of
//!   every iteration, so a solve overruns its budget by at most one
//!   iteration ([`Status::Cancelled`], [`Status::MaxTime`] return the
//!   current iterate); `max_iter` gives [`Status::MaxIterations`];
//! * [`Info`] reports iterations, evaluation counts, factorisations and the
//!   time spent in evaluation, factorisation and triangular solves.

// Numerical kernels index several parallel arrays; `!(a < b)` comparisons are
// deliberate (they are true for NaN, which must be rejected).
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

mod eval;
mod filter;
mod iterate;
mod kkt;
pub mod problem;
pub mod settings;
pub mod solution;
mod solver;
pub mod status;

pub use problem::NlpProblem;
pub use settings::{Barrier, Settings};
pub use solution::{Evaluations, Info, Solution, Start, Timings};
pub use solver::Solver;
pub use status::Status;

/// Errors of [`Solver::new`].
#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    /// Inconsistent sparsity structure (index out of range, Hessian entry
    /// outside the lower triangle, no variables).
    #[error("invalid problem structure: {0}")]
    Structure(String),
    /// The symbolic factorisation failed (out of memory or index overflow).
    #[error("KKT symbolic factorization failed: {0}")]
    Factorization(String),
}
