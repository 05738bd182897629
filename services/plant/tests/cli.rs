//! The plant binary teaches its options and refuses a bad experiment before
//! touching shared memory. (Its behaviour with real iceoryx2 peers is tested in
//! services/controller/tests/processes.rs and through `horizon run`, which
//! need this binary built: having a test here makes `cargo test --workspace`
//! build it.) The tests are shared with the other services:
//! services/common/cli_tests.rs.

include!("../../common/cli_tests.rs");

service_cli_tests!(env!("CARGO_BIN_EXE_horizon-plant"), "plant-cli-test", []);

service_bound_tests!(
    env!("CARGO_BIN_EXE_horizon-plant"),
    "plant-cli-test",
    [
        ("--period-us", "-1000", "from 100 to 100000"),
        ("--substeps", "100000000", "from 1 to 100"),
        ("--torque-timeout-ms", "-5", "(0, 10000]"),
        ("--torque-wait-us", "-300", "from 0 to 100000"),
        ("--start-q", "-0.5,1e300", "[-100, 100]"),
    ]
);
