// Shared command-line tests of the service binaries, `include!`d by each
// service package's tests/cli.rs (each package keeps its own test target, so
// `cargo test -p <service>` and `cargo test --workspace` build that binary):
//
//     include!("../../common/cli_tests.rs");
//     service_cli_tests!(env!("CARGO_BIN_EXE_horizon-plant"), "plant-cli-test", []);
//
// The macro takes the binary's path, a run id for the refused run, and the
// options beyond the common ones that `--help` must also mention. The
// service's own bounded flags are tested with `service_bound_tests!(bin,
// run_id, [(flag, value, bound), ...])`: each is refused with exit 2 and a
// message naming the flag and the bound, before any shared memory is touched.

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

        service_common_bound_tests!($bin, $run_id);
    };
}

/// Runs `$bin` with `args` and checks a refusal: exit 2, stderr naming every
/// part of `expect`, no node of `run_id` left, and done within 5 s.
fn refused(bin: &str, run_id: &str, args: &[&str], expect: &[&str]) {
    let t0 = std::time::Instant::now();
    let out = std::process::Command::new(bin).args(args).args(["--run-id", run_id]).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: stderr {err}");
    for part in expect {
        assert!(err.contains(part), "{args:?}: {part:?} not in stderr {err}");
    }
    assert!(t0.elapsed() < std::time::Duration::from_secs(5), "{args:?}: took {:?}", t0.elapsed());
    let names = horizon_messages::ServiceNames::new(run_id).unwrap();
    assert!(horizon_messages::leftover_nodes(&names).is_empty(), "{args:?}: refused before creating a node");
}

/// The common bounded flags (`--duration`, `--core`, `--priority`,
/// `--epoch-ns`, `--spin-us`): negative values reach the bound's message
/// (not clap's "unexpected argument"); a CPU beyond this machine's is refused
/// naming the number of online CPUs.
macro_rules! service_common_bound_tests {
    ($bin:expr, $run_id:literal) => {
        #[test]
        fn common_flags_are_bounded_and_negatives_reach_the_message() {
            refused($bin, $run_id, &["--duration", "-1"], &["--duration", "[0, 86400]"]);
            refused($bin, $run_id, &["--duration", "1e9"], &["--duration", "[0, 86400]"]);
            refused($bin, $run_id, &["--duration", "-1e-5"], &["--duration", "[0, 86400]"]);
            refused($bin, $run_id, &["--priority", "0"], &["--priority", "from 1 to 99"]);
            refused($bin, $run_id, &["--priority", "200"], &["--priority", "from 1 to 99"]);
            refused($bin, $run_id, &["--core", "-1"], &["--core", "a CPU number"]);
            refused($bin, $run_id, &["--core", "4000"], &["--core", "online CPUs"]);
            refused($bin, $run_id, &["--spin-us", "5000"], &["--spin-us", "from 0 to 1000"]);
            refused($bin, $run_id, &["--epoch-ns", "-5"], &["--epoch-ns"]);
            refused($bin, $run_id, &["--epoch-ns", "18446744073709551615"], &["--epoch-ns", "at most 60 s ahead"]);
        }
    };
}

/// The service's own bounded flags: `[(flag, value, part of the message)]`.
macro_rules! service_bound_tests {
    ($bin:expr, $run_id:literal, [$(($flag:literal, $value:literal, $bound:literal)),* $(,)?]) => {
        #[test]
        fn service_flags_are_bounded() {
            $(refused($bin, $run_id, &[$flag, $value], &[$flag, $bound]);)*
        }
    };
}
