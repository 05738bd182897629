//! Termination status.

/// Why the solver stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Status {
    /// Not solved yet (no `solve` call has finished).
    Unsolved,
    /// Converged to a point satisfying the optimality conditions within
    /// `tolerance`, with constraint violation below `constr_viol_tol`.
    Solved,
    /// Converged only to the `acceptable_tolerance` level (or stopped by a
    /// limit at an iterate that satisfies it).
    AlmostSolved,
    /// Elastic mode: the ℓ1-penalised problem was solved but the original
    /// constraints are violated; `Info::primal_infeasibility` is the maximal
    /// violation of the returned least-violating point. The point is optimal
    /// for the elastic problem, not feasible for the original one.
    SolvedElastic,
    /// The feasibility restoration phase converged to a stationary point of
    /// the constraint violation that is not feasible: the problem is
    /// (locally) infeasible. The returned point is a local minimiser of the
    /// violation; `Info::primal_infeasibility` is its violation.
    Infeasible,
    /// The feasibility restoration phase failed to make progress (neither a
    /// feasible point nor a certificate of infeasibility was found).
    RestorationFailed,
    /// `max_iter` iterations were taken without convergence.
    MaxIterations,
    /// The wall-clock budget was exhausted (checked once per iteration).
    MaxTime,
    /// The cancellation flag was raised; the current iterate is returned.
    Cancelled,
    /// Stopped on request at the central point
    /// ([`Settings::pause_at_central_point`](crate::Settings::pause_at_central_point));
    /// [`Solver::resume`](crate::Solver::resume) continues the same solve.
    /// The returned point is that iterate, not an optimum.
    Paused,
    /// Non-finite function values at the starting point, a KKT system that
    /// could not be regularised, or a step that became too small far from a
    /// solution.
    NumericalError,
}

impl Status {
    /// `Solved` or `AlmostSolved`: the returned point is a (near) local optimum
    /// of the original problem, with all constraints satisfied.
    pub fn is_success(self) -> bool {
        matches!(self, Status::Solved | Status::AlmostSolved)
    }
}
