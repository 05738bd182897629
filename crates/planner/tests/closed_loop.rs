//! The planner in closed loop on simulated time: plant integrator, a
//! computed-torque tracker on the newest plan, obstacles moving as scripted.
//! Judged by what cannot flake: no collision of the executed motion, goal
//! reached and held, counters consistent.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use horizon_arm::{ArmState, Integrator, Joints};
use horizon_planner::{ObstacleEstimate, Plan, PlanOutcome, PlannerSettings, RecedingHorizon};
use horizon_scenario::Scenario;

fn data(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../data").join(path)
}

fn estimates(s: &Scenario, t: f64) -> Vec<ObstacleEstimate> {
    s.obstacles.iter().map(|o| ObstacleEstimate::sampled(o, t, 0.01)).collect()
}

/// Reference (q, q̇, τ) of a plan at absolute time t: cubic Hermite on q.
fn reference(plan: &Plan, t: f64) -> (Joints, Joints, Joints) {
    let s = (t - plan.t0).clamp(0.0, *plan.t.last().unwrap());
    let k = plan.t.partition_point(|&tk| tk <= s).clamp(1, plan.t.len() - 1) - 1;
    let h = plan.t[k + 1] - plan.t[k];
    let u = (s - plan.t[k]) / h;
    let (h00, h10, h01, h11) = (2.0 * u.powi(3) - 3.0 * u * u + 1.0, u.powi(3) - 2.0 * u * u + u, -2.0 * u.powi(3) + 3.0 * u * u, u.powi(3) - u * u);
    let q = plan.q[k] * h00 + plan.qd[k] * (h10 * h) + plan.q[k + 1] * h01 + plan.qd[k + 1] * (h11 * h);
    let qd = plan.qd[k] * (1.0 - u) + plan.qd[k + 1] * u;
    let tau = plan.tau[k] * (1.0 - u) + plan.tau[k + 1] * u;
    (q, qd, tau)
}

struct Outcome {
    min_clearance: f64,
    goal_reached_at: Option<f64>,
    held: bool,
}

fn run(file: &str, duration: f64) -> Outcome {
    let s = horizon_scenario::load(data(file)).expect("shipped experiment loads");
    let settings = PlannerSettings::from_scenario(&s).unwrap();
    let mut planner = RecedingHorizon::new(&s, settings).unwrap();
    let arm = s.arm.clone();
    let n = arm.n();
    let goal = s.task.goal.q.unwrap();
    let cancel = AtomicBool::new(false);
    let integ = Integrator::new(4);
    let mut state: ArmState = s.task.start;
    let mut plan: Option<Plan> = None;
    let (kp, kd) = (400.0, 40.0);
    let mut min_clearance = f64::INFINITY;
    let mut goal_reached_at = None;
    let mut held = true;
    let steps = (duration / 1e-3).round() as usize;
    for k in 0..steps {
        let t = k as f64 * 1e-3;
        if k % 10 == 0 {
            match planner.plan(t, &state, &estimates(&s, t), &cancel) {
                PlanOutcome::Planned(p) => plan = Some(p),
                PlanOutcome::Preempted { .. } => panic!("nothing raised the flag"),
                PlanOutcome::Failed { status, .. } => eprintln!("t={t:.3}: replan failed: {status:?}"),
            }
        }
        let tau = match &plan {
            Some(p) if t - p.t0 <= 0.3 => {
                let (q_ref, qd_ref, tau_ref) = reference(p, t);
                let m = arm.mass_matrix(&state.q);
                tau_ref + m * ((q_ref - state.q) * kp + (qd_ref - state.qd) * kd)
            }
            // No valid plan: brake.
            _ => arm.mass_matrix(&state.q) * (-state.qd * 20.0) + arm.gravity_torque(&state.q),
        };
        let tau = arm.saturate(&tau);
        state = integ.step(&arm, &state, &tau, 1e-3);
        assert!(state.is_finite());
        min_clearance = min_clearance.min(arm.clearance(&state.q, &s.obstacles_at(t + 1e-3)).value);
        let err = (0..n).map(|i| (state.q[i] - goal[i]).abs()).fold(0.0, f64::max);
        let at_rest = (0..n).all(|i| state.qd[i].abs() < 0.05);
        match goal_reached_at {
            None if err < 0.02 && at_rest => goal_reached_at = Some(t),
            Some(_) if err > 0.05 => held = false,
            _ => {}
        }
    }
    let st = planner.stats();
    assert_eq!(st.replans, st.planned + st.preempted + st.failed, "{st:?}");
    assert!(st.planned > st.replans * 9 / 10, "most replans must succeed: {st:?}");
    eprintln!("{file}: {st:?}, min clearance {min_clearance:.3}, goal at {goal_reached_at:?}");
    Outcome { min_clearance, goal_reached_at, held }
}

#[test]
fn experiment_2_reaches_the_goal_without_collision() {
    let o = run("experiments/exp2.toml", 5.0);
    assert!(o.min_clearance >= 0.0, "collision: min clearance {}", o.min_clearance);
    assert!(o.goal_reached_at.is_some(), "goal not reached");
    assert!(o.held, "goal not held");
}

#[test]
fn default_experiment_avoids_the_crossing_obstacle() {
    let o = run("experiments/default.toml", 6.0);
    assert!(o.min_clearance >= 0.0, "collision: min clearance {}", o.min_clearance);
    assert!(o.goal_reached_at.is_some(), "goal not reached");
    assert!(o.held, "goal not held");
}
