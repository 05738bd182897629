//! Setting up a solver for one problem shape: the structures, the KKT
//! pattern with its ordering and symbolic factorisation, and all work memory.

use super::{BarrierState, Bounds, CallState, LineSearchState, Newton, Restoration, Solver, Values, Variables};
use crate::eval::Evaluator;
use crate::kkt::Kkt;
use crate::solution::{Info, Solution};
use crate::{NlpProblem, Settings, SetupError};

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
        Ok(Self {
            n,
            m,
            kkt,
            ev,
            bounds: Bounds::new(n, m),
            values: Values::new(n, m, jac_struct.len(), hess_struct.len()),
            vars: Variables::new(n, m),
            newton: Newton::new(n, m),
            barrier: BarrierState::new(&settings),
            ls: LineSearchState::new(settings.filter_capacity),
            restoration: Restoration::new(n, settings.filter_capacity),
            call: CallState::default(),
            solution: Solution::zeros(n, m),
            central: Solution::zeros(n, m),
            central_valid: false,
            info: Info::default(),
            hess_struct,
            jac_struct,
            settings,
        })
    }
}
