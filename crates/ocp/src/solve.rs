//! One-shot solves: transcription, straight-line guess, interior-point solve
//! and the clearance refinement loop.

use std::sync::atomic::AtomicBool;
use std::time::Duration;

use horizon_nlp::{Evaluations, Settings, Solution, Solver, Start, Status};
use horizon_scenario::{Method, Scenario, SolverSection};

use crate::clearance::{self, CheckPlan, ClearanceMode, ClearanceOptions};
use crate::problem::Ocp;
use crate::report::{self, Report};
use crate::transcription::Transcription;
use crate::{guess, transcribe, OcpError};

/// Options of a one-shot solve.
#[derive(Clone, Debug)]
pub struct SolveOptions {
    pub method: Method,
    /// Number of nodes (grid points, both ends included).
    pub nodes: usize,
    /// Solver tolerance (scaled optimality error).
    pub tolerance: f64,
    /// Absolute tolerance on constraint violation (and so on the defects).
    pub constraint_tolerance: f64,
    pub max_iterations: usize,
    pub max_time: Option<Duration>,
    pub clearance: ClearanceOptions,
    /// Samples per interval of the dense trajectory in the report.
    pub dense_samples: usize,
    /// Largest integrator step of the replay check (s).
    pub replay_step: f64,
    /// Print solver iterations to stderr.
    pub verbose: bool,
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions {
            method: Method::Trapezoidal,
            nodes: 16,
            tolerance: 1e-6,
            constraint_tolerance: 1e-8,
            max_iterations: 500,
            max_time: None,
            clearance: ClearanceOptions::default(),
            dense_samples: 20,
            replay_step: 1e-3,
            verbose: false,
        }
    }
}

impl SolveOptions {
    /// Options from a scenario's `[solver]` section.
    pub fn from_section(s: &SolverSection) -> Self {
        let mut o = SolveOptions {
            method: s.method,
            nodes: s.nodes,
            tolerance: s.tolerance,
            max_iterations: s.max_iterations,
            ..Default::default()
        };
        o.clearance.mode = if s.nodes_only {
            ClearanceMode::NodesOnly
        } else {
            match s.clearance_points {
                Some(m) => ClearanceMode::Fixed(m),
                None => ClearanceMode::Adaptive,
            }
        };
        o
    }

    /// Solver settings.
    pub fn settings(&self) -> Settings {
        Settings {
            tolerance: self.tolerance,
            constr_viol_tol: self.constraint_tolerance,
            max_iter: self.max_iterations,
            max_time: self.max_time,
            verbose: self.verbose,
            ..Default::default()
        }
    }
}

/// Solves a scenario with its own `[solver]` section.
pub fn solve_scenario(s: &Scenario, options: &SolveOptions) -> Result<Report, OcpError> {
    solve_ocp(&Ocp::from_scenario(s), options)
}

/// Multipliers for a new round: rows shared with the previous round keep
/// theirs (non-clearance rows come first in the same order; clearance rows are
/// matched by link, obstacle and time), new rows start at 0.
fn carry_over(prev: &Transcription, next: &Transcription, sol: &Solution) -> Solution {
    let first_prev = prev.clearance.first().map_or(prev.g_lo.len(), |c| c.row);
    let first_next = next.clearance.first().map_or(next.g_lo.len(), |c| c.row);
    let mut lambda = vec![0.0; next.g_lo.len()];
    lambda[..first_next.min(first_prev)].copy_from_slice(&sol.lambda[..first_next.min(first_prev)]);
    for c in &next.clearance {
        if let Some(p) = prev
            .clearance
            .iter()
            .find(|p| p.link == c.link && p.obstacle_index == c.obstacle_index && (p.t - c.t).abs() < 1e-12)
        {
            lambda[c.row] = sol.lambda[p.row];
        }
    }
    Solution { x: sol.x.clone(), lambda, z_l: sol.z_l.clone(), z_u: sol.z_u.clone() }
}

/// Solves one OCP (see [`crate::clearance`] for the refinement loop).
pub fn solve_ocp(ocp: &Ocp, options: &SolveOptions) -> Result<Report, OcpError> {
    ocp.validate()?;
    let method = options.method;
    let nodes = options.nodes;
    let copts = options.clearance;
    let base = transcribe(ocp, method, nodes, &CheckPlan::nodes_only(nodes.max(2) - 1), true)?;
    let intervals = base.num_intervals();
    let x0 = guess::straight_line(&base, ocp);
    let mut plan = match copts.mode {
        ClearanceMode::NodesOnly => CheckPlan::nodes_only(intervals),
        ClearanceMode::Fixed(m) => CheckPlan::uniform(intervals, m),
        ClearanceMode::Adaptive if copts.nodes_first => CheckPlan::nodes_only(intervals),
        ClearanceMode::Adaptive => {
            let mut p = CheckPlan::nodes_only(intervals);
            for (k, m) in clearance::adaptive_counts(&base, ocp, &x0, &copts).into_iter().enumerate() {
                p.ensure(k, m);
            }
            p
        }
    };
    let cancel = AtomicBool::new(false);
    let settings = options.settings();
    let mut total_time = Duration::ZERO;
    let mut iterations = 0;
    let mut evals = Evaluations::default();
    let mut rounds = 0;
    let mut prev: Option<(Transcription, Solution)> = None;
    let (tr, info, x) = loop {
        let mut tr = transcribe(ocp, method, nodes, &plan, true)?;
        let mut solver = Solver::new(&tr, settings.clone()).map_err(|e| OcpError::Setup(e.to_string()))?;
        let mut info = match &prev {
            None => solver.solve(&mut tr, &Start::Cold(&x0), &cancel),
            Some((ptr, psol)) => {
                let warm = carry_over(ptr, &tr, psol);
                let info = solver.solve(&mut tr, &Start::Warm(&warm), &cancel);
                if info.status.is_success() {
                    info
                } else {
                    accumulate(&mut total_time, &mut iterations, &mut evals, &info);
                    solver.solve(&mut tr, &Start::Cold(&psol.x), &cancel)
                }
            }
        };
        accumulate(&mut total_time, &mut iterations, &mut evals, &info);
        rounds += 1;
        let sol = solver.solution().clone();
        let x = sol.x.clone();
        // Refinement: recompute adaptive counts from the solution and add
        // points at dense-check minima below zero.
        let mut changed = false;
        let first_of_homotopy = rounds == 1 && copts.mode == ClearanceMode::Adaptive && copts.nodes_first;
        if copts.mode != ClearanceMode::NodesOnly && (rounds <= copts.refine_rounds || first_of_homotopy) && info.status.is_success() {
            if copts.mode == ClearanceMode::Adaptive {
                for (k, m) in clearance::adaptive_counts(&tr, ocp, &x, &copts).into_iter().enumerate() {
                    changed |= plan.ensure(k, m);
                }
            }
            let (viol, _) = clearance::dense_violations(&tr, ocp, &x, copts.dense_samples, copts.tolerance);
            for (k, s, _) in viol {
                if plan.fractions[k].len() < copts.max_points {
                    changed |= plan.add(k, s, 1e-4);
                }
            }
        }
        if !changed {
            info.iterations = iterations;
            break (tr, info, x);
        }
        prev = Some((tr, sol));
    };
    let mut tr = tr;
    let max_defect = tr.max_defect(&x);
    let max_violation = tr.max_violation(&x);
    let trajectory = report::node_trajectory(&tr, &x);
    let dense = report::dense_trajectory(&tr, &x, options.dense_samples.max(1));
    let node_clearance = report::node_clearance(&tr, ocp, &x);
    let continuous_clearance = report::continuous_clearance(&tr, ocp, &x, copts.dense_samples.max(options.dense_samples).max(1));
    let replay = report::replay(&tr, ocp, &x, options.dense_samples.max(1), options.replay_step);
    Ok(Report {
        method,
        nodes,
        status: info.status,
        objective: info.objective,
        iterations,
        evaluations: evals,
        num_vars: tr.layout.num_vars,
        num_cons: tr.g_lo.len(),
        jacobian_nnz: tr.jacobian_nnz(),
        hessian_nnz: tr.hessian_nnz(),
        clearance_rows: tr.clearance_rows(),
        check_points: plan.total(),
        rounds,
        max_defect,
        max_violation,
        node_clearance,
        continuous_clearance,
        replay,
        solve_time: total_time,
        trajectory,
        dense,
        x,
    })
}

fn accumulate(time: &mut Duration, iters: &mut usize, evals: &mut Evaluations, info: &horizon_nlp::Info) {
    *time += info.timings.total;
    *iters += info.iterations;
    evals.objective += info.evaluations.objective;
    evals.gradient += info.evaluations.gradient;
    evals.constraints += info.evaluations.constraints;
    evals.jacobian += info.evaluations.jacobian;
    evals.hessian += info.evaluations.hessian;
}

/// Whether a status counts as solved.
pub fn solved(status: Status) -> bool {
    status.is_success()
}
