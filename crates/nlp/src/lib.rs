//! # horizon-nlp — sparse nonlinear programming for real-time motion planning
//!
//! A primal-dual interior-point solver in the style of IPOPT
//! (Wächter & Biegler, *Math. Prog.* 106, 2006) on a sparse LDLᵀ
//! (our own up-looking simplicial factorisation; faer's supernodal one for
//! dense factors), built for repeated solves of one problem shape without
//! allocation.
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
//!
//! ## Modules
//!
//! * [`problem`]: the [`NlpProblem`] trait a transcription implements;
//! * [`settings`]: [`Settings`] and the [`Barrier`] rule;
//! * [`solution`]: [`Start`], [`Solution`], [`Info`] with [`Timings`] and
//!   [`Evaluations`];
//! * [`status`]: [`Status`]; [`error`]: [`SetupError`];
//! * `solver` (internal): the [`Solver`], built of typed parts each in its own
//!   file (bounds, variables, residuals, barrier, Newton direction, line
//!   search, restoration, per-call report); its module documentation
//!   describes the algorithm (internal formulation, KKT system, inertia
//!   correction, globalisation);
//! * `kkt` (internal): the sparse KKT matrix (pattern, assembly, refinement)
//!   and its LDLᵀ backends behind one trait;
//! * `eval`, `filter`, `iterate` (internal): scaled problem evaluation, the
//!   line-search filter, iterate storage.

#![warn(missing_docs)]
// Numerical kernels index several parallel arrays; `!(a < b)` comparisons are
// deliberate (they are true for NaN, which must be rejected).
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

pub mod error;
mod eval;
mod filter;
mod iterate;
mod kkt;
pub mod problem;
pub mod settings;
pub mod solution;
mod solver;
pub mod status;

pub use error::SetupError;
pub use problem::NlpProblem;
pub use settings::{Barrier, Settings};
pub use solution::{Evaluations, Info, Solution, Start, Timings};
pub use solver::Solver;
pub use status::Status;
