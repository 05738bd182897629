//! `horizon-bridge`'s command line: `--help` teaches the options and the
//! domain variable; bad input (no side, a bad endpoint, a bad
//! `HORIZON_IOX2_CONFIG`, no way to reach the peer) is refused with exit 2
//! and a message naming the flag or the file and key, before any node of
//! the run is created.

use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_horizon-bridge");

fn refused(args: &[&str], env: Option<(&str, &std::path::Path)>, run_id: &str, needles: &[&str]) {
    let mut c = Command::new(BIN);
    c.args(args).args(["--run-id", run_id]);
    if let Some((k, v)) = env {
        c.env(k, v);
    }
    let out = c.output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {:?}\nstderr: {err}", out.status);
    for n in needles {
        assert!(err.contains(n), "{args:?}: stderr does not name {n:?}: {err}");
    }
    let names = horizon_messages::ServiceNames::new(run_id).unwrap();
    assert!(horizon_messages::leftover_nodes(&names).is_empty(), "refused before creating a node");
}

#[test]
fn help_teaches_the_options_and_the_domain() {
    let out = Command::new(BIN).arg("--help").output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for opt in [
        "--side",
        "--listen",
        "--connect",
        "--scout",
        "--poll-us",
        "--run-id",
        "--duration",
        "--out",
        "HORIZON_IOX2_CONFIG",
        "arm/state",
        "plan/horizon",
        "tcp/",
    ] {
        assert!(text.contains(opt), "--help does not mention {opt}");
    }
}

#[test]
fn bad_input_is_refused_before_shared_memory() {
    refused(&["--listen", "tcp/127.0.0.1:7447"], None, "bridge-cli-1", &["--side"]);
    refused(
        &["--side", "robot", "--listen", "udp/127.0.0.1:7447"],
        None,
        "bridge-cli-2",
        &["--listen", "tcp/HOST:PORT"],
    );
    refused(&["--side", "robot", "--connect", "tcp/127.0.0.1:99999"], None, "bridge-cli-3", &["--connect"]);
    refused(&["--side", "sideways", "--scout"], None, "bridge-cli-4", &["--side", "robot", "planner"]);
    refused(&["--side", "robot"], None, "bridge-cli-5", &["--listen", "--connect"]);
    refused(&["--side", "robot", "--scout", "--zenoh", "nonsense/key=1"], None, "bridge-cli-8", &["nonsense/key"]);
    refused(&["--side", "robot", "--scout", "--zenoh", "novalue"], None, "bridge-cli-9", &["--zenoh", "KEY=JSON5"]);
    let dir = std::env::temp_dir().join(format!("hz-bridge-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("bad.toml");
    std::fs::write(&file, "[global]\nprefix = 12\n").unwrap();
    refused(
        &["--side", "planner", "--listen", "tcp/127.0.0.1:7447"],
        Some(("HORIZON_IOX2_CONFIG", &file)),
        "bridge-cli-6",
        &["HORIZON_IOX2_CONFIG", "bad.toml", "global.prefix"],
    );
    let missing = dir.join("missing.toml");
    refused(
        &["--side", "planner", "--listen", "tcp/127.0.0.1:7447"],
        Some(("HORIZON_IOX2_CONFIG", &missing)),
        "bridge-cli-7",
        &["missing.toml"],
    );
    let _ = std::fs::remove_dir_all(dir);
}
