//! The whole task solved one-shot, as `horizon solve` does: the reference a
//! closed-loop run is compared with, and the filter that tells a task the
//! planner should manage (the one-shot solves it, clear between nodes too)
//! from one that is impossible as generated.

use horizon_arm::Joints;
use horizon_nlp::Status;
use horizon_ocp::{Sample, SolveOptions};
use horizon_scenario::Scenario;

/// Step of the effort quadrature (s).
const EFFORT_STEP: f64 = 1e-3;

/// Result of [`oneshot`].
#[derive(Clone, Debug)]
pub struct OneShot {
    /// The solver's status at the end of the last refinement round.
    pub status: Status,
    /// Solved (`Status::is_success`) and clear along the continuous
    /// trajectory (between nodes too): a fair task for the closed loop.
    pub solved_clear: bool,
    /// Min clearance along the method's interpolant, densely sampled.
    pub continuous_clearance: f64,
    /// The whole-task objective (the thesis's, goal as a hard constraint).
    pub objective: f64,
    /// ∫₀^T ‖τ‖² dt of the planned torque on its dense interpolant.
    pub effort: f64,
}

/// Solves the scenario with its own `[solver]` section (the goal is a hard
/// constraint at `task.duration`, the obstacles move as scripted);
/// `None` when the problem cannot even be posed.
pub fn oneshot(s: &Scenario) -> Option<OneShot> {
    let r = horizon_ocp::solve_scenario(s, &SolveOptions::from_section(&s.solver)).ok()?;
    Some(OneShot {
        status: r.status,
        solved_clear: r.is_success() && r.continuous_clearance >= 0.0,
        continuous_clearance: r.continuous_clearance,
        objective: r.objective,
        effort: effort(&r.dense, s.task.duration),
    })
}

/// ∫₀^T ‖τ(t)‖² dt, τ linear between the dense samples (exact for the
/// trapezoidal method, whose torque is linear between nodes), midpoint rule
/// on 1 ms steps.
fn effort(dense: &[Sample], duration: f64) -> f64 {
    if dense.is_empty() {
        return f64::NAN;
    }
    let steps = (duration / EFFORT_STEP).ceil().max(1.0) as usize;
    let h = duration / steps as f64;
    let mut k = 0;
    let mut sum = 0.0;
    for i in 0..steps {
        let t = (i as f64 + 0.5) * h;
        while k + 2 < dense.len() && dense[k + 1].t <= t {
            k += 1;
        }
        sum += torque(dense, k, t).norm_squared() * h;
    }
    sum
}

fn torque(dense: &[Sample], k: usize, t: f64) -> Joints {
    let a = &dense[k];
    let Some(b) = dense.get(k + 1) else { return a.tau };
    let s = if b.t > a.t { ((t - a.t) / (b.t - a.t)).clamp(0.0, 1.0) } else { 0.0 };
    a.tau * (1.0 - s) + b.tau * s
}
