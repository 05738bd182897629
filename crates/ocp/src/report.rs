//! What a solve returns: trajectory, defects, clearance at the nodes and
//! along the continuous trajectory, and the replay of the planned torques
//! through the plant integrator.

use std::time::Duration;

use horizon_arm::{ArmState, Integrator, Joints};
use horizon_nlp::{Evaluations, Status};
use horizon_scenario::Method;

use crate::clearance::min_clearance;
use crate::problem::Ocp;
use crate::transcription::Transcription;

/// One sample of a trajectory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Problem time (s).
    pub t: f64,
    /// Joint angles (rad).
    pub q: Joints,
    /// Joint velocities (rad/s).
    pub qd: Joints,
    /// Joint torques (N m).
    pub tau: Joints,
}

/// The planned torques integrated by the plant integrator.
#[derive(Clone, Debug, PartialEq)]
pub struct Replay {
    /// Max |q_integrated − q_planned| over the nodes (rad).
    pub q_error: f64,
    /// Max |q̇_integrated − q̇_planned| over the nodes (rad/s).
    pub qd_error: f64,
    /// Min clearance along the integrated trajectory (dense).
    pub clearance: f64,
    /// Integrated state at every node.
    pub states: Vec<ArmState>,
    /// The longest RK4 step used (s): the requested `max_step`, or coarser
    /// when that would take more than [`MAX_REPLAY_STEPS`] steps in all.
    pub step: f64,
}

/// Most RK4 steps a [`replay`] takes in all (over every interval and
/// sample). Beyond it the steps get coarser, so a long task (or a tiny
/// `max_step`) cannot make the report run for minutes: 200 000 steps of a
/// six-link arm take well under a second. A 600 s task (the longest a
/// scenario may set) at the default 10 ms step takes 60 000.
pub const MAX_REPLAY_STEPS: usize = 200_000;

/// The result of [`crate::solve_scenario`] / [`crate::solve_ocp`].
#[derive(Clone, Debug)]
pub struct Report {
    /// The transcription method.
    pub method: Method,
    /// Number of nodes.
    pub nodes: usize,
    /// The solver's status of the last solve.
    pub status: Status,
    /// Objective of the last solve.
    pub objective: f64,
    /// Iterations, summed over all solves (refinement rounds, coarse stage).
    pub iterations: usize,
    /// Evaluations, summed over refinement rounds.
    pub evaluations: Evaluations,
    /// NLP size (of the last round).
    pub num_vars: usize,
    /// Constraint rows of the last round.
    pub num_cons: usize,
    /// Nonzeros of the constraint Jacobian of the last round.
    pub jacobian_nnz: usize,
    /// Nonzeros of the Hessian's lower triangle of the last round.
    pub hessian_nnz: usize,
    /// Clearance rows (nodes and check points) of the last round.
    pub clearance_rows: usize,
    /// Check points between nodes of the last round.
    pub check_points: usize,
    /// Interior-point solves run: 1 + refinement rounds that changed the
    /// check points and needed a re-solve (+ the coarse-grid stage's solves
    /// above 40 nodes).
    pub rounds: usize,
    /// Largest dynamics defect (equality rows).
    pub max_defect: f64,
    /// Largest violation of any constraint or bound.
    pub max_violation: f64,
    /// Min clearance over the nodes (all links, passive ones included).
    pub node_clearance: f64,
    /// Min clearance along the method's interpolant, densely sampled.
    pub continuous_clearance: f64,
    /// Planned torques replayed through the plant integrator.
    pub replay: Replay,
    /// Wall-clock time of all solver calls.
    pub solve_time: Duration,
    /// Wall-clock time from the call to the final solution: every round's
    /// transcription, solver setup (symbolic analysis) and solve, and the
    /// dense clearance checks between rounds — all the work that finds the
    /// solution, without the report's own analysis that follows (replay
    /// through the plant integrator, dense trajectory, clearances). The
    /// like-for-like figure against a solver timed on its solve call alone.
    pub pipeline_time: Duration,
    /// Node trajectory (t, q, q̇, τ).
    pub trajectory: Vec<Sample>,
    /// Dense trajectory on the method's interpolant.
    pub dense: Vec<Sample>,
    /// The raw solution vector (for warm starts).
    pub x: Vec<f64>,
}

impl Report {
    /// Whether the solver succeeded.
    pub fn is_success(&self) -> bool {
        self.status.is_success()
    }
    /// The method's name.
    pub fn method_name(&self) -> &'static str {
        self.method.name()
    }
}

/// Node trajectory of x.
pub fn node_trajectory(tr: &Transcription, x: &[f64]) -> Vec<Sample> {
    tr.node_states(x).into_iter().map(|(t, q, qd, tau)| Sample { t, q, qd, tau }).collect()
}

/// Dense trajectory: `per_interval` samples per interval (plus the end).
pub fn dense_trajectory(tr: &Transcription, x: &[f64], per_interval: usize) -> Vec<Sample> {
    let m = tr.num_intervals();
    let mut out = Vec::with_capacity(m * per_interval + 1);
    for k in 0..m {
        let (t0, t1) = tr.interval_span(k);
        let last = if k + 1 == m { per_interval } else { per_interval - 1 };
        for j in 0..=last {
            let s = j as f64 / per_interval as f64;
            let (q, qd, tau) = tr.interpolate(x, k, s);
            out.push(Sample { t: t0 + s * (t1 - t0), q, qd, tau });
        }
    }
    out
}

/// Min clearance at the nodes.
pub fn node_clearance(tr: &Transcription, ocp: &Ocp, x: &[f64]) -> f64 {
    node_trajectory(tr, x).iter().map(|s| min_clearance(&ocp.arm, ocp, &s.q, s.t)).fold(f64::INFINITY, f64::min)
}

/// Min clearance along the densely sampled interpolant.
pub fn continuous_clearance(tr: &Transcription, ocp: &Ocp, x: &[f64], per_interval: usize) -> f64 {
    dense_trajectory(tr, x, per_interval)
        .iter()
        .map(|s| min_clearance(&ocp.arm, ocp, &s.q, s.t))
        .fold(f64::INFINITY, f64::min)
}

/// Integrates the planned torque profile with the plant integrator (RK4,
/// steps of at most `max_step` s) from the start state; compares with the
/// plan at the nodes and samples clearance `per_interval` times per interval.
pub fn replay(tr: &Transcription, ocp: &Ocp, x: &[f64], per_interval: usize, max_step: f64) -> Replay {
    let per_interval = per_interval.max(1);
    let m = tr.num_intervals();
    // RK4 substeps per sample of interval k with steps of at most `step`.
    let substeps = |k: usize, step: f64| -> usize {
        let (t0, t1) = tr.interval_span(k);
        let dt = (t1 - t0) / per_interval as f64;
        let sub = (dt / step).ceil();
        if sub.is_finite() && sub >= 1.0 {
            sub.min(MAX_REPLAY_STEPS as f64) as usize
        } else {
            1
        }
    };
    let total = |step: f64| -> usize {
        (0..m).map(|k| substeps(k, step).saturating_mul(per_interval)).fold(0usize, usize::saturating_add)
    };
    // One sample is one step at least, so the floor is m · per_interval.
    let mut step = max_step;
    if !(step.is_finite() && step > 0.0) {
        step = f64::INFINITY;
    }
    for _ in 0..8 {
        let steps = total(step);
        if steps <= MAX_REPLAY_STEPS {
            break;
        }
        let samples = m.saturating_mul(per_interval);
        if samples >= MAX_REPLAY_STEPS {
            step = f64::INFINITY;
            break;
        }
        // Scale the step by the excess (with room for the ceilings).
        step *= steps as f64 / (MAX_REPLAY_STEPS - samples) as f64;
    }
    if total(step) > MAX_REPLAY_STEPS {
        step = f64::INFINITY; // one step per sample
    }
    let nodes = node_trajectory(tr, x);
    let mut state = ocp.start;
    let mut states = vec![state];
    let (mut q_err, mut qd_err) = (0.0f64, 0.0f64);
    let mut clear = min_clearance(&ocp.arm, ocp, &state.q, 0.0);
    let n = ocp.n();
    for k in 0..tr.num_intervals() {
        let (t0, t1) = tr.interval_span(k);
        let dt = (t1 - t0) / per_interval as f64;
        let integ = Integrator::new(substeps(k, step));
        for j in 0..per_interval {
            let ta = t0 + j as f64 * dt;
            // Torque of this interval only (the control is discontinuous at nodes for DMOC).
            let torque = |t: f64| {
                let s = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
                tr.interpolate(x, k, s).2
            };
            state = integ.step_with(&ocp.arm, &state, ta, dt, torque);
            clear = clear.min(min_clearance(&ocp.arm, ocp, &state.q, ta + dt));
        }
        let plan = &nodes[k + 1];
        for i in 0..n {
            q_err = q_err.max((state.q[i] - plan.q[i]).abs());
            qd_err = qd_err.max((state.qd[i] - plan.qd[i]).abs());
        }
        if !state.is_finite() {
            q_err = f64::INFINITY;
            qd_err = f64::INFINITY;
        }
        states.push(state);
    }
    // The longest step actually taken.
    let step = (0..m)
        .map(|k| {
            let (t0, t1) = tr.interval_span(k);
            (t1 - t0) / per_interval as f64 / substeps(k, step) as f64
        })
        .fold(0.0, f64::max);
    Replay { q_error: q_err, qd_error: qd_err, clearance: clear, states, step }
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;

    use horizon_arm::{Arm, ArmState, Joints};
    use horizon_scenario::{Goal, Method};

    use super::*;
    use crate::clearance::CheckPlan;
    use crate::{transcribe_with, Ocp, TranscribeOptions};

    fn ocp(duration: f64) -> Ocp {
        let mut start = ArmState::default();
        start.q[1] = PI / 3.0;
        let mut goal = Joints::zeros();
        goal[0] = PI / 4.0;
        Ocp::from_parts(
            Arm::thesis_two_link(0.0),
            start,
            Goal { q: Some(goal), qd: Some(Joints::zeros()) },
            None,
            1.0,
            0.0,
            None,
            Vec::new(),
            0.0,
            duration,
        )
    }

    /// The replay takes at most `MAX_REPLAY_STEPS` RK4 steps in all however
    /// small the step asked for; a replay under the cap keeps its step.
    #[test]
    fn replay_steps_are_bounded() {
        let o = ocp(2.0);
        let tr = transcribe_with(&o, Method::Trapezoidal, 12, &CheckPlan::nodes_only(11), TranscribeOptions::default())
            .unwrap();
        let x: Vec<f64> = (0..tr.rows.x_lo.len()).map(|i| 1e-3 * (i as f64).sin()).collect();
        // Under the cap: the step asked for (2 s / 11 / 20 samples = 9.1 ms > 1e-3: 10 substeps).
        let r = replay(&tr, &o, &x, 20, 1e-3);
        assert!(r.step <= 1e-3 && r.step > 0.9e-3, "{}", r.step);
        // 1e-12 would be 2e12 steps: coarser steps instead, within the cap, at once.
        let t0 = std::time::Instant::now();
        let r = replay(&tr, &o, &x, 20, 1e-12);
        let steps = 2.0 / r.step;
        assert!(steps <= MAX_REPLAY_STEPS as f64 * 1.001 && steps > MAX_REPLAY_STEPS as f64 / 2.0, "{steps}");
        assert!(t0.elapsed() < std::time::Duration::from_secs(20), "{:?}", t0.elapsed());
        assert_eq!(r.states.len(), 12);
        // Nonsense steps do not loop or panic.
        for step in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let r = replay(&tr, &o, &x, 20, step);
            assert_eq!(r.states.len(), 12, "{step}");
        }
    }
}
