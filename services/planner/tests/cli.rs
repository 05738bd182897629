//! The planner binary teaches its options and refuses a bad experiment before
//! touching shared memory (tests shared with the other services:
//! services/common/cli_tests.rs). Its closed-loop behaviour is tested through
//! `horizon run` in tests/tests/run.rs and on simulated time in crates/planner.

include!("../../common/cli_tests.rs");

service_cli_tests!(env!("CARGO_BIN_EXE_horizon-planner"), "planner-cli-test", ["--period-ms", "--budget-ms", "--preempt-m", "--gains"]);
