// Shared command-line tests of the service binaries, `include!`d by each
// service package's tests/cli.rs (each package keeps its own test target, so
// `cargo test -p <service>` and `cargo test --workspace` build that binary):
//
//     include!("../../common/cli_tests.rs");
//     service_cli_tests!(env!("CARGO_BIN_EXE_horizon-plant"), "plant-cli-test", []);
//
// The macro takes the binary's path, a run id for the refused run, and the
// options beyond the common ones that `--help` must also mention.

/// `--help` names the common options (and `$extra`); a missing experiment
/// file is refused with a message naming it, before any shared memory is
/// touched (no node of the run id is left).
macro_rules! service_cli_tests {
    ($bin:expr, $run_id:literal, [$($extra:literal),* $(,)?]) => {
        #[test]
        fn help_names_the_common_options() {
            let out = std::process::Command::new($bin).arg("--help").output().unwrap();
            assert!(out.status.success());
            let text = String::from_utf8_lossy(&out.stdout);
            for opt in ["--experiment", "--run-id", "--epoch-ns", "--duration", "--core", "--priority", "--out", $($extra),*] {
                assert!(text.contains(opt), "--help does not mention {opt}");
            }
        }

        #[test]
        fn a_missing_experiment_is_a_clear_error() {
            let out = std::process::Command::new($bin)
                .args(["--experiment", "/nonexistent/exp.toml", "--run-id", $run_id])
                .output()
                .unwrap();
            assert!(!out.status.success());
            let err = String::from_utf8_lossy(&out.stderr);
            assert!(err.contains("/nonexistent/exp.toml"), "stderr: {err}");
            let names = horizon_messages::ServiceNames::new($run_id).unwrap();
            assert!(horizon_messages::leftover_nodes(&names).is_empty(), "refused before creating a node");
        }
    };
}
