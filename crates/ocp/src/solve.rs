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

/// Initial barrier parameter of the cold solve when it is a nodes-only
/// problem (the `Adaptive` homotopy's first stage, or `NodesOnly`); the
/// solver's default is IPOPT's 0.1. From the straight-line guess 0.01 takes
/// 11 % fewer iterations over S1–S6 × all methods, with the same local
/// optima. `Fixed` check points (and `Adaptive` without the homotopy) keep
/// 0.1: a single solve with check points from the straight line is
/// sensitive to it (either value leads some scenario into a worse local
/// optimum, different ones).
const MU_INIT: f64 = 0.01;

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
    /// Largest integrator step of the replay check (s). RK4's error at
    /// 10 ms steps is far below the transcription errors the replay
    /// measures (S1/S4: q error and replay clearance equal to 4 digits with
    /// 1 ms steps, ~10× cheaper).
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
            replay_step: 1e-2,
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
            // The refinement rounds are warm-started from the previous
            // round's central point (see `solve_ocp`).
            keep_central_point: true,
            mu_init: match self.clearance.mode {
                ClearanceMode::NodesOnly => MU_INIT,
                ClearanceMode::Adaptive if self.clearance.nodes_first => MU_INIT,
                _ => Settings::default().mu_init,
            },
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
/// matched by link, obstacle and time); new rows get NaN, which tells the
/// solver's warm start that there is no estimate (it starts them on the
/// central path, see [`Start::Warm`]).
fn carry_over(prev: &Transcription, next: &Transcription, sol: &Solution) -> Solution {
    let first_prev = prev.clearance.first().map_or(prev.g_lo.len(), |c| c.row);
    let first_next = next.clearance.first().map_or(next.g_lo.len(), |c| c.row);
    let mut lambda = vec![f64::NAN; next.g_lo.len()];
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

/// Transcribes `plan`; in adaptive mode the rows at check points between
/// nodes get the lower bound `check_margin` (see [`ClearanceOptions`]).
pub(crate) fn transcribe_plan(ocp: &Ocp, options: &SolveOptions, plan: &CheckPlan) -> Result<Transcription, OcpError> {
    let mut tr = transcribe(ocp, options.method, options.nodes, plan, true)?;
    let margin = options.clearance.check_margin;
    if options.clearance.mode == ClearanceMode::Adaptive && margin > 0.0 {
        for c in tr.clearance.iter().filter(|c| !c.at_node) {
            tr.g_lo[c.row] = margin;
        }
    }
    Ok(tr)
}

/// Grids above this many nodes are first solved on a coarse grid.
const COARSE_ABOVE: usize = 40;

/// Node count of the coarse grid for a fine grid of `nodes` (None: no coarse stage).
fn coarse_nodes(nodes: usize) -> Option<usize> {
    (nodes > COARSE_ABOVE).then(|| (nodes / 4).clamp(12, 24))
}

/// Most points one refinement adds around one dense-check minimum.
const CLUSTER_MAX: usize = 16;

/// Most check points per interval that refinement may reach: the adaptive
/// cap plus room for two clusters, so a contact can still be refined where
/// the sweep bound already asked for `max_points`.
fn refine_cap(max_points: usize) -> usize {
    max_points + 2 * CLUSTER_MAX
}

/// Adds check points around a dense-check minimum `v < 0` at fraction `s`
/// of interval `k`: the minimum itself and evenly spaced points between its
/// neighbouring checks. Between two touching checks a gap g leaves a
/// penetration of about h''·g²/8, so splitting the gap into p + 1 parts cuts
/// it by (p + 1)²; p is chosen to bring |v| to about tol/4 (at most
/// `CLUSTER_MAX` points, and `max_points` per interval).
fn refine_around(plan: &mut CheckPlan, k: usize, s: f64, v: f64, tol: f64, max_points: usize) -> bool {
    let cur = &plan.fractions[k];
    let room = max_points.saturating_sub(cur.len());
    if room == 0 {
        return false;
    }
    let lo = cur.iter().copied().filter(|&e| e < s).fold(0.0, f64::max);
    let hi = cur.iter().copied().filter(|&e| e > s).fold(1.0, f64::min);
    let factor = (4.0 * v.abs() / tol.max(1e-12)).sqrt();
    let p = ((factor.ceil() as usize).saturating_sub(1)).clamp(1, CLUSTER_MAX).min(room);
    let mut changed = plan.add(k, s, 1e-4);
    if p > 1 {
        // The minimum plus p − 1 more points spread over (lo, hi).
        for j in 1..p {
            let e = lo + (hi - lo) * j as f64 / p as f64;
            if plan.fractions[k].len() >= max_points {
                break;
            }
            changed |= plan.add(k, e, 0.25 * (hi - lo) / p as f64);
        }
    }
    changed
}

/// Solves one OCP (see [`crate::clearance`] for the refinement loop).
///
/// Grids of more than 40 nodes are first solved on a coarse grid (N/4,
/// clamped to 12..=24) and start from its interpolated solution; the
/// report's iterations, rounds and solve time include that stage. With the
/// environment variable `HORIZON_DEBUG_ROUNDS` set, one line per round is
/// printed to stderr.
pub fn solve_ocp(ocp: &Ocp, options: &SolveOptions) -> Result<Report, OcpError> {
    let started = std::time::Instant::now();
    ocp.validate()?;
    let method = options.method;
    let nodes = options.nodes;
    let copts = options.clearance;
    let base = transcribe(ocp, method, nodes, &CheckPlan::nodes_only(nodes.max(2) - 1), true)?;
    let intervals = base.num_intervals();
    // Coarse-to-fine: on a fine grid the straight-line guess can lead to a
    // worse local optimum (S1 Hermite-Simpson at >= 80 nodes: J ≈ 1.7 instead
    // of 0.46); the solution on a coarse grid, interpolated, does not.
    let mut coarse: Option<Report> = None;
    let x0 = match coarse_nodes(nodes) {
        Some(cn) if cn >= crate::min_nodes(method) => {
            let mut o = options.clone();
            o.nodes = cn;
            let r = solve_ocp(ocp, &o)?;
            let x0 = if r.is_success() {
                let ctr = transcribe(ocp, method, cn, &CheckPlan::nodes_only(cn - 1), true)?;
                guess::from_trajectory(&base, ocp, &ctr, &r.x)
            } else {
                guess::straight_line(&base, ocp)
            };
            coarse = Some(r);
            x0
        }
        _ => guess::straight_line(&base, ocp),
    };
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
    if let Some(r) = &coarse {
        total_time += r.solve_time;
        iterations += r.iterations;
        rounds += r.rounds;
        let e = &r.evaluations;
        evals.objective += e.objective;
        evals.gradient += e.gradient;
        evals.constraints += e.constraints;
        evals.jacobian += e.jacobian;
        evals.hessian += e.hessian;
    }
    let rounds_before = rounds;
    // The previous round: its transcription, its solution and the point the
    // next round is warm-started from (see below).
    let mut prev: Option<(Transcription, Solution, Solution)> = None;
    // The transcription of the current plan, when it is already built.
    let mut pending: Option<Transcription> = (plan.total() == 0).then_some(base);
    let debug = std::env::var_os("HORIZON_DEBUG_ROUNDS").is_some();
    let (tr, info, x, dense_min) = loop {
        let mut tr = match pending.take() {
            Some(t) => t,
            None => transcribe_plan(ocp, options, &plan)?,
        };
        let mut solver = Solver::new(&tr, settings.clone()).map_err(|e| OcpError::Setup(e.to_string()))?;
        let mut info = match &prev {
            None => solver.solve(&mut tr, &Start::Cold(&x0), &cancel),
            Some((ptr, psol, pwarm)) => {
                let warm = carry_over(ptr, &tr, pwarm);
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
        if debug {
            eprintln!("round {rounds}: checks={} cons={} {:?} iters={} J={:.6} t={:?}", plan.total(), tr.g_lo.len(), info.status, info.iterations, info.objective, info.timings.total);
        }
        let sol = solver.solution().clone();
        // The next round starts from the iterate where this solve's barrier
        // parameter dropped below the warm-start μ (1e-5), not from its
        // optimum: there every bound pair has slack × multiplier ≈ μ. The
        // optimum's pairs are at ≈ 1e-7 while the warm solve restarts at
        // μ = 1e-5, which made the active rows so stiff that the first
        // steps were cut to α ≈ 1e-3 (dual α 2.5e-4 at the start of S1
        // trapezoidal round 3, by an active row the step moves off its
        // bound). Measured Dec 14, with the central-path start of the new
        // rows (NaN multipliers, `carry_over`): S1/S2/S5 × trapezoidal and
        // Hermite-Simpson 338 → 309 iterations, 498 → 446 M instructions;
        // all 24 one-shots 929 → 870 iterations, same optima. The central
        // point alone: 322 and 1050 (S5 LGL 55 → 216).
        let warm_sol = solver.central_solution().unwrap_or(&sol).clone();
        let x = sol.x.clone();
        // Refinement: recompute adaptive counts from the solution and add
        // points around dense-check minima below −tolerance.
        let mut changed = false;
        let mut dense_min = None;
        let first_of_homotopy = rounds == rounds_before + 1 && copts.mode == ClearanceMode::Adaptive && copts.nodes_first;
        if copts.mode != ClearanceMode::NodesOnly && (rounds - rounds_before <= copts.refine_rounds || first_of_homotopy) && info.status.is_success() {
            if copts.mode == ClearanceMode::Adaptive {
                for (k, m) in clearance::adaptive_counts(&tr, ocp, &x, &copts).into_iter().enumerate() {
                    changed |= plan.ensure(k, m);
                }
            }
            let (viol, overall) = clearance::dense_violations(&tr, ocp, &x, copts.dense_samples, copts.tolerance);
            dense_min = Some((copts.dense_samples, overall));
            if debug {
                eprintln!("  viol: {viol:?}");
            }
            let cap = refine_cap(copts.max_points);
            for (k, s, v) in viol {
                changed |= if first_of_homotopy {
                    // The nodes-only trajectory is far from the final one:
                    // one point per minimum, the sweep counts do the rest.
                    plan.fractions[k].len() < cap && plan.add(k, s, 1e-4)
                } else {
                    refine_around(&mut plan, k, s, v, copts.tolerance, cap)
                };
            }
        }
        if !changed {
            info.iterations = iterations;
            break (tr, info, x, dense_min);
        }
        // The new plan's rows may all hold at x already (new check points of
        // an inactive clearance, e.g. from the nodes-only homotopy stage):
        // then x is still a KKT point (the new rows are inactive, with zero
        // multipliers) and the re-solve is skipped.
        let mut next = transcribe_plan(ocp, options, &plan)?;
        if next.max_violation(&x) <= options.constraint_tolerance {
            if debug {
                eprintln!("  new rows hold at x: no re-solve");
            }
            info.iterations = iterations;
            break (next, info, x, dense_min);
        }
        pending = Some(next);
        prev = Some((tr, sol, warm_sol));
    };
    let pipeline_time = started.elapsed();
    let mut tr = tr;
    let max_defect = tr.max_defect(&x);
    let max_violation = tr.max_violation(&x);
    let trajectory = report::node_trajectory(&tr, &x);
    let dense = report::dense_trajectory(&tr, &x, options.dense_samples.max(1));
    let node_clearance = report::node_clearance(&tr, ocp, &x);
    let samples = copts.dense_samples.max(options.dense_samples).max(1);
    // The last refinement check already sampled this trajectory on this grid
    // (and refined its minima below −tolerance by golden section).
    let continuous_clearance = match dense_min {
        Some((n, v)) if n == samples => v,
        _ => report::continuous_clearance(&tr, ocp, &x, samples),
    };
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
        pipeline_time,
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
