//! The controller binary teaches its options (including the `planned-gains`
//! law) and refuses a bad experiment before touching shared memory (tests
//! shared with the other services: services/common/cli_tests.rs).

include!("../../common/cli_tests.rs");

service_cli_tests!(
    env!("CARGO_BIN_EXE_horizon-controller"),
    "controller-cli-test",
    ["--law", "planned-gains", "--kp", "--schedule"]
);

#[test]
fn an_unknown_law_is_refused_naming_the_choices() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_horizon-controller"))
        .args(["--law", "lqr", "--run-id", "controller-cli-law"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--law: expected joint, workspace or planned-gains, got \"lqr\""), "stderr: {err}");
}

service_bound_tests!(
    env!("CARGO_BIN_EXE_horizon-controller"),
    "controller-cli-test",
    [
        ("--period-us", "-1000", "from 100 to 100000"),
        ("--period-us", "10", "from 100 to 100000"),
        ("--validity-ms", "-1", "(0, 10000]"),
        ("--state-timeout-ms", "1e12", "(0, 10000]"),
        ("--floor-ticks", "1000000000", "from 0 to 100000"),
        ("--brake-rate", "-10", "(0, 1000]"),
        ("--kp", "-400", "[0, 1000000]"),
        ("--phase-us", "-250", "from 0 to 100000"),
        ("--state-wait-us", "1e3", "from 0 to 100000"),
    ]
);
