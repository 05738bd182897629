//! [`RecedingHorizon::set_goal`] in closed loop on simulated time: the
//! default experiment's sweep, then a new goal at t = 3 s (as the planner
//! service does for a goal from `plan/goal`). Judged by what cannot flake:
//! the new goal reached (the shared `horizon_scenario::reach` criterion) and
//! held, no collision, the counters consistent, the warm start kept across
//! the change (no cold start), and a new guide to the new goal.

use std::sync::atomic::AtomicBool;

use horizon_arm::{ArmState, Integrator, Joints};
use horizon_receding::{Plan, PlanOutcome, PlannerSettings, RecedingHorizon};
use horizon_scenario::reach;

mod common;
use common::{data, estimates, reference};

#[test]
fn a_new_goal_mid_run_is_reached_and_held_with_the_warm_start_kept() {
    let s = horizon_scenario::load(data("experiments/default.toml")).expect("shipped experiment loads");
    let mut settings = PlannerSettings::from_scenario(&s).unwrap();
    // Iteration limits, not the machine's load, decide every solve.
    settings.budget = std::time::Duration::from_secs(3600);
    let mut planner = RecedingHorizon::new(&s, settings).unwrap();
    let arm = s.arm.clone();
    let n = arm.n();
    let (t_switch, t_end): (f64, f64) = (3.0, 7.0);
    let new_goal = Joints::from_fn(|i, _| [0.8, 0.4].get(i).copied().unwrap_or(0.0));
    let zero = vec![0.0; n];
    let cancel = AtomicBool::new(false);
    let integ = Integrator::new(4);
    let mut state: ArmState = s.task.start;
    let mut plan: Option<Plan> = None;
    let (kp, kd) = (400.0, 40.0);
    let mut min_clearance = f64::INFINITY;
    let mut held = reach::Reach::default();
    let mut before = None;
    for k in 0..(t_end / 1e-3).round() as usize {
        let t = k as f64 * 1e-3;
        if k == (t_switch / 1e-3) as usize {
            before = Some(planner.stats());
            planner.set_goal(new_goal, Joints::zeros(), t, None);
            let (g, _, arrive_by) = planner.goal();
            assert_eq!(g, new_goal);
            assert!(arrive_by > t, "paced from now: {arrive_by}");
        }
        if k % 10 == 0 {
            match planner.plan(t, &state, &estimates(&s, t), &cancel) {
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
            _ => arm.mass_matrix(&state.q) * (-state.qd * 20.0) + arm.gravity_torque(&state.q),
        };
        state = integ.step(&arm, &state, &arm.saturate(&tau), 1e-3);
        assert!(state.is_finite());
        min_clearance = min_clearance.min(arm.clearance(&state.q, &s.obstacles_at(t + 1e-3)).value);
        if t >= t_switch {
            held.update(t, &state.q.as_slice()[..n], &state.qd.as_slice()[..n], &new_goal.as_slice()[..n], &zero);
        }
    }
    let (before, after) = (before.unwrap(), planner.stats());
    eprintln!("before the new goal {before:?}\nafter {after:?}\nheld since {:?}", held.since);
    assert!(min_clearance >= 0.0, "collision: min clearance {min_clearance}");
    assert!(held.since.is_some(), "the new goal was not reached and held to the end");
    assert_eq!(after.replans, after.planned + after.preempted + after.failed, "{after:?}");
    assert_eq!(after.cold_starts, before.cold_starts, "the new goal must not cost a cold start");
    assert_eq!(
        after.primal_warm_starts,
        before.primal_warm_starts + 1,
        "the replan after it starts from the last plan"
    );
    assert!(after.guides > before.guides, "a new guide to the new goal: {after:?}");
}
