//! Results of a solve: the primal-dual [`Solution`], the [`Info`] report and
//! the [`Start`] options.

use std::time::Duration;

use crate::Status;

/// A primal-dual point in the problem's own (unscaled) units.
///
/// Sign convention (IPOPT's): the Lagrangian is
/// `L = f(x) + λᵀ g(x) − z_Lᵀ (x − x_lo) + z_Uᵀ (x − x_hi)` with `z_L, z_U >= 0`,
/// so at a solution `∇f + Jᵀλ − z_L + z_U = 0`. A constraint active at its
/// upper bound has `λ_i >= 0`, at its lower bound `λ_i <= 0`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Solution {
    /// Primal variables.
    pub x: Vec<f64>,
    /// Constraint multipliers λ (length `num_cons`). As a warm start, NaN
    /// marks a row without an estimate (see [`Start::Warm`]).
    pub lambda: Vec<f64>,
    /// Lower-bound multipliers z_L >= 0 (zero where there is no lower bound).
    pub z_l: Vec<f64>,
    /// Upper-bound multipliers z_U >= 0 (zero where there is no upper bound).
    pub z_u: Vec<f64>,
}

impl Solution {
    /// A zero solution of the given shape.
    pub fn zeros(n: usize, m: usize) -> Self {
        Self { x: vec![0.0; n], lambda: vec![0.0; m], z_l: vec![0.0; n], z_u: vec![0.0; n] }
    }
}

/// Where a solve starts.
#[derive(Clone, Copy, Debug)]
pub enum Start<'a> {
    /// Cold start from a primal guess: the point is pushed into the bounds,
    /// bound multipliers start at 1, constraint multipliers at a least-squares
    /// estimate, μ at `Settings::mu_init`.
    Cold(&'a [f64]),
    /// Warm start from a previous primal-dual point (e.g. the shifted previous
    /// receding-horizon solution). Multipliers are reused, the point is pushed
    /// only by `warm_start_bound_push`, and μ starts at `Settings::warm_start_mu`.
    ///
    /// A constraint row whose λ is NaN has no estimate (e.g. a row added
    /// since the previous solve): it gets λ = 0 and, if it is an inequality,
    /// a slack 0.3·sqrt(μ) inside its bound (or g(x) if that is farther
    /// inside) with the central-path bound multiplier μ / (slack − bound).
    /// Rows with a finite λ get the slack g(x) (pushed into the bounds) and
    /// the multiplier max(±λ, `warm_start_mult_push`). A good point to start
    /// from after the problem changed is [`Solver::central_solution`](crate::Solver::central_solution).
    Warm(&'a Solution),
}

/// Wall-clock time spent in the phases of a solve.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Timings {
    /// Whole `solve` call.
    pub total: Duration,
    /// Problem callbacks (objective, gradient, constraints, Jacobian, Hessian).
    pub evaluation: Duration,
    /// Numeric KKT factorisations (including inertia correction retries).
    pub factorization: Duration,
    /// KKT triangular solves (including iterative refinement).
    pub kkt_solve: Duration,
}

/// Evaluation counters.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Evaluations {
    /// Objective evaluations.
    pub objective: usize,
    /// Gradient evaluations.
    pub gradient: usize,
    /// Constraint evaluations.
    pub constraints: usize,
    /// Jacobian evaluations.
    pub jacobian: usize,
    /// Hessian evaluations.
    pub hessian: usize,
}

/// Report of a solve. All quantities are in the problem's own (unscaled) units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Info {
    /// Termination status.
    pub status: Status,
    /// Iterations taken (restoration iterations included).
    pub iterations: usize,
    /// Of which in the feasibility restoration phase.
    pub restoration_iterations: usize,
    /// Objective f(x) at the returned point.
    pub objective: f64,
    /// Maximal violation of the constraint bounds g_lo <= g(x) <= g_hi at the
    /// returned point (and of the variable bounds, which the iterates keep up
    /// to the bound relaxation). In elastic mode this is the true violation,
    /// not that of the relaxed problem.
    pub primal_infeasibility: f64,
    /// Max-norm of the gradient of the Lagrangian.
    pub dual_infeasibility: f64,
    /// Max-norm of the complementarity products.
    pub complementarity: f64,
    /// Scaled overall optimality error (what `tolerance` is compared with).
    pub overall_error: f64,
    /// Barrier parameter at the end.
    pub mu: f64,
    /// Last primal Hessian regularisation δw used (0 if none was needed).
    pub regularization: f64,
    /// Sum of the elastic slacks (elastic mode, problem units), 0 otherwise.
    pub elastic_violation: f64,
    /// Evaluation counters.
    pub evaluations: Evaluations,
    /// Numeric KKT factorisations.
    pub factorizations: usize,
    /// KKT solves.
    pub kkt_solves: usize,
    /// Time per phase.
    pub timings: Timings,
}

impl Default for Info {
    fn default() -> Self {
        Self {
            status: Status::Unsolved,
            iterations: 0,
            restoration_iterations: 0,
            objective: f64::NAN,
            primal_infeasibility: f64::NAN,
            dual_infeasibility: f64::NAN,
            complementarity: f64::NAN,
            overall_error: f64::NAN,
            mu: f64::NAN,
            regularization: 0.0,
            elastic_violation: 0.0,
            evaluations: Evaluations::default(),
            factorizations: 0,
            kkt_solves: 0,
            timings: Timings::default(),
        }
    }
}
