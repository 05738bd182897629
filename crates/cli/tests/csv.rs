//! A CSV-replay obstacle with a bad file is refused by `horizon check` and
//! by `horizon run` before any service starts, naming the experiment file,
//! the obstacle key, the CSV file and its line; the shipped example checks.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().expect("repo root")
}

fn horizon(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_horizon")).args(args).current_dir(repo_root()).output().expect("run horizon")
}

/// An experiment (copy of the shipped csv-replay one) whose track is `csv`.
fn bad_experiment(csv: &str) -> (PathBuf, PathBuf) {
    let dir = std::env::temp_dir().join(format!("horizon-cli-csv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let shipped = std::fs::read_to_string(repo_root().join("data/experiments/csv-replay.toml")).unwrap();
    let arm = repo_root().join("data/arms/two-link.toml");
    let text = shipped
        .replace("\"../arms/two-link.toml\"", &format!("{:?}", arm.display().to_string()))
        .replace("\"../obstacles/crossing.csv\"", "\"track.csv\"");
    let exp = dir.join("exp.toml");
    std::fs::write(&exp, text).unwrap();
    std::fs::write(dir.join("track.csv"), csv).unwrap();
    (exp, dir.join("track.csv"))
}

#[test]
fn shipped_csv_experiment_checks_ok() {
    let out = horizon(&["check", "data/experiments/csv-replay.toml", "data/experiments/gains.toml"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("moving along 31 waypoints from (0.47, 0.35) at 0 s to (0.47, -0.6) at 3 s"), "{stdout}");
    assert!(stdout.contains("controller law joint;"), "{stdout}");
    assert!(
        stdout.contains(
            "controller law planned-gains; LQR weights q 10000, qd 10, r 1, step 0.002 s (the planner sends gains)"
        ),
        "{stdout}"
    );
}

#[test]
fn bad_csv_is_refused_by_check_and_run_before_anything_starts() {
    let (exp, track) = bad_experiment("t,x,y\n0.0,0.47,0.35\n0.2,0.47,0.30\n0.1,0.47,0.25\n");
    let expected = format!(
        "{}: obstacle[0].csv: {} line 4: expected t strictly increasing, got t = 0.1 after t = 0.2",
        exp.display(),
        track.display()
    );
    for cmd in ["check", "run"] {
        // A bin dir without service binaries: `run` must fail on the file, not on them.
        let out = horizon(
            &[cmd, exp.to_str().unwrap(), "--bin-dir", "/nonexistent"].as_slice()[..if cmd == "run" { 4 } else { 2 }],
        );
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{cmd}: must fail");
        assert!(stderr.contains(&expected), "{cmd}: {expected:?} in\n{stderr}");
        assert!(!stderr.contains("starting") && !stderr.contains("panicked"), "{cmd}: {stderr}");
    }
}
