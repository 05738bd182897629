//! `horizon up` and `horizon status` on real processes: the set comes up
//! and its live status advances, a second instance of the same name is
//! refused, a restarted service rejoins the set's epoch, SIGTERM stops
//! everything and leaves nothing behind, and after `kill -9` of `horizon up`
//! and of every service the next `horizon up` cleans up and runs. Judged by
//! outcomes (exit codes, counters, pids, resources), with generous guards
//! only against a hang.

mod common;

use std::process::{Child, Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use common::{horizon, processes_with};
use serde_json::Value;

static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// How long anything may take before the test calls it a hang.
const GUARD: Duration = Duration::from_secs(120);

fn unique_set(tag: &str) -> String {
    horizon_messages::ServiceNames::unique_run_id(tag)
}

fn up(set: &str, dir: &std::path::Path) -> Child {
    std::fs::create_dir_all(dir).unwrap();
    horizon()
        .args(["up", "--set", set, "--status-every", "2", "--out"])
        .arg(dir)
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(dir.join("up.stderr")).unwrap())
        .spawn()
        .unwrap()
}

/// `horizon status --set SET --json`: (exit code, the object when 0).
fn status(set: &str) -> (Option<i32>, Option<Value>) {
    let out = horizon().args(["status", "--set", set, "--json"]).output().unwrap();
    let v = (out.status.code() == Some(0)).then(|| serde_json::from_slice(&out.stdout).unwrap());
    (out.status.code(), v)
}

/// Polls until `ok` holds of the status (every service reported), or panics
/// at the guard (with the up's stderr).
fn wait_status(set: &str, dir: &std::path::Path, what: &str, ok: impl Fn(&Value) -> bool) -> Value {
    let until = Instant::now() + GUARD;
    loop {
        if let (_, Some(v)) = status(set) {
            if ["plant", "obstacles", "planner", "controller"].iter().all(|s| !v["services"][s].is_null()) && ok(&v) {
                return v;
            }
        }
        assert!(
            Instant::now() < until,
            "{what}: not within {GUARD:?}; horizon up said:\n{}",
            std::fs::read_to_string(dir.join("up.stderr")).unwrap_or_default()
        );
        std::thread::sleep(Duration::from_millis(300));
    }
}

fn wait_exit(child: &mut Child) -> std::process::ExitStatus {
    let until = Instant::now() + GUARD;
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s;
        }
        assert!(Instant::now() < until, "horizon up did not stop within {GUARD:?}");
        std::thread::sleep(Duration::from_millis(100));
    }
}

fn signal(pid: u64, sig: &str) {
    let ok = Command::new("kill").args([sig, &pid.to_string()]).status().unwrap().success();
    assert!(ok, "kill {sig} {pid}");
}

fn pid_of(v: &Value, service: &str) -> u64 {
    v["services"][service]["pid"].as_u64().unwrap()
}

fn alive(pid: u64) -> bool {
    // A zombie is not alive (it is waiting to be reaped).
    std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .map(|s| s.rsplit(')').next().is_some_and(|r| !r.trim_start().starts_with('Z')))
        .unwrap_or(false)
}

fn assert_nothing_left(set: &str) {
    assert!(processes_with(&format!("--run-id {set} ")).is_empty(), "processes left: {:?}", processes_with(set));
    let names = horizon_messages::ServiceNames::new(set).unwrap();
    assert_eq!(horizon_messages::leftover_services(&names), Vec::<String>::new());
    assert_eq!(horizon_messages::leftover_nodes(&names), Vec::<(String, bool)>::new());
}

#[test]
fn up_runs_until_sigterm_with_live_status_one_instance_per_name_and_nothing_left() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let set = unique_set("up");
    let dir = std::env::temp_dir().join(format!("horizon-test-{set}"));
    assert_eq!(status(&set).0, Some(1), "no set of that name is running yet");
    let mut child = up(&set, &dir);

    // All four report, and their counters advance between two statuses.
    let first = wait_status(&set, &dir, "the first status of every service", |_| true);
    let second = wait_status(&set, &dir, "a later status of every service", |v| {
        ["plant", "obstacles", "planner", "controller"]
            .iter()
            .all(|s| v["services"][s]["seq"].as_u64() > first["services"][s]["seq"].as_u64())
    });
    for s in ["plant", "obstacles", "planner", "controller"] {
        let (a, b) = (&first["services"][s], &second["services"][s]);
        assert!(b["counters"]["ticks"].as_u64() > a["counters"]["ticks"].as_u64(), "{s}: {a}\n{b}");
        assert!(b["counters"]["published"].as_u64() > a["counters"]["published"].as_u64(), "{s}: {a}\n{b}");
        assert_eq!(a["pid"], b["pid"], "{s} was not restarted");
        assert!(b["rss_kib"].as_u64().unwrap() > 0, "{s}: {b}");
    }
    for (s, series) in
        [("controller", "lateness"), ("controller", "hop_state"), ("plant", "hop_torque"), ("planner", "solve")]
    {
        let run = &second["services"][s]["series"][series]["run"];
        assert!(run["count"].as_u64().unwrap() > 0, "{s} {series}: {second:#}");
        assert!(run["p50_us"].as_f64().unwrap() <= run["max_us"].as_f64().unwrap(), "{s} {series}: {run}");
    }
    assert_eq!(second["up_pid"].as_u64(), Some(child.id() as u64));

    // A second instance of the same name: exit 1, naming the holder.
    let again = horizon().args(["up", "--set", &set]).output().unwrap();
    let err = String::from_utf8_lossy(&again.stderr);
    assert_eq!(again.status.code(), Some(1), "{err}");
    assert!(err.contains("already up") && err.contains(&child.id().to_string()), "{err}");

    // A killed planner is restarted and rejoins the set's epoch.
    let planner = pid_of(&second, "planner");
    signal(planner, "-KILL");
    let restarted = wait_status(&set, &dir, "the restarted planner's status", |v| {
        v["services"]["planner"]["pid"].as_u64() != Some(planner)
    });
    assert_eq!(restarted["services"]["planner"]["incarnation"], 2, "{restarted:#}");
    let epoch = &restarted["services"]["controller"]["epoch_ns"];
    assert!(epoch.as_u64().is_some(), "{restarted:#}");
    assert_eq!(&restarted["services"]["planner"]["epoch_ns"], epoch, "{restarted:#}");

    // SIGTERM: everything stops, exit 0, nothing left behind.
    let pids: Vec<u64> =
        ["plant", "obstacles", "planner", "controller"].iter().map(|s| pid_of(&restarted, s)).collect();
    signal(child.id() as u64, "-TERM");
    let code = wait_exit(&mut child);
    let log = std::fs::read_to_string(dir.join("up.stderr")).unwrap_or_default();
    assert_eq!(code.code(), Some(0), "{log}");
    assert!(log.contains("planner restarted") && log.contains("planner 1"), "{log}");
    for p in pids {
        assert!(!alive(p), "service pid {p} still alive");
    }
    assert_nothing_left(&set);
    assert_eq!(status(&set).0, Some(1), "the set is down");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn after_kill_9_of_up_and_its_services_the_next_up_cleans_up_and_runs() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let set = unique_set("up9");
    let dir = std::env::temp_dir().join(format!("horizon-test-{set}"));
    let mut child = up(&set, &dir);
    let v = wait_status(&set, &dir, "the first status of every service", |_| true);
    let pids: Vec<u64> = ["plant", "obstacles", "planner", "controller"].iter().map(|s| pid_of(&v, s)).collect();
    signal(child.id() as u64, "-KILL");
    for p in &pids {
        signal(*p, "-KILL");
    }
    wait_exit(&mut child);
    let until = Instant::now() + GUARD;
    while pids.iter().any(|p| alive(*p)) {
        assert!(Instant::now() < until, "killed services still alive");
        std::thread::sleep(Duration::from_millis(50));
    }
    let names = horizon_messages::ServiceNames::new(&set).unwrap();
    assert!(!horizon_messages::leftover_nodes(&names).is_empty(), "kill -9 leaves the dead nodes behind");
    assert_eq!(status(&set).0, Some(1), "the lock died with horizon up");

    // The next one starts, reports and removes the stale resources, and runs.
    let mut child = up(&set, &dir);
    let v = wait_status(&set, &dir, "the new set's status", |_| true);
    for (s, old) in ["plant", "obstacles", "planner", "controller"].iter().zip(&pids) {
        assert_ne!(pid_of(&v, s), *old, "{s}");
    }
    let log = std::fs::read_to_string(dir.join("up.stderr")).unwrap_or_default();
    assert!(log.contains("stale resources"), "{log}");
    signal(child.id() as u64, "-TERM");
    let code = wait_exit(&mut child);
    let log = std::fs::read_to_string(dir.join("up.stderr")).unwrap_or_default();
    assert_eq!(code.code(), Some(0), "{log}");
    assert_nothing_left(&set);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_lost_controller_is_a_protective_stop_of_the_set_with_exit_1_and_nothing_left() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let set = unique_set("upps");
    let dir = std::env::temp_dir().join(format!("horizon-test-{set}"));
    let mut child = up(&set, &dir);
    let v = wait_status(&set, &dir, "the first status of every service", |_| true);
    signal(pid_of(&v, "controller"), "-KILL");
    let code = wait_exit(&mut child);
    let log = std::fs::read_to_string(dir.join("up.stderr")).unwrap_or_default();
    assert_eq!(code.code(), Some(1), "{log}");
    assert!(log.contains("protective stop: horizon-controller lost"), "{log}");
    assert_nothing_left(&set);
    assert_eq!(status(&set).0, Some(1), "the set is down");
    let _ = std::fs::remove_dir_all(&dir);
}
