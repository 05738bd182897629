//! `horizon soak` on real processes: a short soak (25 s, 5 s windows, a
//! fixed seed) writes consistent files (a CSV row per window, the JSON's
//! verdict with every criterion, cumulative counts that never go down),
//! the executed motion never collides with the seeded obstacles, goals are
//! sent and accounted for, and nothing is left behind; bad durations exit
//! 2 before anything starts. Judged by outcomes, never by timing: the
//! criteria machine noise can fail (lost, rss_slope, lateness) are
//! advisory here, as in `.ci/run`.

mod common;

use std::process::Stdio;
use std::time::{Duration, Instant};

use common::{horizon, processes_with};
use serde_json::Value;

/// How long the soak may take before the test calls it a hang.
const GUARD: Duration = Duration::from_secs(150);

#[test]
fn a_short_soak_writes_consistent_records_and_leaves_nothing() {
    let set = horizon_messages::ServiceNames::unique_run_id("soak");
    let dir = std::env::temp_dir().join(format!("horizon-test-{set}"));
    let _ = std::fs::remove_dir_all(&dir);
    let mut child = horizon()
        .args(["soak", "--duration", "25s", "--window", "5s", "--seed", "11", "--json"])
        .args(["--advisory", "lost,rss_slope,lateness", "--set", &set, "--out"])
        .arg(&dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let until = Instant::now() + GUARD;
    while child.try_wait().unwrap().is_none() {
        if Instant::now() > until {
            let _ = child.kill();
            panic!("horizon soak did not end within {GUARD:?}");
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    let code = out.status.code();
    assert!(matches!(code, Some(0 | 1)), "exit {code:?}; stderr:\n{stderr}");
    let printed: Value = serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{e}; stderr:\n{stderr}"));
    let file: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("soak.json")).unwrap()).unwrap();
    assert_eq!(printed, file, "--json prints soak.json");
    let v = &file["verdict"];
    for c in ["ran", "collisions", "lost", "goals", "rss_slope", "lateness", "resources"] {
        let r = v["criteria"][c]["result"].as_str().unwrap_or_else(|| panic!("criterion {c} missing: {v}"));
        assert!(["pass", "fail", "not_judged"].contains(&r), "{c}: {r}");
        assert!(v["criteria"][c]["detail"].is_string(), "{c} has no detail");
    }
    // A failed hard criterion, and only that, fails the exit status.
    let hard_fail = v["failed"].as_array().unwrap().iter().any(|f| f["hard"] == true);
    assert_eq!(v["pass"], !hard_fail);
    assert_eq!(code == Some(0), v["pass"] == true, "stderr:\n{stderr}");
    for c in ["ran", "collisions", "resources"] {
        assert_eq!(v["criteria"][c]["result"], "pass", "{c}: {}; stderr:\n{stderr}", v["criteria"][c]["detail"]);
    }
    assert_eq!(v["criteria"]["rss_slope"]["result"], "not_judged", "25 s is too short for the RSS slope");
    assert_eq!(file["collisions"], 0);
    assert_eq!(file["resources_left"], serde_json::json!([]));
    // Goals: sent, and each one accounted for.
    let g = &file["goals"];
    let n = |k: &str| g[k].as_u64().unwrap();
    assert!(n("sent") >= 1, "{g}");
    assert_eq!(n("reached") + n("refused") + n("failed") + n("pending"), n("sent"), "{g}");
    assert_eq!(g["list"].as_array().unwrap().len() as u64, n("sent"));

    // The CSV: a row per window, with consecutive windows and cumulative
    // counts that never go down.
    let csv = std::fs::read_to_string(dir.join("soak.csv")).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len() as u64, file["windows"].as_u64().unwrap());
    assert!(rows.len() >= 4, "{} windows in 25 s of 5 s windows", rows.len());
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap_or_else(|| panic!("no column {name}"));
    let num = |r: &Vec<&str>, name: &str| r[col(name)].parse::<f64>().unwrap();
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), head.len(), "row {i}");
        assert_eq!(num(r, "window"), i as f64);
        assert!(num(r, "t_end_s") > num(r, "t_start_s"));
        if i > 0 {
            assert_eq!(r[col("t_start_s")], rows[i - 1][col("t_end_s")]);
            for c in ["goals_sent", "goals_reached", "goals_refused", "goals_failed", "faults", "restarts"] {
                assert!(num(r, c) >= num(&rows[i - 1], c), "{c} went down in window {i}");
            }
        }
        // Every service reported in every window after the first, and the
        // controller's loop ticked.
        if i > 0 {
            for s in ["plant", "obstacles", "planner", "controller"] {
                assert!(num(r, &format!("{s}_pid")) > 0.0, "{s} silent in window {i}");
                assert!(num(r, &format!("{s}_rss_kib")) > 0.0);
            }
            assert!(num(r, "controller_ticks") > 0.0);
            assert!(num(r, "controller_lateness_count") > 0.0);
        }
        assert_eq!(num(r, "plant_collisions"), 0.0);
    }
    let sent_last = num(rows.last().unwrap(), "goals_sent");
    assert_eq!(sent_last, n("sent") as f64);
    for plot in ["rss.svg", "latency.svg", "goals.svg"] {
        let svg = std::fs::read_to_string(dir.join(plot)).unwrap_or_else(|e| panic!("{plot}: {e}"));
        assert!(svg.contains("<svg"), "{plot}");
    }
    // Nothing of the set is left: processes and shared memory.
    assert!(processes_with(&format!("--run-id {set} ")).is_empty());
    let names = horizon_messages::ServiceNames::new(&set).unwrap();
    assert!(horizon_messages::leftover_services(&names).is_empty());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_durations_and_criteria_exit_2_before_anything_starts() {
    for args in [
        vec!["--duration", "10x"],
        vec!["--duration", "0s"],
        vec!["--duration", "5s"],
        vec!["--duration", "1m", "--window", "1s"],
        vec!["--duration", "1m", "--advisory", "speed"],
        vec!["--duration", "1m", "--faults", "-1"],
    ] {
        let out = horizon().arg("soak").args(&args).args(["--set", "soak-bad-input"]).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains("expected"), "{args:?} says what it expects: {stderr}");
    }
    let out = horizon().args(["soak", "no/such.toml", "--duration", "1m", "--set", "soak-bad-input"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(processes_with("--run-id soak-bad-input ").is_empty());
}
