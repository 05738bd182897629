//! `horizon run` end to end for the vertical-plane experiments: arms under
//! gravity, four real processes over real iceoryx2. Judged, as in run.rs, by
//! what cannot flake on a loaded 2-core machine: no collision, goal reached
//! and held (the run stopped early for it), no torque beyond the limits, the
//! effort comparison well formed under the effort-to-go window, nothing left
//! behind. The deadline is only held to within a factor of two: real
//! processes on a loaded machine may arrive a little late.

mod common;

use common::{check_effort, check_safe_and_at_goal, run_experiment};

/// The goal-side checks: held long enough that the run stopped for it (not at
/// the end of `[run] duration`), reached no later than twice the deadline.
fn check_goal_held_in_time(file: &str, r: &serde_json::Value) {
    assert_eq!(r["stop"], "goal held", "{file}: {r:#}");
    let deadline = r["goal_deadline"].as_f64().unwrap_or_else(|| panic!("{file}: goal_deadline\n{r:#}"));
    assert!(deadline > 0.0, "{file}: {r:#}");
    let t = r["time_to_goal"].as_f64().unwrap_or_else(|| panic!("{file}: time_to_goal\n{r:#}"));
    assert!(t > 0.0 && t <= 2.0 * deadline, "{file}: goal at {t} s, due at {deadline} s\n{r:#}");
}

/// What holds whether or not the goal was reached: no collision, no torque
/// beyond the limits, the planner published, the effort comparison well formed.
fn check_safe(file: &str, r: &serde_json::Value) {
    assert_eq!(r["collisions"], 0, "{file}: collision\n{r:#}");
    assert!(r["min_clearance"].as_f64().unwrap() >= 0.0, "{file}: {r:#}");
    assert_eq!(r["over_limit_commands"], 0, "{file}: torque beyond the limits\n{r:#}");
    assert!(r["planner"]["published"].as_u64().unwrap() > 0, "{file}: {r:#}");
    check_effort(file, r);
}

#[test]
fn vertical_experiments_raise_the_arm_past_the_obstacle_and_hold_the_goal() {
    // One after the other: all pin their controller to the same core.
    for file in [
        "data/experiments/vertical.toml",
        "data/experiments/three-link-vertical.toml",
        "data/experiments/six-link-vertical.toml",
    ] {
        let r = run_experiment(file);
        assert_eq!(r["window_objective"]["objective"], "effort-to-go", "{file}: {r:#}");
        eprintln!(
            "{file}: stop {}, time_to_goal {} s (due {} s), executed effort {}, one-shot {} ({}), ratio {}",
            r["stop"],
            r["time_to_goal"],
            r["goal_deadline"],
            r["executed_effort"],
            r["oneshot_effort"],
            r["oneshot_status"],
            r["effort_ratio"]
        );
        check_safe_and_at_goal(file, &r);
        check_safe(file, &r);
        check_goal_held_in_time(file, &r);
    }
}
