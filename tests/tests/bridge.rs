//! The default experiment with the planner in another iceoryx2 domain
//! (issue 18, on one machine): plant, obstacle source and controller in
//! domain A, the planner in domain B, two `horizon-bridge` processes joined
//! only by zenoh on 127.0.0.1. Each process picks its domain by
//! `HORIZON_IOX2_CONFIG`. `horizon run` does not place services on hosts
//! yet, so the test starts the six processes itself with the command lines
//! of `horizon run` (crates/cli/src/graph.rs `Launch`, no pinning or
//! priorities).
//!
//! Judged by what cannot flake: mid-run each domain holds exactly its half
//! (and the default domain none of it); at the end 0 collisions, the arm at
//! the goal and at rest, horizons planned in B executed in A, every bridge
//! counter consistent with its peer's, nothing rejected, and no process,
//! node or service of the run left in either domain.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use horizon_messages::domain::{config_text, load};
use horizon_messages::iceoryx2::config::Config;
use horizon_messages::{self as msg, monotonic_ns, ServiceNames};

const DURATION_S: f64 = 6.0;

fn bin(name: &str) -> PathBuf {
    let b = common::target_dir().join(name);
    assert!(b.is_file(), "{} not built (nice -n 19 cargo build --workspace first)", b.display());
    b
}

fn spawn(name: &str, domain: &Path, args: &[String]) -> Child {
    Command::new(bin(name))
        .current_dir(common::repo())
        .env(msg::domain::CONFIG_ENV, domain)
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Waits for `child` at most until `deadline_ns` (then kills it); its last stdout line as JSON.
fn finish(name: &str, mut child: Child, deadline_ns: u64) -> serde_json::Value {
    while monotonic_ns() < deadline_ns {
        if let Ok(Some(_)) = child.try_wait() {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let timed_out = matches!(child.try_wait(), Ok(None));
    if timed_out {
        let _ = child.kill();
    }
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!timed_out, "{name} did not end by itself\nstderr: {stderr}");
    assert!(out.status.success(), "{name}: {:?}\nstderr: {stderr}", out.status);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = stdout.lines().rfind(|l| l.trim_start().starts_with('{')).unwrap_or_default();
    serde_json::from_str(line).unwrap_or_else(|e| panic!("{name}: {e}: {stdout}\nstderr: {stderr}"))
}

fn node_names(config: &Config, names: &ServiceNames) -> Vec<String> {
    let mut n: Vec<String> = msg::leftover_nodes_in(config, names).into_iter().map(|(n, _)| n).collect();
    n.sort();
    n
}

fn topic<'a>(bridge: &'a serde_json::Value, t: &str) -> &'a serde_json::Value {
    bridge["topics"].as_array().unwrap().iter().find(|x| x["topic"] == t).unwrap_or_else(|| panic!("no {t}: {bridge}"))
}

fn count(v: &serde_json::Value, key: &str) -> u64 {
    v[key].as_u64().unwrap_or_else(|| panic!("no {key}: {v}"))
}

#[test]
fn the_default_experiment_with_the_planner_across_the_bridge() {
    let root = std::env::temp_dir().join(format!("hz-bridge-set-{}-{}", std::process::id(), monotonic_ns()));
    let mut domains = Vec::new();
    for tag in ["A", "B"] {
        let dir = root.join(tag);
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("iceoryx2.toml");
        std::fs::write(&file, config_text(&format!("hz{tag}_"), &dir.join("iox2"))).unwrap();
        let config = load(&file).unwrap();
        domains.push((file, config));
    }
    let (a, b) = (&domains[0], &domains[1]);
    let run = ServiceNames::unique_run_id("bridge-set");
    let names = ServiceNames::new(&run).unwrap();
    let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let experiment = common::repo().join("data/experiments/default.toml");
    // Run time 0 late enough for the bridges to connect and every process to start on a loaded machine.
    let epoch_ns = monotonic_ns() + 2_000_000_000;
    let common_args = |duration: f64| -> Vec<String> {
        vec![
            "--experiment".into(),
            experiment.display().to_string(),
            "--run-id".into(),
            run.clone(),
            "--epoch-ns".into(),
            epoch_ns.to_string(),
            "--duration".into(),
            duration.to_string(),
        ]
    };
    // The bridges outlive the set by half a second, so that the last
    // horizons and states still cross.
    let bridge_args = |side: &str, link: &str| {
        let mut v = common_args(DURATION_S + 0.5);
        v.extend([String::from("--side"), side.into(), link.into(), endpoint.clone()]);
        v
    };
    let bridge_a = spawn("horizon-bridge", &a.0, &bridge_args("robot", "--listen"));
    let bridge_b = spawn("horizon-bridge", &b.0, &bridge_args("planner", "--connect"));
    let plant = spawn("horizon-plant", &a.0, &common_args(DURATION_S));
    let obstacles = spawn("horizon-obstacles", &a.0, &common_args(DURATION_S));
    let planner = spawn("horizon-planner", &b.0, &common_args(DURATION_S));
    let controller = spawn("horizon-controller", &a.0, &common_args(DURATION_S));

    // Mid-run: each domain holds its half only, the default domain none.
    let mid = epoch_ns + 2_000_000_000;
    while monotonic_ns() < mid {
        std::thread::sleep(Duration::from_millis(50));
    }
    let in_a = node_names(&a.1, &names);
    let in_b = node_names(&b.1, &names);
    // iceoryx2's own default domain (this test process sets no HORIZON_IOX2_CONFIG).
    msg::iceoryx2::prelude::set_log_level_from_env_or(msg::iceoryx2::prelude::LogLevel::Error);
    let in_default = node_names(Config::global_config(), &names);
    let has = |v: &[String], s: &str| v.iter().any(|n| n.starts_with(&format!("{s}@")));
    for s in ["plant", "obstacles", "controller", "bridge"] {
        assert!(has(&in_a, s), "{s} not in domain A: {in_a:?}");
    }
    assert!(!has(&in_a, "planner"), "the planner in domain A: {in_a:?}");
    assert!(has(&in_b, "planner") && has(&in_b, "bridge"), "domain B: {in_b:?}");
    for s in ["plant", "obstacles", "controller"] {
        assert!(!has(&in_b, s), "{s} in domain B: {in_b:?}");
    }
    assert!(in_default.is_empty(), "nodes of the run in the default domain: {in_default:?}");

    let end = epoch_ns + ((DURATION_S + 20.0) * 1e9) as u64;
    let plant = finish("plant", plant, end);
    let obstacles = finish("obstacles", obstacles, end);
    let planner = finish("planner", planner, end);
    let controller = finish("controller", controller, end);
    let robot = finish("bridge (robot)", bridge_a, end);
    let far = finish("bridge (planner)", bridge_b, end);

    // The experiment: safe, at the goal and at rest.
    let s = horizon_scenario::experiment::load(experiment.to_str().unwrap()).unwrap();
    let n = s.arm.n();
    assert_eq!(plant["collisions"], 0, "{plant}");
    let q: Vec<f64> = plant["final_q"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    let qd: Vec<f64> = plant["final_qd"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    let goal = s.task.goal.q.expect("the default experiment has a goal");
    let rest = vec![0.0; n];
    assert!(
        horizon_scenario::reach::at_goal(&q[..n], &qd[..n], &goal.as_slice()[..n], &rest),
        "not at the goal at the end: q {q:?} qd {qd:?}\nplant {plant}\ncontroller {controller}"
    );
    assert!(count(&obstacles, "published") > 0);
    assert!(count(&planner, "published") > 0, "{planner}");
    assert!(count(&controller["horizons"], "accepted") > 0, "no horizon from domain B executed: {controller}");

    // The bridges: each topic carried, counts consistent across the link, nothing refused.
    for (bridge, side) in [(&robot, "robot"), (&far, "planner")] {
        assert_eq!(bridge["side"], side);
        for t in bridge["topics"].as_array().unwrap() {
            assert_eq!(count(t, "rejected_size") + count(t, "rejected_unpublished") + count(t, "failures"), 0, "{t}");
        }
    }
    for (t, from, to) in
        [("arm/state", &robot, &far), ("world/obstacles", &robot, &far), ("plan/horizon", &far, &robot)]
    {
        let (out, inn) = (topic(from, t), topic(to, t));
        assert_eq!((out["direction"].as_str(), inn["direction"].as_str()), (Some("out"), Some("in")));
        let (sent, got) = (count(out, "forwarded"), count(inn, "received"));
        assert!(got > 0, "{t} did not cross: sent {sent}, received {got}");
        assert!(got <= sent, "{t}: received {got} > sent {sent}");
        assert_eq!(count(inn, "forwarded"), got, "{t}: {inn}");
        assert!(count(inn, "last_seq") <= count(out, "last_seq"), "{t}: out {out} in {inn}");
    }
    // State at 1 kHz for the run: most of it crosses (the bridges start before and end after the set).
    let states = count(topic(&far, "arm/state"), "received");
    assert!(states as f64 >= 0.5 * DURATION_S * 1000.0 * 0.5, "only {states} states crossed");

    eprintln!(
        "bridge set: {states} states and {} horizons crossed, {} horizons accepted by the controller, min clearance {}, final q {q:?}",
        count(topic(&robot, "plan/horizon"), "received"),
        count(&controller["horizons"], "accepted"),
        plant["min_clearance"],
    );

    // Nothing left: no process of the run, nothing of it in either domain.
    assert!(common::processes_with(&run).is_empty(), "{:?}", common::processes_with(&run));
    for (tag, (_, c)) in ["A", "B"].iter().zip(&domains) {
        assert!(msg::leftover_nodes_in(c, &names).is_empty(), "domain {tag}: {:?}", msg::leftover_nodes_in(c, &names));
        assert!(
            msg::leftover_services_in(c, &names).is_empty(),
            "domain {tag}: {:?}",
            msg::leftover_services_in(c, &names)
        );
    }
    let _ = std::fs::remove_dir_all(root);
}

/// `horizon run` and `horizon up` refuse a bad domain file before anything
/// starts: exit 2, the variable, the file and the key named.
#[test]
fn a_bad_domain_file_is_refused_before_the_set_starts() {
    let dir = std::env::temp_dir().join(format!("hz-bridge-bad-{}-{}", std::process::id(), monotonic_ns()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("domain.toml");
    std::fs::write(&file, "[global]\nroot-path = 5\n").unwrap();
    for cmd in [&["run", "data/experiments/default.toml", "--json"][..], &["up", "--set", "bridge-bad-domain"][..]] {
        let out = common::horizon().env(msg::domain::CONFIG_ENV, &file).args(cmd).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{cmd:?}: {:?}\n{err}", out.status);
        for needle in ["HORIZON_IOX2_CONFIG", "domain.toml", "global.root-path"] {
            assert!(err.contains(needle), "{cmd:?}: stderr does not name {needle}: {err}");
        }
    }
    assert!(common::processes_with("bridge-bad-domain").is_empty());
    let _ = std::fs::remove_dir_all(dir);
}
