//! The planner in closed loop on simulated time: plant integrator, a
//! computed-torque tracker on the newest plan, obstacles moving as scripted.
//! Judged by what cannot flake: no collision of the executed motion, goal
//! reached and held, counters consistent, counts of failed plans (with a
//! solve budget no replan can reach, so that iteration limits, not the load
//! of the machine, decide every solve).

use std::sync::atomic::AtomicBool;

use horizon_arm::{ArmState, Integrator};
use horizon_nlp::Status;
use horizon_receding::{Plan, PlanOutcome, PlanStats, PlannerSettings, RecedingHorizon};
use horizon_scenario::{Scenario, WindowObjective};

mod common;
use common::{data, estimates, reference};

struct Outcome {
    min_clearance: f64,
    goal_reached_at: Option<f64>,
    held: bool,
    stats: PlanStats,
}

fn run(file: &str, duration: f64) -> Outcome {
    let s = horizon_scenario::load(data(file)).expect("shipped experiment loads");
    let settings = PlannerSettings::from_scenario(&s).unwrap();
    let o = closed_loop(&s, settings, duration, |_, _| {});
    let st = o.stats;
    assert!(st.planned > st.replans * 9 / 10, "most replans must succeed: {st:?}");
    eprintln!("{file}: {st:?}, min clearance {:.3}, goal at {:?}", o.min_clearance, o.goal_reached_at);
    o
}

/// Runs the planner on simulated time from the experiment's start state;
/// `seen` gets every replan's time and outcome.
fn closed_loop(
    s: &Scenario,
    settings: PlannerSettings,
    duration: f64,
    mut seen: impl FnMut(f64, &PlanOutcome),
) -> Outcome {
    let mut planner = RecedingHorizon::new(s, settings).unwrap();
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
            let out = planner.plan(t, &state, &estimates(s, t), &cancel);
            seen(t, &out);
            match out {
                // As the controller (`status::is_executable`): a
                // least-violating plan runs only if it is clear of the
                // obstacles themselves; otherwise the last plan stays.
                PlanOutcome::Planned(p) if p.status.is_success() || p.clear_of_obstacles => plan = Some(p),
                PlanOutcome::Planned(_) => {}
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
    Outcome { min_clearance, goal_reached_at, held, stats: st }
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

fn orbit_walk() -> Scenario {
    horizon_scenario::load(data("experiments/orbit-walk.toml")).expect("shipped experiment loads")
}

/// Settings with a budget no solve reaches: every outcome is decided by
/// iteration counts and the arithmetic, not by the machine's load.
fn unbounded(s: &Scenario, retry_share: f64) -> PlannerSettings {
    let mut settings = PlannerSettings::from_scenario(s).unwrap();
    settings.budget = std::time::Duration::from_secs(3600);
    settings.retry_share = retry_share;
    settings
}

/// The defect: from t ≈ 0.26 s the arm is mid-passage under the orbiting
/// obstacle at ~4 rad/s, and no torque-limited motion from the measured
/// state keeps the clearance margin against the newest prediction: the
/// problem as posed is infeasible (not slow: without a time limit the solver
/// ends Infeasible or at its iteration limit), while the obstacle is not yet
/// inside an ellipse, so no escape either. Without the retry the planner
/// fails every replan of that stretch.
///
/// The window objective is pinned to the thesis's soft-goal terms, which
/// hurry the arm into the passage within 0.26 s; the default effort-to-go
/// window paces the sweep to the task's 4 s and meets the obstacle
/// elsewhere (its closed loop is `orbit_walk_plans_every_replan_through_the_passage`).
#[test]
fn orbit_walk_without_retry_fails_in_the_passage() {
    let s = orbit_walk();
    let mut failed = Vec::new();
    let settings = PlannerSettings { objective: WindowObjective::SoftGoal, ..unbounded(&s, 0.0) };
    let o = closed_loop(&s, settings, 0.6, |t, out| {
        if let PlanOutcome::Failed { status, .. } = out {
            assert!(
                matches!(status, Status::Infeasible | Status::MaxIterations | Status::RestorationFailed),
                "t={t}: {status:?}"
            );
            failed.push(t);
        }
    });
    eprintln!("orbit-walk, no retry: {:?}, failed at {failed:?}", o.stats);
    assert!(o.stats.failed >= 10, "{:?}", o.stats);
    assert!(failed.iter().all(|&t| (0.2..0.5).contains(&t)), "{failed:?}");
    assert_eq!(o.stats.retries, 0);
}

/// The fix: a failed solve from a clear start is retried in elastic mode,
/// so the planner publishes a plan at every replan — least-violating ones
/// with the honest status `SolvedElastic` (never a success), never a plan
/// marked solved that was not.
#[test]
fn orbit_walk_plans_every_replan_through_the_passage() {
    let s = orbit_walk();
    let settings = unbounded(&s, 0.3);
    let mut relaxed = 0;
    let o = closed_loop(&s, settings, 6.0, |t, out| match out {
        PlanOutcome::Planned(p) => {
            if p.status.is_success() {
                assert!(p.violation <= 1e-5, "t={t}: solved plan violates by {}", p.violation);
            } else {
                assert_eq!(p.status, Status::SolvedElastic, "t={t}");
                assert!(p.escape || p.retried, "t={t}: an elastic plan that is neither escape nor retry");
                if p.retried {
                    relaxed += 1;
                    // It cuts into the 2 cm margin only, so the controller
                    // may run it.
                    assert!(p.clear_of_obstacles, "t={t}: a retry plan that enters an obstacle");
                    // Least violation of the margin-inflated ellipses: the
                    // violation is a fraction of the margin, not a collision.
                    assert!(p.violation > 0.0 && p.violation < 0.2, "t={t}: violation {}", p.violation);
                }
            }
        }
        PlanOutcome::Failed { status, .. } => panic!("t={t}: replan failed: {status:?}"),
        PlanOutcome::Preempted { .. } => unreachable!(),
    });
    eprintln!(
        "orbit-walk, retry: {:?}, min clearance {:.3}, goal at {:?}",
        o.stats, o.min_clearance, o.goal_reached_at
    );
    assert_eq!(o.stats.failed, 0, "{:?}", o.stats);
    assert!(o.stats.retries >= 1 && o.stats.relaxed as usize == relaxed, "{:?}", o.stats);
    assert!(o.min_clearance >= 0.0, "collision: min clearance {}", o.min_clearance);
    assert!(o.goal_reached_at.is_some(), "goal not reached");
    assert!(o.held, "goal not held");
}
