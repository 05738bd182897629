//! `horizon check` as a user runs it: the built binary.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().expect("repo root")
}

fn horizon(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_horizon")).args(args).current_dir(repo_root()).output().expect("run horizon")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn temp_file(name: &str, contents: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("horizon-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, contents).unwrap();
    p
}

#[test]
fn good_file_exits_0_with_a_summary() {
    let out = horizon(&["check", "data/scenarios/s1.toml"]);
    let (stdout, stderr) = (text(&out.stdout), text(&out.stderr));
    assert!(out.status.success(), "status {:?}\nstdout {stdout}\nstderr {stderr}", out.status);
    for part in ["S1", "two-link", "2 links", "tracking", "obstacles", "trapezoidal, 12 nodes", "verdict    OK"] {
        assert!(stdout.contains(part), "{part:?} in\n{stdout}");
    }
    assert!(stderr.is_empty(), "{stderr}");
}

#[test]
fn every_shipped_file_checks_ok() {
    let root = repo_root();
    let mut args = vec!["check".to_string()];
    for dir in ["data/arms", "data/scenarios", "data/experiments"] {
        let mut files: Vec<_> = std::fs::read_dir(root.join(dir)).unwrap().map(|e| e.unwrap().path()).collect();
        files.sort();
        args.extend(files.into_iter().map(|p| p.display().to_string()));
    }
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = horizon(&args);
    assert!(out.status.success(), "{}\n{}", text(&out.stdout), text(&out.stderr));
    assert!(text(&out.stdout)
        .contains("rhc        prediction 0.6 s, control 0.3 s, 16 nodes, window objective effort-to-go; run 6 s"));
}

#[test]
fn bad_file_exits_nonzero_and_names_the_key() {
    let s1 = std::fs::read_to_string(repo_root().join("data/scenarios/s1.toml")).unwrap();
    let arm = repo_root().join("data/arms/two-link.toml");
    let bad = s1
        .replace("\"../arms/two-link.toml\"", &format!("'{}'", arm.display()))
        .replace("q = [0.0, 1.0471975511965976]", "q = [0.0, 1.0, 2.0]");
    let f = temp_file("bad-veclen.toml", &bad);
    let out = horizon(&["check", f.to_str().unwrap()]);
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains(&format!("{}: task.start.q: expected 2 numbers (one per link), got 3", f.display())),
        "{stderr}"
    );
}

#[test]
fn impossible_problem_exits_1_and_says_why() {
    let out = horizon(&["check", "crates/scenario/tests/fixtures/exp2-literal.toml"]);
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("start pose is inside link 2's ellipse for obstacle 1 at (0.43, 0.15)"), "{stderr}");
    assert!(text(&out.stdout).contains("IMPOSSIBLE"));
}

#[test]
fn json_gives_exactly_one_object() {
    let out = horizon(&["check", "--json", "data/experiments/exp2.toml"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    let mut stream = serde_json::Deserializer::from_str(&stdout).into_iter::<serde_json::Value>();
    let v = stream.next().expect("one JSON value").expect("valid JSON");
    assert!(stream.next().is_none(), "exactly one JSON value:\n{stdout}");
    assert!(v.is_object());
    assert_eq!(v["ok"], true);
    assert_eq!(v["kind"], "experiment");
    assert_eq!(v["arm"]["links"], 2);
    assert_eq!(v["rhc"]["nodes"], 16);
    assert_eq!(v["solver"]["method"], "trapezoidal");
    assert!(v["start_clearance"]["value"].as_f64().unwrap() > 0.0);
}

#[test]
fn json_for_a_bad_file_is_one_object_too() {
    let f = temp_file("malformed.toml", "name = \"x\"\n[task\n");
    let out = horizon(&["check", "--json", f.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let v: serde_json::Value = serde_json::from_str(text(&out.stdout).trim()).expect("one JSON object");
    assert_eq!(v["ok"], false);
    assert_eq!(v["status"], "invalid");
    assert!(v["errors"][0].as_str().unwrap().contains("malformed TOML"));
    assert!(text(&out.stderr).contains("malformed TOML"));
}

#[test]
fn missing_file_and_usage_errors() {
    let out = horizon(&["check", "no/such/file.toml"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("no/such/file.toml: cannot read"));
    let out = horizon(&["check"]);
    assert!(!out.status.success());
}

#[test]
fn help_teaches() {
    let out = horizon(&["--help"]);
    let s = text(&out.stdout);
    assert!(out.status.success());
    assert!(s.contains("check") && s.contains("Example"), "{s}");
    let out = horizon(&["check", "--help"]);
    let s = text(&out.stdout);
    assert!(
        s.contains("--json") && s.contains("horizon check data/scenarios/s1.toml") && s.contains("Exit status"),
        "{s}"
    );
}
