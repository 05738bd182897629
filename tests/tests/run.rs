//! `horizon run` end to end: four real processes over real iceoryx2.
//! Judged by what cannot flake on a loaded 2-core machine: no collision of the
//! executed motion, goal reached and held, counters consistent, every process
//! gone and no iceoryx2 resources left.

mod common;

use common::{check_effort, check_safe_and_at_goal, horizon, run_experiment};

#[test]
fn default_experiment_and_experiment_2_run_safely_to_the_goal() {
    // One after the other: all pin their controller to the same core. Also
    // the default sweep tracked with the planner's LQR gains, and with its
    // crossing obstacle replayed from a CSV track.
    for file in [
        "data/experiments/default.toml",
        "data/experiments/exp2.toml",
        "data/experiments/gains.toml",
        "data/experiments/csv-replay.toml",
    ] {
        let r = run_experiment(file);
        check_safe_and_at_goal(file, &r);
        check_effort(file, &r);
        if file.ends_with("default.toml") {
            // Its one-shot is solvable: the comparison has both sides.
            assert!(r["oneshot_effort"].as_f64().is_some_and(|e| e > 0.0), "{r:#}");
            assert!(r["oneshot_status"].as_str().unwrap().contains("solved"), "{r:#}");
        }
        if file.ends_with("gains.toml") {
            // Every plan carries gains and the controller applies them.
            assert_eq!(r["controller"]["law"], "planned-gains", "{r:#}");
            assert_eq!(r["planner"]["gains"], true, "{r:#}");
            assert!(r["planner"]["gains_us"]["count"].as_u64().unwrap() > 0, "{r:#}");
            let tracking = r["controller"]["modes"]["tracking"].as_u64().unwrap();
            let gains = r["controller"]["modes"]["gains"].as_u64().unwrap();
            let failed = r["planner"]["gains_failed"].as_u64().unwrap();
            assert!(
                tracking > 500 && gains > 0 && (gains == tracking || failed > 0),
                "gains on {gains} of {tracking} tracking ticks: {r:#}"
            );
        } else {
            assert_eq!(r["controller"]["law"], "joint", "{r:#}");
            assert_eq!(r["controller"]["modes"]["gains"], 0, "{r:#}");
        }
    }
}

#[test]
fn run_refuses_bad_and_impossible_experiments_before_starting_anything() {
    // A one-shot scenario has no [rhc]/[run].
    let out = horizon().args(["run", "data/scenarios/s1.toml"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("[rhc]"));
    // The thesis's literal Experiment 2 starts inside link 2's ellipse.
    let out = horizon().args(["run", "crates/scenario/tests/fixtures/exp2-literal.toml"]).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("link 2"), "stderr: {err}");
    // A missing file names itself.
    let out = horizon().args(["run", "data/experiments/nope.toml"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("nope.toml"));
}

#[test]
fn thirty_ms_stalls_never_give_torque_beyond_limits_or_a_collision() {
    // Freeze each real-time process for 30 ms mid-motion (SIGSTOP/SIGCONT):
    // what a host that deschedules a vCPU does to us.
    let file = "data/experiments/default.toml";
    let out = horizon()
        .args([
            "run",
            file,
            "--json",
            "--stall",
            "controller@0.6:30",
            "--stall",
            "plant@0.9:30",
            "--stall",
            "planner@1.2:30",
        ])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let r: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap_or_else(|e| panic!("{e}: {stdout}"));
    assert!(out.status.success(), "stderr: {}\n{r:#}", String::from_utf8_lossy(&out.stderr));
    let injected = r["stalls"].as_array().unwrap().iter().filter(|s| s["injected"] == true).count();
    assert_eq!(injected, 3, "{r:#}");
    check_safe_and_at_goal(file, &r);
    assert_eq!(r["leftover_iceoryx2"], serde_json::json!([]));
}
