//! `horizon up` and `horizon status` on bad input and with no set running:
//! exit 2 naming the flag, exit 1 saying that no set of that name is up.
//! Nothing is started (the bin dir does not exist; the real-process tests
//! are in tests/tests/up.rs).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().expect("repo root")
}

fn horizon(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_horizon")).args(args).current_dir(repo_root()).output().expect("run horizon")
}

#[test]
fn a_bad_set_name_is_bad_input_for_up_and_status() {
    for cmd in [&["up", "--set", "no/slash", "--bin-dir", "/nonexistent"][..], &["status", "--set", "no/slash"]] {
        let out = horizon(cmd);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{cmd:?}: {stderr}");
        assert!(stderr.contains("--set") && stderr.contains("[A-Za-z0-9_.-]"), "{cmd:?}: {stderr}");
    }
}

#[test]
fn up_bounds_its_status_interval_and_needs_its_binaries() {
    let out = horizon(&["up", "--status-every", "0", "--bin-dir", "/nonexistent"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("--status-every") && stderr.contains("[1, 3600]"), "{stderr}");
    let set = format!("cli-test-none-{}", std::process::id());
    let out = horizon(&["up", "--set", &set, "--bin-dir", "/nonexistent"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("/nonexistent/horizon-plant not found"), "{stderr}");
}

#[test]
fn status_of_a_set_that_is_not_up_says_so_with_exit_1() {
    let set = format!("cli-test-none-{}", std::process::id());
    let out = horizon(&["status", "--set", &set, "--json"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(out.stdout.is_empty());
    assert!(stderr.contains(&format!("no set named \"{set}\" is running")), "{stderr}");
}
