//! `horizon solve` and `horizon compare` as a user runs them: the built binary.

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

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("horizon-solve-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn temp_file(name: &str, contents: &str) -> PathBuf {
    let dir = temp_dir("files");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, contents).unwrap();
    p
}

fn show(out: &Output) -> String {
    format!("status {:?}\nstdout:\n{}\nstderr:\n{}", out.status, text(&out.stdout), text(&out.stderr))
}

#[test]
fn json_is_exactly_one_object_with_the_contract_keys() {
    let out = horizon(&["solve", "data/scenarios/s1.toml", "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let stdout = text(&out.stdout);
    // Exactly one JSON value on stdout, nothing else.
    let mut stream = serde_json::Deserializer::from_str(&stdout).into_iter::<serde_json::Value>();
    let v = stream.next().expect("a JSON value").expect("valid JSON");
    assert!(stream.next().is_none(), "more than one JSON value:\n{stdout}");
    let o = v.as_object().expect("an object");
    for key in [
        "scenario",
        "method",
        "nodes",
        "status",
        "objective",
        "iterations",
        "solve_ms",
        "max_defect",
        "min_clearance",
        "node_clearance",
        "continuous_clearance",
        "evaluations",
        "variables",
        "constraints",
        "replay_q_error",
        "replay_qd_error",
        "clearance_mode",
    ] {
        assert!(o.contains_key(key), "{key} missing in {stdout}");
    }
    assert_eq!(o["method"], "trapezoidal");
    assert_eq!(o["nodes"], 12);
    assert_eq!(o["status"], "solved");
    assert_eq!(o["success"], true);
    assert_eq!(o["clearance_mode"], "adaptive");
    assert!(o["scenario"].as_str().unwrap().starts_with("S1"));
    assert!(o["objective"].as_f64().unwrap() > 0.0);
    assert!(o["max_defect"].as_f64().unwrap() <= 1e-6);
    assert!(o["min_clearance"].as_f64().unwrap() >= -1e-4);
    assert_eq!(o["min_clearance"], o["continuous_clearance"]);
}

#[test]
fn table_by_default_and_cli_overrides_the_file() {
    let out = horizon(&["solve", "data/scenarios/s1.toml", "--method", "dmoc", "--nodes", "10"]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let stdout = text(&out.stdout);
    for part in [
        "S1",
        "method                 dmoc",
        "nodes                  10",
        "status                 solved",
        "objective",
        "iterations",
        "evaluations",
        "NLP variables",
        "NLP constraints",
        "Jacobian / Hessian nnz",
        "max defect",
        "node clearance",
        "continuous clearance",
        "replay error",
        "solve time",
    ] {
        assert!(stdout.contains(part), "{part:?} in\n{stdout}");
    }
}

fn is_complete_svg(path: &Path) -> bool {
    let s = std::fs::read_to_string(path).unwrap_or_default();
    let s = s.trim();
    s.starts_with("<svg") && s.ends_with("</svg>") && s.matches("<svg").count() == s.matches("</svg>").count()
}

#[test]
fn out_writes_the_trajectory_csv_and_plots() {
    let dir = temp_dir("out").join("nested");
    let d = dir.to_str().unwrap();
    let out = horizon(&["solve", "data/scenarios/s1.toml", "--nodes", "14", "--out", d]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let csv = std::fs::read_to_string(dir.join("trajectory.csv")).expect("trajectory.csv");
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "t,q1,q2,qd1,qd2,tau1,tau2");
    assert_eq!(lines.len(), 1 + 14, "header + one row per node:\n{csv}");
    for l in &lines[1..] {
        let cols: Vec<f64> = l.split(',').map(|c| c.parse().expect("a number")).collect();
        assert_eq!(cols.len(), 7, "{l}");
    }
    assert_eq!(lines[1].split(',').next(), Some("0"));
    assert!((lines[14].split(',').next().unwrap().parse::<f64>().unwrap() - 2.0).abs() < 1e-12);
    let dense = std::fs::read_to_string(dir.join("dense.csv")).expect("dense.csv");
    assert!(dense.lines().count() > 14);
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).expect("report.json");
    assert_eq!(report["nodes"], 14);
    for svg in ["joints.svg", "torques.svg", "workspace.svg"] {
        assert!(is_complete_svg(&dir.join(svg)), "{svg} is not a complete <svg>…</svg>");
    }
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("tmp"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
    let _ = std::fs::remove_dir_all(dir.parent().unwrap());
}

#[test]
fn bad_file_exits_2_naming_the_key() {
    let s1 = std::fs::read_to_string(repo_root().join("data/scenarios/s1.toml")).unwrap();
    let arm = repo_root().join("data/arms/two-link.toml");
    let bad = s1
        .replace("arm = \"../arms/two-link.toml\"", &format!("arm = {:?}", arm.display().to_string()))
        .replace("w_u = 1.0", "w_u = \"heavy\"");
    let f = temp_file("bad-weight.toml", &bad);
    let out = horizon(&["solve", f.to_str().unwrap(), "--json"]);
    assert_eq!(out.status.code(), Some(2), "{}", show(&out));
    let stderr = text(&out.stderr);
    assert!(stderr.contains("bad-weight.toml") && stderr.contains("task.w_u"), "{stderr}");
    assert!(stderr.contains("expected"), "{stderr}");
    assert!(text(&out.stdout).trim().is_empty(), "no report for an invalid file");
}

#[test]
fn impossible_problem_exits_1_before_solving() {
    let out = horizon(&["solve", "crates/scenario/tests/fixtures/exp2-literal.toml"]);
    assert_eq!(out.status.code(), Some(1), "{}", show(&out));
    let stderr = text(&out.stderr);
    assert!(stderr.contains("exp2-literal.toml") && stderr.contains("start pose"), "{stderr}");
    assert!(stderr.contains("impossible"), "{stderr}");
    assert!(text(&out.stdout).trim().is_empty(), "nothing solved, nothing reported");
}

#[test]
fn too_few_nodes_is_a_command_line_error() {
    let out = horizon(&["solve", "data/scenarios/s1.toml", "--method", "lgl", "--nodes", "2"]);
    assert_eq!(out.status.code(), Some(2), "{}", show(&out));
    assert!(text(&out.stderr).contains("--nodes"), "{}", show(&out));
}

#[test]
fn solver_failure_exits_3_with_the_status_on_stderr() {
    let out = horizon(&["solve", "data/scenarios/s1.toml", "--max-iterations", "1", "--json"]);
    assert_eq!(out.status.code(), Some(3), "{}", show(&out));
    let v: serde_json::Value = serde_json::from_str(&text(&out.stdout)).expect("still one JSON object");
    assert_eq!(v["success"], false);
    let status = v["status"].as_str().unwrap().to_string();
    assert!(text(&out.stderr).contains(&status), "{}", show(&out));
}

#[test]
fn compare_prints_a_markdown_table() {
    let dir = temp_dir("compare");
    let out = horizon(&[
        "compare",
        "data/scenarios/s1.toml",
        "--nodes",
        "8,12",
        "--reference-nodes",
        "40",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", show(&out));
    let stdout = text(&out.stdout);
    assert!(stdout.contains("| method | N | status | objective |"), "{stdout}");
    assert!(stdout.contains("Reference: hermite-simpson on 40 nodes"), "{stdout}");
    for m in ["trapezoidal", "hermite-simpson", "lgl", "dmoc"] {
        for n in [8, 12] {
            assert!(stdout.contains(&format!("| {m} | {n} |")), "{m} N={n} in\n{stdout}");
        }
    }
    let csv = std::fs::read_to_string(dir.join("compare.csv")).expect("compare.csv");
    assert_eq!(csv.lines().count(), 1 + 8, "{csv}");
    assert!(is_complete_svg(&dir.join("s1.svg")), "s1.svg");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn help_teaches_with_examples() {
    for cmd in ["solve", "compare"] {
        let out = horizon(&[cmd, "--help"]);
        assert!(out.status.success(), "{}", show(&out));
        let h = text(&out.stdout);
        assert!(h.contains("Examples:") && h.contains(&format!("horizon {cmd} ")), "{h}");
        assert!(h.contains("Exit status"), "{h}");
    }
}
