//! Faults with real processes: `horizon run --fault` kills a service mid-run
//! and the supervisor answers by its policy (ops/graph.toml's defaults): the
//! planner and the obstacle source are restarted and the goal is still
//! reached; the loss of the controller is a protective stop, the drive
//! (plant) brakes and locks its holding brake, the arm comes to rest within
//! the promised time. Judged by what cannot flake on a loaded 2-core
//! machine: restart counts, no collision, no torque beyond a limit, goal
//! reached (the default experiment's deadline is 2.5 s of a 5 s run), the
//! brake bound, nothing left behind. A silenced source (running, publishing
//! nothing) makes the arm brake and hold, and it resumes; a corrupt message
//! on any topic is refused and counted by its receivers.

mod common;

use std::sync::Mutex;

use common::{check_safe_and_at_goal, run_with};
use serde_json::json;

/// One run at a time: every run pins its controller to the same core.
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

fn run(file: &str, fault: &str, success: bool) -> serde_json::Value {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|p| p.into_inner());
    run_with(file, &["--fault", fault], success)
}

fn restarts(r: &serde_json::Value) -> [u64; 4] {
    ["plant", "obstacles", "planner", "controller"].map(|s| r["restarts"][s].as_u64().unwrap_or(u64::MAX))
}

fn check_fault_injected(r: &serde_json::Value, spec: &str) {
    let f = &r["faults"][0];
    assert_eq!(f["spec"], spec, "{r:#}");
    assert!(f["injected_at_s"].as_f64().is_some(), "{spec} not injected: {r:#}");
    assert!(f["effect"].as_str().unwrap().starts_with("killed"), "{r:#}");
    assert!(r["max_torque_ratio"].as_f64().unwrap() <= 1.0 + 1e-9, "{r:#}");
}

#[test]
fn a_killed_planner_is_restarted_and_the_goal_still_reached() {
    let file = "data/experiments/default.toml";
    let r = run(file, "kill:planner@0.5", true);
    check_fault_injected(&r, "kill:planner@0.5");
    assert_eq!(restarts(&r), [0, 0, 1, 0], "{r:#}");
    assert_eq!(r["protective_stop"], json!(false), "{r:#}");
    // The new process's horizons were executed, after its restart.
    let f = &r["faults"][0];
    let (restarted, executed) = (f["restarted_at_s"].as_f64(), f["new_planner_executed_at_s"].as_f64());
    assert!(restarted.zip(executed).is_some_and(|(r, x)| x >= r), "{r:#}");
    check_safe_and_at_goal(file, &r);
}

#[test]
fn a_killed_obstacle_source_is_restarted_and_the_goal_still_reached() {
    let file = "data/experiments/default.toml";
    let r = run(file, "kill:obstacles@0.3", true);
    check_fault_injected(&r, "kill:obstacles@0.3");
    assert_eq!(restarts(&r), [0, 1, 0, 0], "{r:#}");
    check_safe_and_at_goal(file, &r);
}

#[test]
fn a_killed_controller_is_a_protective_stop_with_the_arm_braked_to_rest() {
    // Under gravity: the brake must also hold the arm up.
    let file = "data/experiments/vertical.toml";
    let r = run(file, "kill:controller@1.0", false);
    check_fault_injected(&r, "kill:controller@1");
    assert_eq!(r["stop"], "protective stop", "{r:#}");
    let ps = &r["protective_stop"];
    assert_eq!(ps["service"], "controller", "{r:#}");
    let rest = ps["rest_after_s"].as_f64().unwrap_or_else(|| panic!("the arm did not come to rest: {r:#}"));
    assert!(rest <= horizon_plant_model::BRAKE_MAX_S + 0.25, "at rest {rest} s after the loss: {r:#}");
    assert_eq!(restarts(&r), [0, 0, 0, 0], "a critical service is not restarted: {r:#}");
    assert_eq!(r["collisions"], 0, "{r:#}");
    assert_eq!(r["over_limit_commands"], 0, "{r:#}");
}

fn braking_s(r: &serde_json::Value) -> f64 {
    r["braking_s"].as_f64().unwrap_or_else(|| panic!("braking_s: {r:#}"))
}

#[test]
fn a_silent_obstacle_source_stops_the_arm_until_the_world_is_fresh_again() {
    let file = "data/experiments/default.toml";
    let r = run(file, "silence:obstacles@0.3:1000", true);
    assert!(r["faults"][0]["effect"].as_str().unwrap().starts_with("silenced"), "{r:#}");
    // A second of silence is four times the world timeout: the planner must
    // have refused to plan on it, and the arm braked while it waited.
    assert!(r["planner"]["stale_world_skips"].as_u64().unwrap() > 0, "{r:#}");
    // About 100 sets withheld (a second at 100 Hz), none by the others.
    let withheld = &r["silenced_publishes"];
    assert!((50..=150).contains(&withheld["obstacles"].as_u64().unwrap()), "{withheld}");
    assert_eq!(withheld["plant"].as_u64(), Some(0), "{withheld}");
    assert!(braking_s(&r) > 0.0, "{r:#}");
    assert_eq!(restarts(&r), [0, 0, 0, 0], "{r:#}");
    check_safe_and_at_goal(file, &r);
}

#[test]
fn a_silent_planner_makes_the_arm_brake_and_hold_then_resume() {
    let file = "data/experiments/default.toml";
    let r = run(file, "silence:planner@0.5:800", true);
    assert!(braking_s(&r) > 0.0, "{r:#}");
    assert!(r["silenced_publishes"]["planner"].as_u64().unwrap() > 0, "{r:#}");
    // It stopped tracking in the silence and tracked again after it.
    let resumed = r["faults"][0]["tracking_resumed_at_s"].as_f64();
    assert!(resumed.is_some_and(|t| t >= 0.5), "{r:#}");
    check_safe_and_at_goal(file, &r);
}

#[test]
fn corrupt_messages_are_refused_and_counted_by_every_receiver() {
    let file = "data/experiments/default.toml";
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|p| p.into_inner());
    // The state twice: a second corruption of a topic reuses the first's publisher.
    let faults =
        ["corrupt:state@0.4", "corrupt:obstacles@0.6", "corrupt:torque@0.8", "corrupt:horizon@1", "corrupt:state@1.2"];
    let args: Vec<&str> = faults.iter().flat_map(|f| ["--fault", f]).collect();
    let r = run_with(file, &args, true);
    for (i, f) in faults.iter().enumerate() {
        assert_eq!(r["faults"][i]["spec"], *f, "{r:#}");
        assert!(r["faults"][i]["effect"].as_str().unwrap().starts_with("published"), "{f}: {r:#}");
    }
    // Each lie reached each of its receivers, which judge every message
    // they drain (not only the newest), and was refused and counted there,
    // once.
    let count = |v: &serde_json::Value| v.as_u64().unwrap_or_else(|| panic!("not a count: {r:#}"));
    assert_eq!(count(&r["planner"]["rejected_states"]["non_finite"]), 2, "{r:#}");
    assert_eq!(count(&r["planner"]["rejected_obstacle_sets"]["non_finite"]), 1, "{r:#}");
    assert_eq!(count(&r["rejected_states"]["non_finite"]), 2, "the controller used a NaN state? {r:#}");
    assert_eq!(count(&r["rejected_commands_by_reason"]["non_finite"]), 1, "the plant never saw the NaN torque? {r:#}");
    assert_eq!(count(&r["rejected_by_reason"]["non_finite"]), 1, "{r:#}");
    // Nothing was acted on: the motion stayed finite, within the limits and clear.
    assert!(r["max_torque_ratio"].as_f64().unwrap() <= 1.0 + 1e-9, "{r:#}");
    check_safe_and_at_goal(file, &r);
}
