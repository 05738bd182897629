//! One-shot solves: transcription, straight-line guess, interior-point solve
//! and the clearance refinement loop.

use std::sync::atomic::AtomicBool;
use std::time::Duration;

use horizon_nlp::{Evaluations, Settings, Solution, Solver, Start, Status};
use horizon_scenario::{Method, Scenario, SolverSection};

use crate::clearance::{self, CheckPlan, ClearanceMode, ClearanceOptions};
use crate::error::OcpError;
use crate::guess;
use crate::problem::Ocp;
use crate::report::{self, Report};
use crate::transcription::transcribe;
use crate::transcription::Transcription;

/// Initial barrier parameter of the cold solve when it is a nodes-only
/// problem (the `Adaptive` homotopy's first stage, or `NodesOnly`); the
/// solver's default is IPOPT's 0.1. From the straight-line guess 0.01 takes
/// fewer iterations over S1–S6 × all methods, with the same local optima. `Fixed` check points (and `Adaptive` without the homotopy) keep
/// 0.1: a single solve with check points from the straight line is
/// sensitive to it (either value leads some scenario into a worse local
/// optimum, different ones).
const MU_INIT: f64 = 0.01;

/// Options of a one-shot solve.
#[derive(Clone, Debug)]
pub struct SolveOptions {
    /// The transcription method.
    pub method: Method,
    /// Number of nodes (grid points, both ends included).
    pub nodes: usize,
    /// Solver tolerance (scaled optimality error).
    pub tolerance: f64,
    /// Absolute tolerance on constraint violation (and so on the defects).
    pub constraint_tolerance: f64,
    /// Iteration limit of each interior-point solve (each refinement round).
    pub max_iterations: usize,
    /// Wall-clock budget of each interior-point solve (each refinement
    /// round; a round paused at its central point and resumed counts once).
    pub max_time: Option<Duration>,
    /// Where clearance is imposed and how the check points are refined.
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
    /// Order every refinement round's KKT matrix by extending the previous
    /// round's ordering (see `carry_ordering`) instead of running AMD again.
    /// It changes only the factor's fill and rounding (the same iterations and
    /// optima as AMD every round) and saves the refined rounds' AMD. Off: AMD
    /// every round.
    pub carry_ordering: bool,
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
            carry_ordering: true,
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
    let lambda = matched_rows(prev, next).iter().map(|m| m.map_or(f64::NAN, |p| sol.lambda[p])).collect();
    Solution { x: sol.x.clone(), lambda, z_l: sol.z_l.clone(), z_u: sol.z_u.clone() }
}

/// For every row of `next`, the row of `prev` it continues, if any: the
/// method's rows (before the first clearance row of either) by index, the
/// clearance rows by link, obstacle and time.
fn matched_rows(prev: &Transcription, next: &Transcription) -> Vec<Option<usize>> {
    let first_prev = prev.rows.clearance.first().map_or(prev.rows.g_lo.len(), |c| c.row);
    let first_next = next.rows.clearance.first().map_or(next.rows.g_lo.len(), |c| c.row);
    let mut out = vec![None; next.rows.g_lo.len()];
    for (r, m) in out.iter_mut().enumerate().take(first_next.min(first_prev)) {
        *m = Some(r);
    }
    for c in &next.rows.clearance {
        if let Some(p) = prev
            .rows
            .clearance
            .iter()
            .find(|p| p.link == c.link && p.obstacle_index == c.obstacle_index && (p.t - c.t).abs() < 1e-12)
        {
            out[c.row] = Some(p.row);
        }
    }
    out
}

/// Extends the KKT ordering of the previous round (`ordering`, over `prev`'s
/// variables and rows) to `next`, or `None` when the rows do not line up
/// (then AMD orders `next` afresh).
///
/// The variables and the rows both rounds share keep their order, and the
/// rows only `next` has are eliminated first. A new row is a clearance check
/// whose Hessian term couples the blocks its point interpolates; eliminating
/// it first fills nothing outside that block. When `prev` already had a
/// check between the same nodes for the same link, the block is already in
/// the pattern and the factor's fill equals AMD's on the new matrix. From
/// the nodes-only round the blocks are new and the fill is a little above
/// AMD's, but the AMD it saves costs more. The same iterations and optima.
fn carry_ordering(prev: &Transcription, next: &Transcription, ordering: &[usize]) -> Option<Vec<usize>> {
    let n = next.rows.x_lo.len();
    let first_prev = prev.rows.clearance.first().map_or(prev.rows.g_lo.len(), |c| c.row);
    let first_next = next.rows.clearance.first().map_or(next.rows.g_lo.len(), |c| c.row);
    if first_prev != first_next || ordering.len() != n + prev.rows.g_lo.len() {
        return None;
    }
    let matched = matched_rows(prev, next);
    let mut map = vec![usize::MAX; prev.rows.g_lo.len()];
    for (r, m) in matched.iter().enumerate() {
        if let Some(p) = *m {
            map[p] = r;
        }
    }
    let kept: Vec<bool> = matched.iter().map(Option::is_some).collect();
    let mut out = Vec::with_capacity(n + next.rows.g_lo.len());
    out.extend(kept.iter().enumerate().filter(|(_, &k)| !k).map(|(r, _)| n + r));
    for &o in ordering {
        if o < n {
            out.push(o);
        } else if map[o - n] != usize::MAX {
            out.push(n + map[o - n]);
        }
    }
    // A row of `prev` that two rows of `next` matched (or none) would leave
    // `out` short or long; AMD is the safe answer.
    (out.len() == n + next.rows.g_lo.len()).then_some(out)
}

/// Transcribes `plan`; in adaptive mode the rows at check points between
/// nodes get the lower bound `check_margin` (see [`ClearanceOptions`]).
pub(crate) fn transcribe_plan(ocp: &Ocp, options: &SolveOptions, plan: &CheckPlan) -> Result<Transcription, OcpError> {
    let mut tr = transcribe(ocp, options.method, options.nodes, plan, true)?;
    let margin = options.clearance.check_margin;
    if options.clearance.mode == ClearanceMode::Adaptive && margin > 0.0 {
        for c in tr.rows.clearance.iter().filter(|c| !c.at_node) {
            tr.rows.g_lo[c.row] = margin;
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

/// One refinement step at the trajectory `x` of `tr`: recomputes the
/// adaptive counts and adds points around dense-check minima below
/// −tolerance. Returns whether the plan changed and the dense check's
/// (samples per interval, minimum).
fn refine_plan(
    plan: &mut CheckPlan,
    tr: &Transcription,
    ocp: &Ocp,
    x: &[f64],
    copts: &ClearanceOptions,
    first_of_homotopy: bool,
    debug: bool,
) -> (bool, usize, (usize, f64)) {
    let mut changed = false;
    if copts.mode == ClearanceMode::Adaptive {
        for (k, m) in clearance::adaptive_counts(tr.interpolant(), ocp, x, copts).into_iter().enumerate() {
            changed |= plan.ensure(k, m);
        }
    }
    let (viol, overall) = clearance::dense_violations(tr.interpolant(), ocp, x, copts.dense_samples, copts.tolerance);
    if debug {
        eprintln!("  viol: {viol:?}");
    }
    let cap = refine_cap(copts.max_points);
    let found = viol.len();
    for (k, s, v) in viol {
        changed |= if first_of_homotopy {
            // The nodes-only trajectory is far from the final one:
            // one point per minimum, the sweep counts do the rest.
            plan.fractions[k].len() < cap && plan.add(k, s, 1e-4)
        } else {
            refine_around(plan, k, s, v, copts.tolerance, cap)
        };
    }
    (changed, found, (copts.dense_samples, overall))
}

/// Solves one OCP (see [`crate::clearance`] for the refinement loop).
///
/// Grids of more than 40 nodes are first solved on a coarse grid (N/4,
/// clamped to 12..=24) and start from its interpolated solution; the
/// report's iterations, rounds and solve time include that stage. With the
/// environment variable `HORIZON_DEBUG_ROUNDS` set, one line per round is
/// printed to stderr.
pub fn solve_ocp(ocp: &Ocp, options: &SolveOptions) -> Result<Report, OcpError> {
    let plan = plan_ocp(ocp, options)?;
    Ok(report_of(ocp, options, plan))
}

/// Solves a scenario with its own `[solver]` section, without the report's
/// analysis (see [`plan_ocp`]).
pub fn plan_scenario(s: &Scenario, options: &SolveOptions) -> Result<SolvedOcp, OcpError> {
    plan_ocp(&Ocp::from_scenario(s), options)
}

/// The outcome of [`plan_ocp`]: the solved trajectory and the solve's
/// counters, before the report's analysis (dense trajectory, replay through
/// the plant integrator, clearance summaries).
#[derive(Clone, Debug)]
pub struct SolvedOcp {
    /// The transcription of the final round (its layout reads `x`).
    pub transcription: Transcription,
    /// The NLP solution (the optimum of the final round).
    pub x: Vec<f64>,
    /// The solver's status of the final round.
    pub status: Status,
    /// Objective of the final round.
    pub objective: f64,
    /// Iterations over every round (and the coarse stage).
    pub iterations: usize,
    /// Interior-point solves run (as [`crate::Report::rounds`]).
    pub rounds: usize,
    /// Check points between nodes of the final round.
    pub check_points: usize,
    /// Function evaluations over every round.
    pub evaluations: Evaluations,
    /// Interior-point time over every round.
    pub solve_time: Duration,
    /// The whole call: transcriptions, symbolic analyses, solves, checks.
    pub pipeline_time: Duration,
    /// Rounds whose KKT ordering was carried over from the previous round
    /// instead of computed by AMD (see [`SolveOptions::carry_ordering`]).
    pub carried_orderings: usize,
    /// The last refinement check's (samples per interval, minimum clearance)
    /// on this trajectory, if one ran.
    dense_min: Option<(usize, f64)>,
}

impl SolvedOcp {
    /// `Solved` or `AlmostSolved`.
    pub fn is_success(&self) -> bool {
        self.status.is_success()
    }
}

/// The solve pipeline of [`solve_ocp`] without the report: what a caller
/// that needs only the trajectory pays for (and what the one-shot
/// benchmark's `plan` group times against IPOPT's `solver(...)` call,
/// which has no analysis either).
pub fn plan_ocp(ocp: &Ocp, options: &SolveOptions) -> Result<SolvedOcp, OcpError> {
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
    let mut coarse: Option<SolvedOcp> = None;
    let x0 = match coarse_nodes(nodes) {
        Some(cn) if cn >= crate::methods::min_nodes(method) => {
            let mut o = options.clone();
            o.nodes = cn;
            let r = plan_ocp(ocp, &o)?;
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
            for (k, m) in clearance::adaptive_counts(base.interpolant(), ocp, &x0, &copts).into_iter().enumerate() {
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
    // The previous round's KKT ordering (see `carry_ordering`).
    let mut prev_ordering: Option<Vec<usize>> = None;
    let mut carried = 0;
    // The transcription of the current plan, when it is already built.
    let mut pending: Option<Transcription> = (plan.total() == 0).then_some(base);
    let debug = std::env::var_os("HORIZON_DEBUG_ROUNDS").is_some();
    let (tr, info, x, dense_min) = loop {
        let mut tr = match pending.take() {
            Some(t) => t,
            None => transcribe_plan(ocp, options, &plan)?,
        };
        let round = rounds - rounds_before + 1;
        let first_of_homotopy = round == 1 && copts.mode == ClearanceMode::Adaptive && copts.nodes_first;
        let may_refine = copts.mode != ClearanceMode::NodesOnly && (round <= copts.refine_rounds || first_of_homotopy);
        let mut round_settings = settings.clone();
        // The nodes-only homotopy stage pauses at its central point (μ below
        // the warm-start μ, where the next round starts from anyway): if
        // the trajectory there already passes through an obstacle, its
        // remaining iterations (2–8 on S1–S5) would only polish a point
        // that no later round uses. Later rounds run to the optimum: their
        // central points miss shallow dips that appear only as the barrier
        // relaxes (pausing every round takes more iterations over the
        // one-shots than pausing the homotopy stage only).
        round_settings.pause_at_central_point = first_of_homotopy && copts.homotopy_pause;
        let ordering = match (&prev, &prev_ordering) {
            (Some((ptr, _, _)), Some(o)) if options.carry_ordering => carry_ordering(ptr, &tr, o),
            _ => None,
        };
        carried += usize::from(ordering.is_some());
        let mut solver = match &ordering {
            Some(o) => Solver::with_ordering(&tr, round_settings, o),
            None => Solver::new(&tr, round_settings),
        }
        .map_err(|e| OcpError::Setup(e.to_string()))?;
        if debug {
            eprintln!(
                "  kkt nnz={:?} ordering={}",
                solver.kkt_nonzeros(),
                if ordering.is_some() { "carried" } else { "amd" }
            );
        }
        let mut info = match &prev {
            None => solver.solve(&mut tr, &Start::Cold(&x0), &cancel),
            Some((ptr, psol, pwarm)) => {
                let warm = carry_over(ptr, &tr, pwarm);
                let info = solver.solve(&mut tr, &Start::Warm(&warm), &cancel);
                if info.status.is_success() || info.status == Status::Paused {
                    info
                } else {
                    accumulate(&mut total_time, &mut iterations, &mut evals, &info);
                    solver.solve(&mut tr, &Start::Cold(&psol.x), &cancel)
                }
            }
        };
        accumulate(&mut total_time, &mut iterations, &mut evals, &info);
        rounds += 1;
        if info.status == Status::Paused {
            let central = solver.solution().clone();
            let mut next_plan = plan.clone();
            let (changed, found, _) =
                refine_plan(&mut next_plan, &tr, ocp, &central.x, &copts, first_of_homotopy, debug);
            // Only a trajectory through an obstacle moves on: new sweep
            // counts alone are left to the check at the optimum (a central
            // point can violate sweep rows that its optimum satisfies, and
            // re-solving from it then costs more iterations).
            if changed && found > 0 {
                let mut next = transcribe_plan(ocp, options, &next_plan)?;
                if next.max_violation(&central.x) > options.constraint_tolerance {
                    if debug {
                        eprintln!("round {rounds}: checks={} cons={} paused at the central point after {} iterations: more checks needed", plan.total(), tr.rows.g_lo.len(), info.iterations);
                    }
                    plan = next_plan;
                    pending = Some(next);
                    prev_ordering = solver.kkt_ordering().map(<[usize]>::to_vec);
                    prev = Some((tr, central.clone(), central));
                    continue;
                }
            }
            // The central point needs no new check points: finish the round.
            info = solver.resume(&mut tr, &cancel);
            accumulate(&mut total_time, &mut iterations, &mut evals, &info);
        }
        if debug {
            eprintln!(
                "round {rounds}: checks={} cons={} {:?} iters={} J={:.6} t={:?}",
                plan.total(),
                tr.rows.g_lo.len(),
                info.status,
                info.iterations,
                info.objective,
                info.timings.total
            );
        }
        let sol = solver.solution().clone();
        // The next round starts from the iterate where this solve's barrier
        // parameter dropped below the warm-start μ (1e-5), not from its
        // optimum: there every bound pair has slack × multiplier ≈ μ. The
        // optimum's pairs are at ≈ 1e-7 while the warm solve restarts at
        // μ = 1e-5, which made the active rows so stiff that the first
        // steps were cut to α ≈ 1e-3 (by an active row the step moves off
        // its bound). Together with the central-path start of the new rows
        // (NaN multipliers, `carry_over`) this takes fewer iterations to the
        // same optima; the central point alone does not.
        let warm_sol = solver.central_solution().unwrap_or(&sol).clone();
        let x = sol.x.clone();
        let mut changed = false;
        let mut dense_min = None;
        if may_refine && info.status.is_success() {
            let (c, _, d) = refine_plan(&mut plan, &tr, ocp, &x, &copts, first_of_homotopy, debug);
            changed = c;
            dense_min = Some(d);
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
        prev_ordering = solver.kkt_ordering().map(<[usize]>::to_vec);
        prev = Some((tr, sol, warm_sol));
    };
    let pipeline_time = started.elapsed();
    Ok(SolvedOcp {
        transcription: tr,
        x,
        status: info.status,
        objective: info.objective,
        iterations,
        rounds,
        check_points: plan.total(),
        evaluations: evals,
        solve_time: total_time,
        pipeline_time,
        carried_orderings: carried + coarse.as_ref().map_or(0, |c| c.carried_orderings),
        dense_min,
    })
}

/// The report of a [`SolvedOcp`]: defects, node and dense trajectories,
/// clearance at the nodes and along the motion, replay.
fn report_of(ocp: &Ocp, options: &SolveOptions, plan: SolvedOcp) -> Report {
    let copts = options.clearance;
    let SolvedOcp { transcription: mut tr, x, dense_min, .. } = plan;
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
    Report {
        method: options.method,
        nodes: options.nodes,
        status: plan.status,
        objective: plan.objective,
        iterations: plan.iterations,
        evaluations: plan.evaluations,
        num_vars: tr.layout.num_vars,
        num_cons: tr.rows.g_lo.len(),
        jacobian_nnz: tr.jacobian_nnz(),
        hessian_nnz: tr.hessian_nnz(),
        clearance_rows: tr.clearance_rows(),
        check_points: plan.check_points,
        rounds: plan.rounds,
        max_defect,
        max_violation,
        node_clearance,
        continuous_clearance,
        replay,
        solve_time: plan.solve_time,
        pipeline_time: plan.pipeline_time,
        trajectory,
        dense,
        x,
    }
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
