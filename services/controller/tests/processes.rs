//! Real processes over real iceoryx2: the service binaries are spawned and
//! the test process plays the missing parts (planner, plant or controller).
//! Every check is on counters and message contents, never on timing, and
//! every wait has a generous timeout, so a loaded machine slows the tests
//! down but does not make them fail.
//!
//! The plant and obstacle binaries are looked up next to this package's
//! `horizon-controller` binary; `cargo test --workspace` (or `cargo test -p
//! horizon-plant-service -p horizon-obstacles-service -p
//! horizon-controller-service`) builds them before any test runs.

use std::io::Read;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use horizon_arm::Joints;
use horizon_control::plan;
use horizon_messages::{
    self as msg, mode, status, Header, Horizon, JointState, ObstacleSet, Qos, ServiceNames, TorqueCommand,
};
use horizon_scenario::experiment;
use horizon_world::ObstacleScript;
use serde_json::Value;

fn bin(name: &str) -> PathBuf {
    let ctl = PathBuf::from(env!("CARGO_BIN_EXE_horizon-controller"));
    let p = ctl.parent().expect("bin dir").join(name);
    assert!(
        p.exists(),
        "{} not built: run `cargo test -p horizon-plant-service -p horizon-obstacles-service -p horizon-controller-service` (or --workspace)",
        p.display()
    );
    p
}

/// A spawned service; killed (SIGKILL) and reaped if the test fails early.
struct Proc {
    name: &'static str,
    child: Option<Child>,
}

impl Proc {
    fn spawn(name: &'static str, args: &[String]) -> Proc {
        let child = Command::new(bin(name))
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("spawn {name}: {e}"));
        Proc { name, child: Some(child) }
    }
    fn pid(&self) -> i32 {
        self.child.as_ref().expect("running").id() as i32
    }
    fn signal(&self, sig: i32) {
        // SAFETY: signalling our own child by pid.
        unsafe { libc::kill(self.pid(), sig) };
    }
    /// Waits for exit (≤ timeout), returns (exit code, JSON summary line).
    fn finish(mut self, timeout: Duration) -> (i32, Value) {
        let mut child = self.child.take().expect("running");
        let t0 = Instant::now();
        let status = loop {
            if let Some(s) = child.try_wait().expect("try_wait") {
                break s;
            }
            if t0.elapsed() > timeout {
                let _ = child.kill();
                let _ = child.wait();
                panic!("{} did not exit within {timeout:?}", self.name);
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        let mut out = String::new();
        let mut err = String::new();
        child.stdout.take().expect("stdout").read_to_string(&mut out).expect("read stdout");
        child.stderr.take().expect("stderr").read_to_string(&mut err).expect("read stderr");
        let line = out.lines().rev().find(|l| l.starts_with('{')).unwrap_or_else(|| {
            panic!("{}: no JSON summary on stdout (code {:?}).\nstdout: {out}\nstderr: {err}", self.name, status.code())
        });
        let json: Value = serde_json::from_str(line).unwrap_or_else(|e| panic!("{}: bad JSON {e}: {line}", self.name));
        // The process is gone: signalling it fails with ESRCH (it was reaped).
        (status.code().unwrap_or(-1), json)
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

fn common(run: &ServiceNames, epoch: u64, duration: f64) -> Vec<String> {
    vec![
        "--run-id".into(),
        run.run_id().into(),
        "--epoch-ns".into(),
        epoch.to_string(),
        "--duration".into(),
        duration.to_string(),
        "--experiment".into(),
        "builtin:safe".into(),
    ]
}

fn args(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

fn assert_clean(run: &ServiceNames) {
    // Give the OS a moment to finish unlinking after the last process exits.
    let t0 = Instant::now();
    loop {
        let services = msg::leftover_services(run);
        let nodes = msg::leftover_nodes(run);
        if services.is_empty() && nodes.is_empty() {
            return;
        }
        if t0.elapsed() > Duration::from_secs(5) {
            panic!("iceoryx2 resources left behind: services {services:?}, nodes {nodes:?}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn joints(v: &[f64]) -> Joints {
    Joints::from_fn(|i, _| v.get(i).copied().unwrap_or(0.0))
}

fn q_of(s: &JointState) -> Joints {
    Joints::from_fn(|i, _| s.q[i])
}

const SEC: u64 = 1_000_000_000;

/// The control law allocates nothing; iceoryx2 at most once per published sample.
fn assert_no_law_allocations(j: &Value) {
    assert_eq!(j["law_allocations"], 0, "heap allocations in the control law: {j}");
    let ticks = j["counted_ticks"].as_u64().unwrap();
    assert!(j["ipc_allocations"].as_u64().unwrap() <= ticks, "more than one iceoryx2 allocation per tick: {j}");
}

/// JointState and TorqueCommand between the plant process and this one.
#[test]
fn plant_round_trip_of_state_and_torque() {
    let run = ServiceNames::new(&ServiceNames::unique_run_id("rt-plant")).unwrap();
    let epoch = msg::monotonic_ns() + SEC / 2;
    let plant = Proc::spawn("horizon-plant", &common(&run, epoch, 1.5));
    {
        let node = msg::node("test", &run).unwrap();
        let ssvc = msg::open_service::<JointState>(&node, &run, Qos::LATEST_VALUE).unwrap();
        let tsvc = msg::open_service::<TorqueCommand>(&node, &run, Qos::LATEST_VALUE).unwrap();
        let sub = msg::subscriber(&ssvc, Qos::LATEST_VALUE).unwrap();
        let publ = msg::publisher(&tsvc).unwrap();
        let (mut received, mut last_seq, mut last_t, mut echoed) = (0u64, 0u64, -1.0f64, 0u64);
        let mut last_new = Instant::now();
        let mut seq = 0u64;
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(30) {
            let (s, _) = msg::drain_latest(&sub);
            if let Some(s) = s {
                let now = msg::monotonic_ns();
                received += 1;
                last_new = Instant::now();
                assert_eq!(s.n, 2);
                assert!(s.header.seq > last_seq, "sequence numbers increase");
                assert!(s.t >= last_t, "run time increases");
                assert!(s.header.publish_ns <= now && s.header.origin_ns == s.header.publish_ns);
                assert!(s.q[..2].iter().chain(&s.qd[..2]).all(|x| x.is_finite()));
                if s.applied_torque_seq != 0 {
                    // A command of ours was applied, saturated: (1.0, 10 → 6).
                    assert_eq!(&s.tau[..2], &[1.0, 6.0]);
                    echoed += 1;
                }
                last_seq = s.header.seq;
                last_t = s.t;
                seq += 1;
                let mut cmd = TorqueCommand {
                    header: Header::derived(seq, s.header.origin_ns),
                    n: 2,
                    state_seq: s.header.seq,
                    ..Default::default()
                };
                cmd.tau[0] = 1.0;
                cmd.tau[1] = 10.0; // over the 6 N m limit on purpose
                assert!(msg::publish(&publ, cmd));
            }
            if last_t >= 1.5 - 1e-9 || (received > 0 && last_new.elapsed() > Duration::from_secs(3)) {
                break;
            }
            std::thread::sleep(Duration::from_micros(300));
        }
        assert!(received >= 2, "received {received} states");
        assert!(echoed >= 1, "no torque command of ours came back applied");
    }
    let (code, j) = plant.finish(Duration::from_secs(30));
    assert_eq!(code, 0, "{j}");
    assert_eq!(j["service"], "plant");
    assert_eq!(j["exit"], "duration");
    assert!(j["torque_received"].as_u64().unwrap() >= 1, "{j}");
    assert!(j["commanded_steps"].as_u64().unwrap() >= 1, "{j}");
    assert!(j["over_limit_commands"].as_u64().unwrap() >= 1, "the plant counts commands over the limits: {j}");
    assert!(j["max_torque_ratio"].as_f64().unwrap() <= 1.0 + 1e-12, "{j}");
    assert_eq!(j["collisions"], 0, "{j}");
    assert!(j["hop_torque_us"]["count"].as_u64().unwrap() >= 1);
    assert_clean(&run);
}

/// ObstacleSet from the obstacle process equals the script at the same time.
#[test]
fn obstacle_sets_follow_the_script() {
    let run = ServiceNames::new(&ServiceNames::unique_run_id("rt-obst")).unwrap();
    let epoch = msg::monotonic_ns() + SEC / 2;
    let spec = "circle:0.5,0.0,0.1,2.0,0.02";
    let mut a = common(&run, epoch, 1.0);
    a.extend(args(&["--obstacle", spec]));
    let obst = Proc::spawn("horizon-obstacles", &a);
    let mut script = ObstacleScript::from_scenario(&experiment::load("builtin:safe").unwrap());
    script.add_spec(spec).unwrap();
    let mut received = 0u64;
    {
        let node = msg::node("test", &run).unwrap();
        let svc = msg::open_service::<ObstacleSet>(&node, &run, Qos::LATEST_VALUE).unwrap();
        let sub = msg::subscriber(&svc, Qos::LATEST_VALUE).unwrap();
        let t0 = Instant::now();
        let mut last_t = -1.0;
        let mut last_new = Instant::now();
        while t0.elapsed() < Duration::from_secs(30) && last_t < 1.0 - 0.011 {
            if received > 0 && last_new.elapsed() > Duration::from_secs(3) {
                break;
            }
            if let (Some(s), _) = msg::drain_latest(&sub) {
                received += 1;
                last_new = Instant::now();
                let expect = script.set_at(s.t, s.header);
                assert_eq!(*s, expect, "published set differs from the script at t = {}", s.t);
                assert_eq!(s.count, 3);
                last_t = s.t;
            }
            std::thread::sleep(Duration::from_millis(2));
        }
    }
    assert!(received >= 2, "received {received}");
    let (code, j) = obst.finish(Duration::from_secs(30));
    assert_eq!(code, 0);
    assert!(j["published"].as_u64().unwrap() >= received, "{j}");
    assert_eq!(j["obstacles"], 3);
    assert_clean(&run);
}

/// The controller process rejects a failed, a stale and a far-state horizon,
/// counts each, brakes/holds meanwhile, and tracks a valid one.
#[test]
fn controller_process_rejects_bad_horizons_and_brakes() {
    let run = ServiceNames::new(&ServiceNames::unique_run_id("rt-ctl")).unwrap();
    let epoch = msg::monotonic_ns() + SEC / 4;
    let mut a = common(&run, epoch, 120.0);
    a.extend(args(&["--floor-ticks", "0"]));
    let ctl = Proc::spawn("horizon-controller", &a);
    let s = experiment::load("builtin:safe").unwrap();
    let arm = s.arm.clone();
    let q = s.task.start.q;
    let mut modes_before_valid = 0u32;
    let mut tracked = false;
    {
        let node = msg::node("test", &run).unwrap();
        let ssvc = msg::open_service::<JointState>(&node, &run, Qos::LATEST_VALUE).unwrap();
        let hsvc = msg::open_service::<Horizon>(&node, &run, Qos::LATEST_VALUE).unwrap();
        let tsvc = msg::open_service::<TorqueCommand>(&node, &run, Qos::LATEST_VALUE).unwrap();
        let spub = msg::publisher(&ssvc).unwrap();
        let hpub = msg::publisher(&hsvc).unwrap();
        let tsub = msg::subscriber(&tsvc, Qos::LATEST_VALUE).unwrap();
        let mut state_seq = 0u64;
        // Horizons 1..=4: failed status, stale, far state, valid.
        let mut next = 1u64;
        let mut sent = 0u64;
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(60) && !tracked {
            state_seq += 1;
            // Measured now, in run time (a state measured long ago is stale).
            let t = msg::monotonic_ns().saturating_sub(epoch) as f64 * 1e-9;
            let mut st = JointState { header: Header::source(state_seq), n: 2, t, ..Default::default() };
            st.q[..2].copy_from_slice(&q.as_slice()[..2]);
            msg::publish(&spub, st);
            if let (Some(cmd), _) = msg::drain_latest(&tsub) {
                assert_eq!(cmd.n, 2);
                for i in 0..2 {
                    assert!(cmd.tau[i].abs() <= arm.link(i).tau.hi, "torque within limits");
                }
                if sent < 4 && cmd.state_seq > 0 {
                    modes_before_valid |= cmd.mode;
                    assert_eq!(cmd.mode & mode::TRACKING, 0, "nothing valid to track yet");
                }
                if cmd.horizon_seq == 4 && cmd.mode & mode::TRACKING != 0 {
                    tracked = true;
                }
                // Publish the next horizon once the controller has seen the last.
                if cmd.state_seq > 0 && cmd.seen_horizon_seq == sent && next <= 4 {
                    let now = msg::monotonic_ns();
                    let mut h = msg::loan_horizon(&hpub).unwrap();
                    let far = joints(&[q[0] + 0.5, q[1]]);
                    let (from, t0_ns) = match next {
                        2 => (q, now - SEC),
                        3 => (far, now),
                        _ => (q, now),
                    };
                    plan::fill_move(h.payload_mut(), &arm, next, t0_ns, 0.0, &from, &from, 1.0, 10.0, 16);
                    if next == 1 {
                        h.payload_mut().status = status::INFEASIBLE;
                    }
                    if next != 2 {
                        h.payload_mut().valid_until_ns = now + 30 * SEC;
                    }
                    h.send().unwrap();
                    sent = next;
                    next += 1;
                }
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }
    ctl.signal(libc::SIGTERM);
    let (code, j) = ctl.finish(Duration::from_secs(30));
    assert_eq!(code, 0, "{j}");
    assert_eq!(j["exit"], "signal");
    assert!(tracked, "the valid horizon was never tracked: {j}");
    assert_ne!(modes_before_valid & (mode::BRAKING | mode::HOLDING), 0, "braked or held without a plan");
    let h = &j["horizons"];
    assert_eq!(h["rejected"]["status"], 1, "{j}");
    assert_eq!(h["rejected"]["stale"], 1, "{j}");
    assert_eq!(h["rejected"]["far_state"], 1, "{j}");
    assert_eq!(h["accepted"], 1, "{j}");
    assert_no_law_allocations(&j);
    assert_clean(&run);
}

/// Plant + controller processes, this process as a hand-made planner: the arm
/// reaches the goal, never collides, never exceeds its limits. The run lasts
/// until the goal has been held (or a generous timeout), then both services
/// are stopped with SIGTERM, so a slow machine only makes it take longer.
#[test]
fn plant_and_controller_keep_the_arm_safe() {
    closed_loop_reaches_goal_safely("joint");
}

/// The same with the workspace (thesis eq. 5.3) tracking law.
#[test]
fn plant_and_controller_workspace_law() {
    closed_loop_reaches_goal_safely("workspace");
}

fn closed_loop_reaches_goal_safely(law: &str) {
    let run = ServiceNames::new(&ServiceNames::unique_run_id(&format!("rt-loop-{law}"))).unwrap();
    let epoch = msg::monotonic_ns() + SEC / 2;
    let dir = std::env::temp_dir().join(format!("horizon-loop-{}", run.run_id()));
    let mut pa = common(&run, epoch, 600.0);
    pa.extend(args(&["--out", dir.to_str().unwrap()]));
    let plant = Proc::spawn("horizon-plant", &pa);
    let mut ca = common(&run, epoch, 600.0);
    ca.extend(args(&["--floor-ticks", "200", "--law", law]));
    let ctl = Proc::spawn("horizon-controller", &ca);
    let s = experiment::load("builtin:safe").unwrap();
    let arm = s.arm.clone();
    let goal = s.task.goal.q.unwrap();
    let mut published = 0u64;
    let mut held = 0u64;
    {
        let node = msg::node("planner", &run).unwrap();
        let ssvc = msg::open_service::<JointState>(&node, &run, Qos::LATEST_VALUE).unwrap();
        let hsvc = msg::open_service::<Horizon>(&node, &run, Qos::LATEST_VALUE).unwrap();
        let tsvc = msg::open_service::<TorqueCommand>(&node, &run, Qos::LATEST_VALUE).unwrap();
        let ssub = msg::subscriber(&ssvc, Qos::LATEST_VALUE).unwrap();
        let tsub = msg::subscriber(&tsvc, Qos::LATEST_VALUE).unwrap();
        let hpub = msg::publisher(&hsvc).unwrap();
        // The current move: (start time, from), rest to rest. Re-planned from
        // the measured state whenever the controller has braked to a hold
        // (its plan was rejected or expired, e.g. after a load spike).
        let mut mv: Option<(u64, Joints)> = None;
        let mut last_pub = 0u64;
        let mut last_replan = 0u64;
        let mut state: Option<JointState> = None;
        let mut last_mode = 0u32;
        let mut last_seq = 0u64;
        let t0 = Instant::now();
        while held < 300 && t0.elapsed() < Duration::from_secs(120) {
            if let (Some(s), _) = msg::drain_latest(&ssub) {
                if s.header.seq != last_seq {
                    last_seq = s.header.seq;
                    let at_goal = (0..2).all(|i| (s.q[i] - goal[i]).abs() < 0.01 && s.qd[i].abs() < 0.05);
                    held = if at_goal && s.t > 0.0 { held + 1 } else { 0 };
                }
                state = Some(*s);
            }
            if let (Some(c), _) = msg::drain_latest(&tsub) {
                last_mode = c.mode;
            }
            let now = msg::monotonic_ns();
            if let Some(st) = &state {
                if mv.is_none() || (last_mode & mode::HOLDING != 0 && now > last_replan + 300_000_000) {
                    mv = Some((now.max(epoch), q_of(st)));
                    last_replan = now;
                }
                if now > last_pub + 50_000_000 {
                    let (start, from) = mv.unwrap();
                    let offset = now.saturating_sub(start) as f64 * 1e-9;
                    let mut h = msg::loan_horizon(&hpub).unwrap();
                    published += 1;
                    plan::fill_move(h.payload_mut(), &arm, published, start, offset, &from, &goal, 1.5, 0.6, 16);
                    h.payload_mut().state_seq = st.header.seq;
                    h.payload_mut().header.origin_ns = st.header.origin_ns;
                    h.send().unwrap();
                    last_pub = now;
                }
            }
            std::thread::sleep(Duration::from_millis(2));
        }
    }
    plant.signal(libc::SIGTERM);
    ctl.signal(libc::SIGTERM);
    let (pcode, p) = plant.finish(Duration::from_secs(30));
    let (ccode, c) = ctl.finish(Duration::from_secs(30));
    assert_eq!((pcode, ccode), (0, 0), "{p}\n{c}");
    assert!(held >= 300, "the goal was never reached and held:\n{p}\n{c}");
    assert_eq!(p["collisions"], 0, "{p}");
    assert_eq!(p["over_limit_commands"], 0, "controller output within limits: {p}");
    assert!(p["max_torque_ratio"].as_f64().unwrap() <= 1.0 + 1e-12, "{p}");
    assert_eq!(p["limit_violations"], 0, "{p}");
    assert_eq!(p["diverged"], false);
    assert!(p["min_clearance"].as_f64().unwrap() > 0.0, "{p}");
    let fq: Vec<f64> = serde_json::from_value(p["final_q"].clone()).unwrap();
    for i in 0..2 {
        assert!((fq[i] - goal[i]).abs() < 0.05, "final q {fq:?}, goal {:?}", &goal.as_slice()[..2]);
    }
    assert!(c["horizons"]["accepted"].as_u64().unwrap() >= 1, "{c}");
    assert!(c["modes"]["tracking"].as_u64().unwrap() >= 1, "{c}");
    assert_eq!(c["law"], law);
    assert_no_law_allocations(&c);
    assert!(c["floor"]["ticks"].as_u64().unwrap() >= 1);
    let csv = std::fs::read_to_string(dir.join("trajectory.csv")).expect("trajectory.csv");
    assert!(csv.starts_with("t,q1,q2,qd1,qd2,tau1,tau2,clearance\n"));
    assert!(csv.lines().count() > 100);
    assert!(dir.join("plant.hlog").exists() && dir.join("plant.json").exists());
    let _ = std::fs::remove_dir_all(&dir);
    assert!(published >= 1);
    assert_clean(&run);
}

/// SIGTERM and SIGINT stop every service cleanly: exit 0, a summary that
/// says so, no processes and no iceoryx2 resources of the run left.
#[test]
fn signals_stop_all_services_cleanly() {
    let run = ServiceNames::new(&ServiceNames::unique_run_id("rt-sig")).unwrap();
    let epoch = msg::monotonic_ns() + SEC / 4;
    let mut ca = common(&run, epoch, 600.0);
    ca.extend(args(&["--floor-ticks", "0"]));
    let procs = [
        Proc::spawn("horizon-plant", &common(&run, epoch, 600.0)),
        Proc::spawn("horizon-obstacles", &common(&run, epoch, 600.0)),
        Proc::spawn("horizon-controller", &ca),
    ];
    // Wait until the loop runs: a torque command computed from a plant state.
    {
        let node = msg::node("test", &run).unwrap();
        let tsvc = msg::open_service::<TorqueCommand>(&node, &run, Qos::LATEST_VALUE).unwrap();
        let tsub = msg::subscriber(&tsvc, Qos::LATEST_VALUE).unwrap();
        let t0 = Instant::now();
        loop {
            if let (Some(c), _) = msg::drain_latest(&tsub) {
                if c.state_seq > 0 {
                    break;
                }
            }
            assert!(t0.elapsed() < Duration::from_secs(60), "the loop never closed");
            std::thread::sleep(Duration::from_millis(5));
        }
    }
    let pids: Vec<i32> = procs.iter().map(|p| p.pid()).collect();
    for (k, p) in procs.iter().enumerate() {
        p.signal(if k == 1 { libc::SIGINT } else { libc::SIGTERM });
    }
    for p in procs {
        let name = p.name;
        let (code, j) = p.finish(Duration::from_secs(30));
        assert_eq!(code, 0, "{name}: {j}");
        assert_eq!(j["exit"], "signal", "{name}: {j}");
    }
    for pid in pids {
        // Reaped children are gone: kill(pid, 0) fails (ESRCH).
        // SAFETY: probing a pid with signal 0 sends nothing.
        assert_ne!(unsafe { libc::kill(pid, 0) }, 0, "process {pid} still exists");
    }
    assert_clean(&run);
}

/// A service killed with SIGKILL cannot clean up: its node is left dead.
/// `cleanup_dead_nodes` (what an orchestrator runs before and after a run)
/// removes it and the run's services with it.
#[test]
fn killed_service_resources_are_recovered() {
    let run = ServiceNames::new(&ServiceNames::unique_run_id("rt-kill")).unwrap();
    let epoch = msg::monotonic_ns() + SEC / 4;
    let mut plant = Proc::spawn("horizon-plant", &common(&run, epoch, 600.0));
    {
        let node = msg::node("test", &run).unwrap();
        let svc = msg::open_service::<JointState>(&node, &run, Qos::LATEST_VALUE).unwrap();
        let sub = msg::subscriber(&svc, Qos::LATEST_VALUE).unwrap();
        let t0 = Instant::now();
        while msg::drain_latest(&sub).0.is_none() {
            assert!(t0.elapsed() < Duration::from_secs(60), "no state from the plant");
            std::thread::sleep(Duration::from_millis(5));
        }
    }
    let mut child = plant.child.take().unwrap();
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let left = msg::leftover_nodes(&run);
    assert!(
        left.iter().any(|(name, alive)| name.starts_with("plant@") && !alive),
        "expected a dead plant node: {left:?}"
    );
    msg::cleanup_dead_nodes();
    assert_clean(&run);
}
