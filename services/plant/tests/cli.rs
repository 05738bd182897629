//! The plant binary teaches its options and refuses a bad experiment before
//! touching shared memory. (Its behaviour with real iceoryx2 peers is tested in
//! services/controller/tests/processes.rs and through `horizon run`, which
//! need this binary built: having a test here makes `cargo test --workspace`
//! build it.)

use std::process::Command;

#[test]
fn help_names_the_common_options() {
    let out = Command::new(env!("CARGO_BIN_EXE_horizon-plant")).arg("--help").output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for opt in ["--experiment", "--run-id", "--epoch-ns", "--duration", "--core", "--priority", "--out"] {
        assert!(text.contains(opt), "--help does not mention {opt}");
    }
}

#[test]
fn a_missing_experiment_is_a_clear_error() {
    let out = Command::new(env!("CARGO_BIN_EXE_horizon-plant"))
        .args(["--experiment", "/nonexistent/exp.toml", "--run-id", "plant-cli-test"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("exp.toml"), "stderr: {err}");
}
