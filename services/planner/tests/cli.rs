//! The planner binary teaches its options and refuses a bad experiment before
//! touching shared memory (tests shared with the other services:
//! services/common/cli_tests.rs). Its closed-loop behaviour is tested through
//! `horizon run` in tests/tests/run.rs and on simulated time in crates/receding.

include!("../../common/cli_tests.rs");

service_cli_tests!(
    env!("CARGO_BIN_EXE_horizon-planner"),
    "planner-cli-test",
    ["--period-ms", "--budget-ms", "--preempt-m", "--gains"]
);

service_bound_tests!(
    env!("CARGO_BIN_EXE_horizon-planner"),
    "planner-cli-test",
    [
        ("--budget-ms", "-1", "(0, 10000]"),
        ("--budget-ms", "1e9", "(0, 10000]"),
        ("--period-ms", "0", "(0, 1000]"),
        ("--period-ms", "-10", "(0, 1000]"),
        ("--preempt-m", "-0.01", "[0, 10]"),
    ]
);
