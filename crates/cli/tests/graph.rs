//! `horizon run --graph`: a placement file named on the command line must
//! exist and parse; the error names the file (and, for a bad table, the key).
//! The shipped placement files parse. Nothing is started in these tests: the
//! bin dir does not exist, so `run` stops right after reading its inputs.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().expect("repo root")
}

fn run_with_graph(graph: &str) -> Output {
    Command::new(env!("CARGO_BIN_EXE_horizon"))
        .args(["run", "--graph", graph, "--bin-dir", "/nonexistent"])
        .current_dir(repo_root())
        .output()
        .expect("run horizon")
}

#[test]
fn missing_graph_file_is_refused_with_its_name() {
    let out = run_with_graph("ops/no-such-graph.toml");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("--graph ops/no-such-graph.toml: no such file"), "{stderr}");
}

#[test]
fn unknown_key_in_graph_file_is_refused_naming_file_and_key() {
    let dir = std::env::temp_dir().join(format!("horizon-cli-graph-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("graph.toml");
    std::fs::write(&bad, "[planner]\ncores = 1\n").unwrap();
    let out = run_with_graph(bad.to_str().unwrap());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains(&bad.display().to_string()) && stderr.contains("cores"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn shipped_graph_files_parse() {
    for g in ["ops/graph.toml", "ops/graph-planner-saturated.toml"] {
        let out = run_with_graph(g);
        let stderr = String::from_utf8_lossy(&out.stderr);
        // Past the graph: it fails on the missing service binaries instead.
        assert!(stderr.contains("service binary /nonexistent/horizon-"), "{g}: {stderr}");
    }
}

#[test]
fn external_world_is_an_obstacles_key_and_starts_no_obstacle_source_to_fault() {
    let dir = std::env::temp_dir().join(format!("horizon-cli-graph-ext-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // Only [obstacles] takes `external`.
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[plant]\nexternal = true\n").unwrap();
    let out = run_with_graph(bad.to_str().unwrap());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("[plant] external = true: only [obstacles] takes `external`"), "{stderr}");
    // An external world parses; a stall of the obstacle source it does not start is refused.
    let ext = dir.join("external.toml");
    std::fs::write(&ext, "[obstacles]\nexternal = true\n").unwrap();
    let out = run_with_graph(ext.to_str().unwrap());
    assert!(String::from_utf8_lossy(&out.stderr).contains("service binary /nonexistent/horizon-"));
    let out = Command::new(env!("CARGO_BIN_EXE_horizon"))
        .args(["run", "--graph", ext.to_str().unwrap(), "--bin-dir", "/nonexistent", "--stall", "obstacles@1:10"])
        .current_dir(repo_root())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("--stall") && stderr.contains("starts no obstacle source"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}
