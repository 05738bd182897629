//! The planner binary teaches its options and refuses bad ones before touching
//! shared memory. (Its closed-loop behaviour is tested through `horizon run`
//! in tests/tests/run.rs and on simulated time in crates/planner.)

use std::process::Command;

#[test]
fn help_names_the_options() {
    let out = Command::new(env!("CARGO_BIN_EXE_horizon-planner")).arg("--help").output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for opt in ["--period-ms", "--budget-ms", "--preempt-m", "--experiment", "--run-id", "--epoch-ns"] {
        assert!(text.contains(opt), "--help does not mention {opt}");
    }
}

#[test]
fn a_missing_experiment_is_a_clear_error() {
    let out = Command::new(env!("CARGO_BIN_EXE_horizon-planner"))
        .args(["--experiment", "/nonexistent/exp.toml", "--run-id", "planner-cli-test"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("exp.toml"), "stderr: {err}");
}
