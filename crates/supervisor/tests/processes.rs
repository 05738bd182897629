//! The supervisor against real processes (`/bin/sh` scripts): restarts,
//! budgets, critical failures and stopping. Judged by what cannot flake:
//! event order, counts, lower bounds on delays, no process left.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use horizon_supervisor::{Event, Policy, Restart, ServiceSpec, ServiceState, Supervisor};

fn scratch(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("horizon-supervisor-{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn sh(dir: &std::path::Path, name: &str, script: &str, policy: Policy) -> ServiceSpec {
    ServiceSpec::new(name, "/bin/sh", dir.join(format!("{name}.out")), dir.join(format!("{name}.err")))
        .args(["-c", script])
        .policy(policy)
}

fn fast(mut p: Policy, restart: Restart, max_restarts: u32) -> Policy {
    p.restart = restart;
    p.backoff.initial = Duration::from_millis(1);
    p.budget.restarts = max_restarts;
    p
}

/// Polls until `done` says so (or 30 s: a hang fails the test, it does not hang it).
fn poll_until(
    sup: &mut Supervisor,
    events: &mut Vec<(Instant, Event)>,
    done: impl Fn(&Supervisor, &[(Instant, Event)]) -> bool,
) {
    let until = Instant::now() + Duration::from_secs(30);
    while !done(sup, events) {
        assert!(Instant::now() < until, "timed out; events so far: {events:#?}");
        let now = Instant::now();
        events.extend(sup.poll(now).into_iter().map(|e| (now, e)));
        std::thread::sleep(Duration::from_millis(2));
    }
}

fn alive(pid: u32) -> bool {
    // SAFETY: signal 0 only checks that the process exists.
    unsafe { libc::kill(pid as i32, 0) == 0 }
}

#[test]
fn a_failing_service_restarts_until_its_budget_is_spent() {
    let dir = scratch("budget");
    let spec = sh(
        &dir,
        "planner",
        "echo start $HORIZON_INCARNATION; exit 3",
        fast(Policy::default_for("planner"), Restart::OnFailure, 2),
    );
    let mut sup = Supervisor::start(vec![spec]).unwrap();
    let mut ev = Vec::new();
    poll_until(&mut sup, &mut ev, |s, _| matches!(s.state("planner"), Some(ServiceState::Down { .. })));
    let kinds: Vec<&str> = ev
        .iter()
        .map(|(_, e)| match e {
            Event::Exited { .. } => "exited",
            Event::RestartScheduled { .. } => "scheduled",
            Event::Restarted { .. } => "restarted",
            Event::GaveUp { .. } => "gave up",
            _ => "other",
        })
        .collect();
    assert_eq!(kinds, ["exited", "scheduled", "restarted", "exited", "scheduled", "restarted", "exited", "gave up"]);
    assert_eq!(sup.restarts(), [("planner", 2)]);
    let out = std::fs::read_to_string(dir.join("planner.out")).unwrap();
    assert_eq!(out, "start 1\nstart 2\nstart 3\n", "every start appends; each knows its incarnation");
    if let (_, Event::GaveUp { reason, .. }) = ev.last().unwrap() {
        assert!(reason.contains("exit status 3") && reason.contains("max_restarts = 2"), "{reason}");
    }
}

#[test]
fn a_clean_exit_is_not_a_failure_unless_the_policy_says_always() {
    let dir = scratch("clean");
    let on_failure = sh(&dir, "obstacles", "exit 0", fast(Policy::default_for("obstacles"), Restart::OnFailure, 5));
    let always = sh(&dir, "planner", "echo x; exit 0", fast(Policy::default_for("planner"), Restart::Always, 1));
    let mut sup = Supervisor::start(vec![on_failure, always]).unwrap();
    let mut ev = Vec::new();
    poll_until(&mut sup, &mut ev, |s, _| s.all_down());
    assert!(matches!(sup.state("obstacles"), Some(ServiceState::Down { status: Some(s) }) if s.success()));
    assert_eq!(sup.restarts(), [("obstacles", 0), ("planner", 1)]);
    assert!(ev.iter().all(|(_, e)| !matches!(e, Event::CriticalFailure { .. })), "{ev:#?}");
    // Budget spent on a clean exit of an `always` service: given up, not critical.
    assert!(matches!(ev.last(), Some((_, Event::GaveUp { service, .. })) if service == "planner"), "{ev:#?}");
}

#[test]
fn a_critical_service_that_dies_is_a_protective_stop() {
    let dir = scratch("critical");
    let controller = sh(&dir, "controller", "kill -9 $$", Policy::default_for("controller"));
    let planner = sh(&dir, "planner", "exec sleep 30", Policy::default_for("planner"));
    let mut sup = Supervisor::start(vec![controller, planner]).unwrap();
    let planner_pid = sup.pid("planner").unwrap();
    let mut ev = Vec::new();
    poll_until(&mut sup, &mut ev, |_, ev| ev.iter().any(|(_, e)| matches!(e, Event::CriticalFailure { .. })));
    let (_, critical) = ev.iter().find(|(_, e)| matches!(e, Event::CriticalFailure { .. })).unwrap();
    assert_eq!(critical.service(), "controller");
    assert!(
        critical.to_string().contains("signal 9 (SIGKILL)") && critical.to_string().contains("protective stop"),
        "{critical}"
    );
    assert_eq!(sup.restarts(), [("controller", 0), ("planner", 0)], "a critical service is not restarted");
    sup.stop_all(Duration::from_secs(5));
    assert!(!alive(planner_pid), "stop_all leaves no process");
    assert!(matches!(sup.state("planner"), Some(ServiceState::Stopped { .. })));
}

#[test]
fn backoff_delays_the_restart_by_at_least_its_delay() {
    let dir = scratch("backoff");
    let mut p = fast(Policy::default_for("planner"), Restart::OnFailure, 1);
    p.backoff.initial = Duration::from_millis(300);
    let mut sup = Supervisor::start(vec![sh(&dir, "planner", "exit 1", p)]).unwrap();
    let mut ev = Vec::new();
    poll_until(&mut sup, &mut ev, |_, ev| ev.iter().any(|(_, e)| matches!(e, Event::Restarted { .. })));
    let scheduled = ev.iter().find(|(_, e)| matches!(e, Event::RestartScheduled { .. })).unwrap().0;
    let restarted = ev.iter().find(|(_, e)| matches!(e, Event::Restarted { .. })).unwrap().0;
    assert!(restarted.duration_since(scheduled) >= Duration::from_millis(300), "{ev:#?}");
}

#[test]
fn stop_all_ends_every_process_and_restarts_nothing() {
    let dir = scratch("stop");
    // One that ignores SIGTERM (ignored signals survive exec): it needs the SIGKILL.
    let stubborn = sh(&dir, "plant", "trap '' TERM; exec sleep 30", Policy::default_for("plant"));
    let polite = sh(&dir, "planner", "exec sleep 30", fast(Policy::default_for("planner"), Restart::Always, 5));
    let mut sup = Supervisor::start(vec![stubborn, polite]).unwrap();
    let pids = [sup.pid("plant").unwrap(), sup.pid("planner").unwrap()];
    std::thread::sleep(Duration::from_millis(100));
    let t = Instant::now();
    sup.stop_all(Duration::from_millis(500));
    assert!(t.elapsed() >= Duration::from_millis(500), "the stubborn one got the whole grace period");
    assert!(pids.iter().all(|&p| !alive(p)), "no process left");
    assert!(sup.poll(Instant::now()).is_empty(), "no restart after stop_all");
    assert_eq!(sup.restarts(), [("plant", 0), ("planner", 0)]);
    assert!(sup.all_down());
}

#[test]
fn a_service_that_cannot_start_is_named_and_nothing_is_left_running() {
    let dir = scratch("start");
    let first = sh(&dir, "plant", "echo $$; exec sleep 30", Policy::default_for("plant"));
    let missing = ServiceSpec::new("planner", dir.join("no-such-binary"), dir.join("p.out"), dir.join("p.err"));
    let err = match Supervisor::start(vec![first, missing]) {
        Err(e) => e,
        Ok(_) => panic!("started a missing binary"),
    };
    assert_eq!(err.service, "planner");
    assert!(err.to_string().contains("cannot start planner") && err.to_string().contains("no-such-binary"), "{err}");
    // The plant was started and stopped again: its pid (if it got as far as
    // printing it before the SIGTERM) names no live process.
    let out = std::fs::read_to_string(dir.join("plant.out")).unwrap();
    if let Ok(pid) = out.trim().parse::<u32>() {
        assert!(!alive(pid), "the plant (pid {pid}) was left running");
    }
}
