//! Solver settings.

use std::time::Duration;

/// Barrier parameter update rule ([`Settings::barrier`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Barrier {
    /// Monotone Fiacco–McCormick: μ is decreased (μ ← max(μ_min, min(κ_μ μ, μ^θ_μ)))
    /// only once the barrier problem is solved to `κ_ε μ`.
    Monotone,
    /// IPOPT's adaptive ("free") rule with the probing oracle: every iteration
    /// an affine-scaling (μ = 0) direction is computed with the same
    /// factorisation and μ = σ·(average complementarity), σ = (μ_aff/μ_avg)³
    /// (at most 100); the monotone rule decides an iteration whose primal
    /// affine step is below 0.5. Falls back to the monotone rule (from the
    /// current μ) when the optimality error has not dropped below 0.9999×
    /// the largest of its last 4 reference values, and returns to the free
    /// mode once it has. Costs one extra KKT solve per iteration (without
    /// iterative refinement). On the S1–S6 one-shots it takes a few per cent
    /// more iterations in total than the monotone rule (fewer on S3/S5, more
    /// on S4), with the same optima.
    Adaptive,
    /// [`Barrier::Adaptive`] for warm starts, [`Barrier::Monotone`] for cold
    /// ones. Warm receding-horizon re-solves take fewer iterations and
    /// instructions than with the monotone rule, but the one-shots' warm
    /// refinement rounds take slightly more instructions, so it is not the
    /// default.
    AdaptiveWarm,
}

/// Solver settings. Construct with `Settings { field: value, ..Default::default() }`.
///
/// The defaults follow IPOPT where a counterpart exists.
#[derive(Clone, Debug)]
pub struct Settings {
    /// Tolerance on the scaled overall optimality error (dual infeasibility,
    /// primal infeasibility and complementarity, IPOPT's `tol`).
    pub tolerance: f64,
    /// Absolute tolerance on the constraint violation (in the problem's own
    /// units, after unscaling) required for [`Status::Solved`](crate::Status::Solved).
    pub constr_viol_tol: f64,
    /// Absolute tolerance on the (unscaled) dual infeasibility for `Solved`.
    pub dual_inf_tol: f64,
    /// Absolute tolerance on the (unscaled) complementarity for `Solved`.
    pub compl_inf_tol: f64,
    /// "Acceptable" tolerance: if the scaled error stays below this for
    /// `acceptable_iter` consecutive iterations the solver stops with
    /// [`Status::AlmostSolved`](crate::Status::AlmostSolved). Also used to
    /// classify the final iterate when a limit is hit.
    pub acceptable_tolerance: f64,
    /// Constraint-violation part of the acceptable test.
    pub acceptable_constr_viol_tol: f64,
    /// Consecutive acceptable iterations before stopping (0 disables).
    pub acceptable_iter: usize,
    /// Maximum number of iterations (including restoration iterations).
    pub max_iter: usize,
    /// Wall-clock budget per `solve` call. The budget is checked at the start
    /// of every iteration, so a solve overruns it by at most one iteration.
    pub max_time: Option<Duration>,
    /// Initial barrier parameter for a cold start.
    pub mu_init: f64,
    /// Initial barrier parameter for a warm start ([`Start::Warm`](crate::Start::Warm)).
    pub warm_start_mu: f64,
    /// Relative push of a warm-start point away from its bounds.
    pub warm_start_bound_push: f64,
    /// Lower bound for warm-start bound multipliers.
    pub warm_start_mult_push: f64,
    /// Save the iterate at which the monotone barrier update first takes μ
    /// below `warm_start_mu` ([`Solver::central_solution`](crate::Solver::central_solution)):
    /// a well-centred start for a warm solve of a *changed* problem (the
    /// clearance refinement rounds of horizon-ocp). Costs one copy of x and
    /// the multipliers per solve; off by default, so re-solves that do not
    /// use it (receding horizon) do not pay for it.
    pub keep_central_point: bool,
    /// With `keep_central_point`: return [`Status::Paused`](crate::Status::Paused)
    /// right after the central point is saved, so the caller can inspect it
    /// (the clearance refinement of horizon-ocp checks the trajectory there
    /// and, when it needs more check points, moves on to the next round
    /// without finishing this one); [`Solver::resume`](crate::Solver::resume)
    /// continues. Off by default.
    pub pause_at_central_point: bool,
    /// Relative push of a cold-start point into the interior (IPOPT `bound_push`).
    pub bound_push: f64,
    /// Absolute push of a cold-start point into the interior relative to the
    /// width of the bound interval (IPOPT `bound_frac`).
    pub bound_frac: f64,
    /// Relative relaxation of all bounds (IPOPT `bound_relax_factor`).
    pub bound_relax_factor: f64,
    /// Estimate the initial constraint multipliers by least squares on a cold start.
    pub least_squares_init: bool,
    /// Gradient-based scaling of objective and constraints (IPOPT's
    /// `nlp_scaling_method = gradient-based`, max gradient 100).
    pub scaling: bool,
    /// Minimal fraction-to-the-boundary parameter τ_min.
    pub tau_min: f64,
    /// Barrier parameter update rule.
    pub barrier: Barrier,
    /// Monotone barrier update: μ ← max(μ_min, min(κ_μ μ, μ^θ_μ)).
    pub mu_linear_decrease: f64,
    /// Superlinear exponent θ_μ of the barrier update.
    pub mu_superlinear_decrease: f64,
    /// Barrier subproblem tolerance factor κ_ε.
    pub barrier_tol_factor: f64,
    /// Enable second-order corrections in the filter line search.
    pub second_order_correction: bool,
    /// Maximum number of second-order corrections per iteration.
    pub max_soc: usize,
    /// Static regularisation of the constraint block (keeps the no-pivoting
    /// LDLᵀ well defined; removed again by iterative refinement).
    pub static_regularization: f64,
    /// Maximum number of iterative refinement steps per KKT solve.
    pub refinement_steps: usize,
    /// Solve the ℓ1-elastic problem: inequality constraints (and equalities if
    /// `elastic_equalities`) get nonnegative elastic slacks penalised by
    /// `elastic_penalty`. Gives the least-violating point of an infeasible
    /// problem ([`Status::SolvedElastic`](crate::Status::SolvedElastic)).
    pub elastic: bool,
    /// Also relax equality constraints in elastic mode.
    pub elastic_equalities: bool,
    /// ℓ1 penalty ρ on the elastic slacks (in scaled units).
    pub elastic_penalty: f64,
    /// ℓ1 penalty of the feasibility restoration phase.
    pub restoration_penalty: f64,
    /// Capacity of the filter (entries are preallocated).
    pub filter_capacity: usize,
    /// Print one line per iteration to stderr.
    pub verbose: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            tolerance: 1e-8,
            constr_viol_tol: 1e-6,
            dual_inf_tol: 1.0,
            compl_inf_tol: 1e-4,
            acceptable_tolerance: 1e-6,
            acceptable_constr_viol_tol: 1e-2,
            acceptable_iter: 15,
            max_iter: 3000,
            max_time: None,
            mu_init: 0.1,
            warm_start_mu: 1e-5,
            warm_start_bound_push: 1e-6,
            warm_start_mult_push: 1e-6,
            keep_central_point: false,
            pause_at_central_point: false,
            bound_push: 1e-2,
            bound_frac: 1e-2,
            bound_relax_factor: 1e-8,
            least_squares_init: true,
            scaling: true,
            tau_min: 0.99,
            barrier: Barrier::Monotone,
            mu_linear_decrease: 0.2,
            mu_superlinear_decrease: 1.5,
            barrier_tol_factor: 10.0,
            second_order_correction: true,
            max_soc: 4,
            static_regularization: 1e-7,
            refinement_steps: 3,
            elastic: false,
            elastic_equalities: false,
            elastic_penalty: 1e3,
            restoration_penalty: 1e3,
            filter_capacity: 512,
            verbose: false,
        }
    }
}
