//! The obstacles binary teaches its options and refuses a bad experiment before
//! touching shared memory. (Its behaviour with real iceoryx2 peers is tested in
//! services/controller/tests/processes.rs and through `horizon run`, which
//! need this binary built: having a test here makes `cargo test --workspace`
//! build it.) The tests are shared with the other services:
//! services/common/cli_tests.rs.

include!("../../common/cli_tests.rs");

service_cli_tests!(env!("CARGO_BIN_EXE_horizon-obstacles"), "obstacles-cli-test", []);

service_bound_tests!(
    env!("CARGO_BIN_EXE_horizon-obstacles"),
    "obstacles-cli-test",
    [("--rate", "-5", "(0, 10000]"), ("--rate", "1e9", "(0, 10000]")]
);
