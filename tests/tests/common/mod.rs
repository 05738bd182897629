//! What the real-process tests share: the `horizon` binary of this profile,
//! one `horizon run … --json` report parsed and checked to leave nothing
//! behind, and the checks every experiment's report must pass.

// Each test binary includes this module and uses a part of it.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::Command;

pub fn target_dir() -> PathBuf {
    // tests/…/target/<profile>/deps/<test>-<hash> → target/<profile>
    let exe = std::env::current_exe().unwrap();
    exe.parent().unwrap().parent().unwrap().to_path_buf()
}

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

pub fn horizon() -> Command {
    let bin = target_dir().join("horizon");
    assert!(bin.is_file(), "{} not built (cargo test --workspace builds it)", bin.display());
    let mut c = Command::new(bin);
    c.current_dir(repo());
    c
}

/// Processes whose command line mentions `needle` (other than this test).
pub fn processes_with(needle: &str) -> Vec<String> {
    let me = std::env::current_exe().unwrap().display().to_string();
    let mut found = Vec::new();
    for e in std::fs::read_dir("/proc").unwrap().flatten() {
        if let Ok(cmd) = std::fs::read(e.path().join("cmdline")) {
            let cmd = String::from_utf8_lossy(&cmd).replace('\0', " ");
            if cmd.contains(needle) && !cmd.contains(&me) {
                found.push(cmd);
            }
        }
    }
    found
}

pub fn run_experiment(file: &str) -> serde_json::Value {
    run_with(file, &[], true)
}

/// `horizon run FILE --json EXTRA...`, checked to print one JSON line, to
/// exit 0 (`success`) or 1, and to leave nothing behind.
pub fn run_with(file: &str, extra: &[&str], success: bool) -> serde_json::Value {
    let out = horizon().args(["run", file, "--json"]).args(extra).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = stdout.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "--json must print exactly one line; stdout: {stdout}\nstderr: {stderr}");
    let r: serde_json::Value = serde_json::from_str(lines[0]).unwrap();
    let want = if success { 0 } else { 1 };
    assert_eq!(
        out.status.code(),
        Some(want),
        "{file} {extra:?}: exit {:?}\nstderr: {stderr}\nreport: {r:#}",
        out.status
    );
    // Nothing left behind: processes of this run, shared memory of this run.
    let run_id = r["run_id"].as_str().unwrap();
    assert!(processes_with(run_id).is_empty(), "processes left: {:?}", processes_with(run_id));
    assert_eq!(r["leftover_iceoryx2"], serde_json::json!([]), "{r:#}");
    let names = horizon_messages::ServiceNames::new(run_id).unwrap();
    assert!(horizon_messages::leftover_services(&names).is_empty());
    assert!(horizon_messages::leftover_nodes(&names).is_empty());
    r
}

pub fn check_safe_and_at_goal(file: &str, r: &serde_json::Value) {
    assert_eq!(r["collisions"], 0, "{file}: collision\n{r:#}");
    assert!(r["min_clearance"].as_f64().unwrap() >= 0.0, "{file}: {r:#}");
    assert_eq!(r["goal_reached"], true, "{file}: goal not reached and held\n{r:#}");
    assert_eq!(r["over_limit_commands"], 0, "{file}: torque beyond the limits\n{r:#}");
    // Counters are consistent: the planner published what it planned, the
    // controller accepted some and rejected none of a healthy planner's.
    assert!(r["planner"]["published"].as_u64().unwrap() > 0);
    assert!(r["planner"]["replans"].as_u64().unwrap() >= r["planner"]["published"].as_u64().unwrap());
    assert!(r["controller"]["ticks"].as_u64().unwrap() > 500, "{r:#}");
    for key in ["state_to_controller", "torque_to_plant", "horizon_to_controller"] {
        assert!(r["latency_us"][key]["count"].as_u64().unwrap_or(0) > 0, "no {key} samples: {r:#}");
    }
    // Both floors of the companion were measured beside the loop, and the
    // report holds the controller's p99 against each.
    for key in ["floor_concurrent_lateness_us", "floor_concurrent_sleep_lateness_us"] {
        assert!(r["controller"][key]["count"].as_u64().unwrap_or(0) > 0, "no {key} samples: {r:#}");
    }
    for key in ["vs_bare_sleep", "vs_sleep_spin"] {
        assert!(r["controller"]["lateness_p99_ratio"][key].as_f64().is_some_and(|x| x >= 0.0), "{key}: {r:#}");
    }
}

/// The effort comparison (README): every key present; the executed effort
/// positive and finite, compared on an interval that covers both the run
/// and the task; where the one-shot was solved, the ratio is the quotient.
pub fn check_effort(file: &str, r: &serde_json::Value) {
    for key in
        ["executed_effort", "oneshot_effort", "oneshot_status", "effort_ratio", "effort_interval_s", "window_objective"]
    {
        assert!(r.get(key).is_some(), "{file}: no {key}\n{r:#}");
    }
    let executed = r["executed_effort"].as_f64().unwrap_or_else(|| panic!("{file}: executed_effort\n{r:#}"));
    assert!(executed > 0.0 && executed.is_finite(), "{file}: {r:#}");
    let interval = r["effort_interval_s"].as_f64().unwrap();
    assert!(interval >= r["goal_deadline"].as_f64().unwrap(), "{file}: {r:#}");
    assert!(r["oneshot_status"].is_string(), "{file}: {r:#}");
    match (r["oneshot_effort"].as_f64(), r["effort_ratio"].as_f64()) {
        (Some(oneshot), Some(ratio)) => {
            assert!(oneshot > 0.0 && oneshot.is_finite(), "{file}: {r:#}");
            assert!(
                (ratio - executed / oneshot).abs() <= 1e-9 * ratio.abs(),
                "{file}: ratio {ratio} != {executed} / {oneshot}"
            );
        }
        (None, ratio) => assert!(ratio.is_none(), "{file}: a ratio without a one-shot effort\n{r:#}"),
        (Some(_), None) => panic!("{file}: a one-shot effort without a ratio\n{r:#}"),
    }
}
