//! Goals from outside with real processes: `horizon run --set NAME` in the
//! background, `horizon goal --set NAME` sending it goals. Judged by
//! outcome (reached, refused with the right state and exit status, the arm
//! holding where it was, consistent counts, no collision, nothing left
//! behind), never by how long anything took; the timeouts are generous for
//! a loaded 2-core machine.

mod common;

use std::process::{Child, Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use common::{horizon, processes_with};
use horizon_messages::{self as msg, goal_state, GoalStatus, JointState, Qos, ServiceNames};
use horizon_scenario::reach::HOLD_TOLERANCE;
use serde_json::Value;

static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// The run's length: enough for start-up and two motions of about 2.5 s
/// each many times over.
const RUN_S: &str = "45";
/// When the restart test kills the planner (run time, s).
const KILL_S: f64 = 22.0;

/// A `horizon run` in the background, interrupted (SIGINT: it stops its set
/// and cleans up) if the test fails before it ends.
struct Background(Option<Child>);

impl Drop for Background {
    fn drop(&mut self) {
        if let Some(mut c) = self.0.take() {
            let _ = Command::new("kill").args(["-INT", &c.id().to_string()]).status();
            let _ = c.wait();
        }
    }
}

/// `horizon goal ARGS...`: (exit code, the JSON line if any, stderr).
fn goal(args: &[&str]) -> (Option<i32>, Option<Value>, String) {
    let out = horizon().arg("goal").args(args).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let json = stdout.lines().find(|l| !l.trim().is_empty()).and_then(|l| serde_json::from_str(l).ok());
    (out.status.code(), json, String::from_utf8_lossy(&out.stderr).into_owned())
}

/// The arm's joint angles, read from the set's arm/state, for `wall` or
/// (when given) until its run time passes `until_t`: (run time, q) pairs.
fn watch_arm(names: &ServiceNames, wall: Duration, until_t: Option<f64>) -> Vec<(f64, [f64; 2])> {
    let node = msg::node("goals-test", names).unwrap();
    let svc = msg::open_service::<JointState>(&node, names, Qos::LATEST_VALUE).unwrap();
    let sub = msg::subscriber(&svc, Qos::LATEST_VALUE).unwrap();
    let mut seen = Vec::new();
    let until = Instant::now() + wall;
    while Instant::now() < until {
        if let (Some(s), _) = msg::drain_latest(&sub) {
            seen.push((s.t, [s.q[0], s.q[1]]));
            if until_t.is_some_and(|t| s.t >= t) {
                break;
            }
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    seen
}

/// `horizon run data/experiments/default.toml --set SET --no-early-stop
/// --duration RUN_S --json EXTRA...` in the background; its stderr goes to a file.
fn start_run(set: &str, extra: &[&str]) -> (Background, std::path::PathBuf) {
    let log = std::env::temp_dir().join(format!("{set}.stderr.log"));
    let run = horizon()
        .args(["run", "data/experiments/default.toml", "--set", set, "--no-early-stop", "--duration", RUN_S, "--json"])
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(std::fs::File::create(&log).unwrap())
        .spawn()
        .unwrap();
    (Background(Some(run)), log)
}

/// Sends `q` once the set runs: once its planner has accepted the file's
/// goal (goal 1), so that the goal sent is the newer of the two whatever
/// order the planner would otherwise get them in at its start. (exit code,
/// JSON, stderr).
fn send_when_running(names: &ServiceNames, q: &[&str]) -> (Option<i32>, Value, String) {
    let until = Instant::now() + Duration::from_secs(60);
    // The run opens plan/goal_status at its start; never create it here.
    while !msg::leftover_services(names).contains(&names.plan_goal_status()) {
        assert!(Instant::now() < until, "the set did not start within 60 s");
        std::thread::sleep(Duration::from_millis(100));
    }
    {
        let node = msg::node("goals-test", names).unwrap();
        let svc = msg::open_service::<GoalStatus>(&node, names, Qos::GOAL_STATUS).unwrap();
        let sub = msg::subscriber(&svc, Qos::GOAL_STATUS).unwrap();
        'accepted: loop {
            while let Ok(Some(s)) = sub.receive() {
                if s.goal_id == 1 && s.state == goal_state::ACCEPTED {
                    break 'accepted;
                }
            }
            assert!(Instant::now() < until, "the planner did not accept the file's goal within 60 s");
            std::thread::sleep(Duration::from_millis(20));
        }
    }
    let (code, json, err) = goal(&[&["--set", names.run_id(), "--json", "--timeout", "30"], q].concat());
    let json = json.unwrap_or_else(|| panic!("horizon goal printed no JSON (exit {code:?}): {err}"));
    (code, json, err)
}

/// Waits for the background run to end by itself; its report, checked to
/// exit 0, with no collision and nothing left behind.
fn finish(mut bg: Background, log: &std::path::Path, names: &ServiceNames) -> Value {
    let out = bg.0.take().unwrap().wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = std::fs::read_to_string(log).unwrap_or_default();
    let _ = std::fs::remove_file(log);
    let line = stdout.lines().find(|l| !l.trim().is_empty()).unwrap_or_else(|| panic!("no report; stderr: {stderr}"));
    let r: Value = serde_json::from_str(line).unwrap();
    assert_eq!(out.status.code(), Some(0), "{r:#}\n{stderr}");
    assert_eq!(r["collisions"], 0, "{r:#}");
    assert_eq!(r["leftover_iceoryx2"], serde_json::json!([]), "{r:#}");
    assert!(msg::leftover_services(names).is_empty());
    assert!(msg::leftover_nodes(names).is_empty());
    assert!(processes_with(names.run_id()).is_empty(), "processes left: {:?}", processes_with(names.run_id()));
    r
}

fn off_goal(q: &[f64; 2], goal: [f64; 2]) -> f64 {
    (q[0] - goal[0]).abs().max((q[1] - goal[1]).abs())
}

#[test]
fn goals_from_outside_are_reached_refused_and_counted() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let set = ServiceNames::unique_run_id("goals");
    let names = ServiceNames::new(&set).unwrap();

    // Bad input and no set: refused before anything is sent.
    let (code, _, err) = goal(&["--set", &set, "nan", "0.4"]);
    assert_eq!(code, Some(2), "a non-finite angle is bad input: {err}");
    let (code, _, err) = goal(&["--set", &set, "0.8", "0.4"]);
    assert_eq!(code, Some(1), "no set running: {err}");
    assert!(err.contains("no set named"), "a clear message: {err}");

    let (bg, log) = start_run(&set, &[]);
    // A second goal (the file's is goal 1): it must be reached.
    let (code, reached, err) = send_when_running(&names, &["0.8", "0.4"]);
    assert_eq!(reached["outcome"], "reached", "{reached:#}\n{err}");
    assert_eq!(code, Some(0), "{reached:#}\n{err}");
    let id2 = reached["goal_id"].as_u64().unwrap();
    assert!(id2 > 1);
    assert!(reached["time_to_reach_s"].as_f64().unwrap() > 0.0, "{reached:#}");

    // The wrong joint count: bad input, nothing sent.
    let (code, json, err) = goal(&["--set", &set, "--json", "0.8", "0.4", "0.1"]);
    assert_eq!(code, Some(2), "{json:?} {err}");
    assert!(err.contains("2 joints"), "names the set's joint count: {err}");

    // Outside the joint limits (±3.1416 rad): refused by the planner.
    let (code, refused, err) = goal(&["--set", &set, "--json", "--timeout", "30", "4.0", "0.4"]);
    let refused = refused.unwrap_or_else(|| panic!("no JSON (exit {code:?}): {err}"));
    assert_eq!(refused["outcome"], "refused_invalid", "{refused:#}\n{err}");
    assert_eq!(code, Some(1), "{refused:#}");
    // … and the arm holds the goal it has, not moving toward the refused one.
    let seen = watch_arm(&names, Duration::from_secs(1), None);
    assert!(seen.len() > 10, "arm states read: {}", seen.len());
    for (t, q) in &seen {
        assert!(off_goal(q, [0.8, 0.4]) <= HOLD_TOLERANCE, "the arm left the held goal: q = {q:?} at t = {t}");
    }

    // The run ends on its own; its report counts the goals.
    let r = finish(bg, &log, &names);
    assert_eq!(r["restarts"]["planner"], 0, "a restarted planner counts afresh: {r:#}");
    let g = &r["goals"];
    let count = |k: &str| g[k].as_u64().unwrap_or_else(|| panic!("goals.{k}: {g:#}"));
    // Goal 1 (the file's), goal 2, the refused one; the wrong count was never sent.
    assert_eq!(count("received"), 3, "{g:#}");
    assert_eq!(count("accepted"), 2, "{g:#}");
    assert_eq!(count("refused"), 1, "{g:#}");
    assert_eq!(count("failed"), 0, "{g:#}");
    // Goal 1 was reached or superseded by goal 2, which was reached.
    assert_eq!(count("reached") + count("superseded"), 2, "{g:#}");
    assert!(count("reached") >= 1, "{g:#}");
    let statuses = g["statuses"].as_array().unwrap();
    let has = |id: u64, state: &str| statuses.iter().any(|s| s["goal_id"] == id && s["state"] == state);
    assert!(has(1, "accepted"), "the file's goal went over plan/goal as goal 1: {g:#}");
    assert!(has(id2, "accepted") && has(id2, "reached"), "{g:#}");
}

#[test]
fn a_restarted_planner_picks_the_newest_goal_up_again() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let set = ServiceNames::unique_run_id("goals-restart");
    let names = ServiceNames::new(&set).unwrap();
    // The planner is killed (and restarted by the supervisor) at run time
    // KILL_S, long after the goal below is reached on an idle machine; if it
    // is not reached by then, the restarted planner must still reach it.
    let (bg, log) = start_run(&set, &["--fault", &format!("kill:planner@{KILL_S}")]);
    let (code, reached, err) = send_when_running(&names, &["0.8", "0.4"]);
    assert_eq!(reached["outcome"], "reached", "{reached:#}\n{err}");
    assert_eq!(code, Some(0), "{reached:#}\n{err}");
    let id2 = reached["goal_id"].as_u64().unwrap();
    // Across the kill and the restart the arm stays at that goal: the
    // restarted planner takes it from the topic's history, not the file's
    // goal 1 (0.25 rad away).
    let seen = watch_arm(&names, Duration::from_secs(60), Some(KILL_S + 6.0));
    let after: Vec<_> = seen.iter().filter(|(t, _)| *t >= KILL_S).collect();
    assert!(after.len() > 100, "arm states read after the kill: {}", after.len());
    assert!(after.last().unwrap().0 >= KILL_S + 6.0, "the run went on past the restart");
    for (t, q) in &after {
        assert!(
            off_goal(q, [0.8, 0.4]) <= HOLD_TOLERANCE,
            "the arm left the goal after the restart: q = {q:?} at t = {t}"
        );
    }
    let r = finish(bg, &log, &names);
    assert_eq!(r["restarts"]["planner"], 1, "{r:#}");
    let g = &r["goals"];
    let statuses = g["statuses"].as_array().unwrap();
    let accepted = statuses.iter().filter(|s| s["goal_id"] == id2 && s["state"] == "accepted").count();
    assert_eq!(accepted, 2, "accepted by the planner and again by its restart: {g:#}");
    // The restarted planner's own counts: that goal only.
    assert_eq!(
        (g["received"].as_u64(), g["accepted"].as_u64(), g["refused"].as_u64()),
        (Some(1), Some(1), Some(0)),
        "{g:#}"
    );
    assert_eq!(g["failed"], 0, "{g:#}");
}
