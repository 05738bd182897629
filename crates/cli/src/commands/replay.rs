//! `horizon replay FILE.mcap`: a fresh planner replans from a recording's
//! state and obstacle streams, republished with their original timing, and
//! its horizons are compared with the recorded ones (the regression check
//! after a change to the planner).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use horizon_messages::{
    self as msg, monotonic_ns, Goal, Header, Horizon, JointState, ObstacleSet, ObstacleState, Qos, ServiceNames,
};
use horizon_rt::shutdown;
use horizon_supervisor::{ServiceSpec, Supervisor};
use serde_json::{json, Value};

use super::run::bin_dir;
use crate::exit;
use crate::graph::{Graph, Launch};
use crate::limits::real;
use crate::record::reader::Recorded;
use crate::record::{read, Recording};

/// `horizon replay`'s command line.
#[derive(clap::Args, Debug)]
#[command(
    about = "Replan a recording: a fresh planner on its recorded states and obstacles, horizons compared",
    long_about = "Replay a recording (`horizon run --record`, `horizon record --experiment`): start a \
fresh horizon-planner with the recorded experiment file in a fresh set, republish the recorded \
arm/state and world/obstacles streams into it with their original timing (each at its run time t \
after the new set's epoch, with its recorded sequence number and fresh stamps), collect the new \
plan/horizon messages and compare each with the recorded horizon planned from the same state \
(matched by state_seq; when the new planner started from another state of the stream, with the \
recorded horizon of the nearest state_seq within --match-window states): the largest |Δq| over \
the nodes and joints (rad) and whether both solves had the same status class (executable or not).\n\n\
This is the regression check to run after changing the planner: record once, replay after each \
change. Solve timing differs from run to run, so horizons are compared where they were planned \
from (nearly) the same state, not one by one.\n\n\
Examples:\n  \
horizon run data/experiments/default.toml --record base.mcap\n  \
horizon replay base.mcap                      # table; exit 0 within the tolerance\n  \
horizon replay base.mcap --tolerance 0.02 --json\n\n\
Exit status: 0 at least --agreement (95 %) of the matched horizons within --tolerance and of the \
same status class (and at least one matched); 1 otherwise, or the planner failed; 2 the file is not a whole recording, holds no \
experiment or no states, or a bad command line."
)]
pub struct Args {
    /// The recording (an MCAP file written by horizon).
    #[arg(value_name = "FILE.mcap")]
    pub file: PathBuf,
    /// The set name of the replay (default: a fresh `replay-PID-TIME`).
    #[arg(long, value_name = "NAME")]
    pub set: Option<String>,
    /// The largest |Δq| (rad) over a matched horizon's nodes that passes, in (0, 10].
    #[arg(long, value_name = "RAD", default_value = "0.05", allow_hyphen_values = true,
          value_parser = real(0.0, true, 10.0, "an angle in rad"))]
    pub tolerance: f64,
    /// The share of matched horizons, in (0, 1], that must be within
    /// --tolerance and of the same status class. Below 1 because a
    /// warm-started planner's solves depend on when they started: now and
    /// then one lands in another local optimum (around an obstacle on
    /// the other side) although nothing changed.
    #[arg(long, value_name = "FRACTION", default_value = "0.95", allow_hyphen_values = true,
          value_parser = real(0.0, true, 1.0, "a fraction"))]
    pub agreement: f64,
    /// How many states apart (state_seq) a new and a recorded horizon may
    /// have been planned from and still be compared, 0 to 1000.
    #[arg(long, value_name = "STATES", default_value = "20",
          value_parser = clap::value_parser!(u64).range(0..=1000))]
    pub match_window: u64,
    /// The experiment file to replan with (default: the one the recording
    /// stores; give a changed one to see what the change does).
    #[arg(long, value_name = "FILE")]
    pub experiment: Option<PathBuf>,
    /// Where the service binaries are (default: next to this program).
    #[arg(long, value_name = "DIR")]
    pub bin_dir: Option<PathBuf>,
    /// Print exactly one JSON object on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
}

fn fail(code: u8, m: impl std::fmt::Display) -> u8 {
    eprintln!("horizon replay: {m}");
    code
}

fn f(v: &Value, k: &str) -> f64 {
    v[k].as_f64().unwrap_or(0.0)
}
fn u(v: &Value, k: &str) -> u64 {
    v[k].as_u64().unwrap_or(0)
}
fn fill(dst: &mut [f64], v: &Value) {
    for (d, x) in dst.iter_mut().zip(v.as_array().into_iter().flatten()) {
        *d = x.as_f64().unwrap_or(0.0);
    }
}

/// A recorded state, to publish again (fresh stamps, its own seq and t).
fn state_of(v: &Value) -> JointState {
    let mut s = JointState {
        n: u(v, "n") as u32,
        t: f(v, "t"),
        applied_torque_seq: u(v, "applied_torque_seq"),
        ..Default::default()
    };
    fill(&mut s.q, &v["q"]);
    fill(&mut s.qd, &v["qd"]);
    fill(&mut s.tau, &v["tau"]);
    s.header.seq = u(&v["header"], "seq");
    s
}

/// A recorded obstacle set, to publish again.
fn obstacles_of(v: &Value) -> ObstacleSet {
    let mut o = ObstacleSet { count: u(v, "count") as u32, t: f(v, "t"), ..Default::default() };
    for (d, b) in o.obstacles.iter_mut().zip(v["obstacles"].as_array().into_iter().flatten()) {
        *d = ObstacleState { x: f(b, "x"), y: f(b, "y"), vx: f(b, "vx"), vy: f(b, "vy"), radius: f(b, "radius") };
    }
    o.header.seq = u(&v["header"], "seq");
    o
}

/// A recorded goal, to publish again; its deadline is moved by `shift_ns`
/// (the new epoch less the recorded one).
fn goal_of(v: &Value, shift_ns: i128) -> Goal {
    let mut g =
        Goal { goal_id: u(v, "goal_id"), n: u(v, "n") as u32, flags: u(v, "flags") as u32, ..Default::default() };
    let d = u(v, "deadline_ns");
    g.deadline_ns = if d == 0 { 0 } else { (d as i128 + shift_ns).max(1) as u64 };
    fill(&mut g.q, &v["q"]);
    fill(&mut g.qd, &v["qd"]);
    g.header.seq = u(&v["header"], "seq");
    g
}

/// The recorded set's epoch (CLOCK_MONOTONIC ns of run time 0): from a
/// service's status, else from the first state (published at its run time).
fn recorded_epoch(rec: &Recording) -> Option<u64> {
    let from_status = rec
        .messages
        .iter()
        .filter(|(t, _)| t.starts_with("status/"))
        .flat_map(|(_, m)| m.iter())
        .map(|m| u(&m.value, "epoch_ns"))
        .find(|&e| e > 0);
    from_status.or_else(|| {
        rec.topic("arm/state").first().map(|m| (m.log_time as i128 - (f(&m.value, "t") * 1e9) as i128).max(0) as u64)
    })
}

/// A new horizon, kept as what the comparison needs.
struct Planned {
    state_seq: u64,
    executable: bool,
    status: i32,
    q: Vec<Vec<f64>>,
}

fn planned_of_recorded(v: &Value) -> Planned {
    let q = v["q"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|r| r.as_array().into_iter().flatten().map(|x| x.as_f64().unwrap_or(0.0)).collect())
        .collect();
    let status = v["status"].as_i64().unwrap_or(0) as i32;
    Planned {
        state_seq: u(v, "state_seq"),
        executable: msg::status::is_executable(status, u(v, "flags") as u32),
        status,
        q,
    }
}

fn planned_of(h: &Horizon) -> Planned {
    let (m, n) = ((h.nodes as usize).min(msg::MAX_NODES), (h.n as usize).min(msg::MAX_JOINTS));
    Planned {
        state_seq: h.state_seq,
        executable: msg::status::is_executable(h.status, h.flags),
        status: h.status,
        q: h.q[..m].iter().map(|r| r[..n].to_vec()).collect(),
    }
}

/// Largest |Δq| over the nodes both have.
fn max_dq(a: &Planned, b: &Planned) -> f64 {
    a.q.iter().zip(&b.q).flat_map(|(x, y)| x.iter().zip(y).map(|(p, q)| (p - q).abs())).fold(0.0, f64::max)
}

/// The experiment file to launch the planner with.
fn experiment_file(rec: &Recording, given: Option<&Path>) -> Result<PathBuf, String> {
    if let Some(p) = given {
        return if p.is_file() {
            Ok(p.to_path_buf())
        } else {
            Err(format!("--experiment {}: no such file", p.display()))
        };
    }
    match rec.meta("experiment", "path") {
        Some(p) if Path::new(p).is_file() => Ok(PathBuf::from(p)),
        Some(p) => Err(format!(
            "the recorded experiment {p} is not here (run from where it was recorded, or pass --experiment FILE)"
        )),
        None => Err("the recording holds no experiment (record with `horizon run --record` or \
             `horizon record --experiment FILE`, or pass --experiment FILE)"
            .into()),
    }
}

/// Runs the command; returns the exit status.
pub fn run(args: &Args) -> u8 {
    let rec = match read(&args.file) {
        Ok(r) => r,
        Err(e) => return fail(exit::BAD_INPUT, e),
    };
    let experiment = match experiment_file(&rec, args.experiment.as_deref()) {
        Ok(p) => p,
        Err(e) => return fail(exit::BAD_INPUT, format!("{}: {e}", args.file.display())),
    };
    let states = rec.topic("arm/state");
    if states.is_empty() {
        return fail(exit::BAD_INPUT, format!("{}: no arm/state messages to replay", args.file.display()));
    }
    if let Some(Err(e)) = args.set.as_deref().map(ServiceNames::new) {
        return fail(exit::BAD_INPUT, format!("--set: {e}"));
    }
    let bins = match bin_dir(args.bin_dir.as_deref()) {
        Ok(d) => d,
        Err(e) => return fail(exit::FAILED, e),
    };
    // What to publish, in run-time order: (t, state or obstacle set).
    enum Out {
        State(JointState),
        World(Box<ObstacleSet>),
        Goal(Goal),
    }
    let mut plan: Vec<(f64, Out)> = states.iter().map(|m| (f(&m.value, "t"), Out::State(state_of(&m.value)))).collect();
    plan.extend(
        rec.topic("world/obstacles").iter().map(|m| (f(&m.value, "t"), Out::World(Box::new(obstacles_of(&m.value))))),
    );
    // The goals the recorded planner was given (the run's goal 1 among
    // them): without them the new planner would aim at the file's goal
    // with another deadline and plan differently from the first state on.
    let old_epoch = recorded_epoch(&rec);
    let goals: Vec<(f64, Value)> = rec
        .topic("plan/goal")
        .iter()
        .filter_map(|m| old_epoch.map(|e| ((m.log_time as f64 - e as f64) * 1e-9, m.value.clone())))
        .collect();
    plan.sort_by(|a, b| a.0.total_cmp(&b.0));
    let t_end = plan.last().map_or(0.0, |p| p.0);
    let t_start = plan.first().map_or(0.0, |p| p.0).min(0.0);

    shutdown::install();
    msg::iceoryx2::prelude::set_log_level_from_env_or(msg::iceoryx2::prelude::LogLevel::Error);
    msg::cleanup_dead_nodes();
    let run_id = args.set.clone().unwrap_or_else(|| ServiceNames::unique_run_id("replay"));
    let names = match ServiceNames::new(&run_id) {
        Ok(n) => n,
        Err(e) => return fail(exit::FAILED, e),
    };
    if !msg::leftover_services(&names).is_empty() {
        return fail(exit::FAILED, format!("--set {run_id}: a set of that name is running; replay into a fresh one"));
    }
    let ports = msg::node("replay", &names).and_then(|node| {
        let lv = Qos::LATEST_VALUE;
        let state_svc = msg::open_service::<JointState>(&node, &names, lv)?;
        let state_pub = msg::publisher(&state_svc)?;
        let world_svc = msg::open_service::<ObstacleSet>(&node, &names, lv)?;
        let world_pub = msg::publisher(&world_svc)?;
        let horizon_svc = msg::open_service::<Horizon>(&node, &names, lv)?;
        let horizon_sub = msg::subscriber(&horizon_svc, lv)?;
        let goal_svc = msg::open_service::<Goal>(&node, &names, Qos::GOAL)?;
        let goal_pub = msg::publisher(&goal_svc)?;
        Ok((node, state_svc, state_pub, world_svc, world_pub, horizon_svc, horizon_sub, goal_svc, goal_pub))
    });
    let (node, state_svc, state_pub, world_svc, world_pub, horizon_svc, horizon_sub, goal_svc, goal_pub) = match ports {
        Ok(p) => p,
        Err(e) => return fail(exit::FAILED, e),
    };
    let out = std::env::temp_dir().join(format!("horizon-replay-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&out);
    // Run time 0 of the new set, after the planner's start-up; the first
    // published item is at its own t (a state before 0 is published early).
    let t_start = goals.iter().map(|g| g.0).fold(t_start, f64::min);
    let epoch = monotonic_ns() + 2_000_000_000 + (-t_start * 1e9) as u64;
    let shift = old_epoch.map_or(0, |e| epoch as i128 - e as i128);
    plan.extend(goals.iter().map(|(t, v)| (*t, Out::Goal(goal_of(v, shift)))));
    plan.sort_by(|a, b| a.0.total_cmp(&b.0));
    let duration = t_end + 1.0;
    let launch = Launch {
        bins: &bins,
        experiment: &experiment,
        run_id: &run_id,
        epoch_ns: epoch,
        duration_s: duration,
        out: Some(&out),
    };
    let graph = Graph::default();
    for f in ["planner.stdout.log", "planner.stderr.log"] {
        if let Err(e) = std::fs::File::create(out.join(f)) {
            return fail(exit::FAILED, format!("{}: {e}", out.join(f).display()));
        }
    }
    let spec = ServiceSpec::new(
        "planner",
        launch.program("planner"),
        out.join("planner.stdout.log"),
        out.join("planner.stderr.log"),
    )
    .args(launch.args(&graph, "planner"))
    .policy(horizon_supervisor::Policy::default_for("planner"));
    let mut sup = match Supervisor::start(vec![spec]) {
        Ok(s) => s,
        Err(e) => return fail(exit::FAILED, format!("cannot start horizon-{}: {}", e.service, e.error)),
    };
    eprintln!(
        "horizon replay: {} states and {} obstacle sets over {t_end:.2} s into set {run_id} ({})",
        states.len(),
        rec.topic("world/obstacles").len(),
        experiment.display()
    );
    let mut new: Vec<Planned> = Vec::new();
    let mut next = 0;
    let mut failed = None;
    // A little past the last state: later horizons are all planned from it.
    let stop_at = epoch + ((t_end + 0.3) * 1e9) as u64;
    let mut poll = Instant::now();
    while monotonic_ns() < stop_at && !shutdown::requested() {
        let now = monotonic_ns();
        while next < plan.len() && epoch as i128 + (plan[next].0 * 1e9) as i128 <= now as i128 {
            match &mut plan[next].1 {
                Out::State(s) => {
                    s.header = Header { seq: s.header.seq, ..Header::source(0) };
                    msg::publish(&state_pub, *s);
                }
                Out::World(o) => {
                    o.header = Header { seq: o.header.seq, ..Header::source(0) };
                    msg::publish(&world_pub, **o);
                }
                Out::Goal(g) => {
                    g.header = Header { seq: g.header.seq, ..Header::source(0) };
                    msg::publish(&goal_pub, *g);
                }
            }
            next += 1;
        }
        while let Ok(Some(h)) = horizon_sub.receive() {
            new.push(planned_of(&h));
        }
        if poll.elapsed() > Duration::from_millis(50) {
            poll = Instant::now();
            for e in sup.poll(poll) {
                eprintln!("horizon replay: {e}");
                if let horizon_supervisor::Event::GaveUp { service, reason } = &e {
                    failed = Some(format!("horizon-{service} stays down ({reason})"));
                }
            }
            if failed.is_some() {
                break;
            }
        }
        std::thread::sleep(Duration::from_micros(500));
    }
    sup.stop_all(Duration::from_secs(5));
    drop((horizon_sub, horizon_svc, state_pub, state_svc, world_pub, world_svc, goal_pub, goal_svc, node));
    msg::cleanup_dead_nodes();
    let _ = std::fs::remove_dir_all(&out);
    if shutdown::requested() {
        return fail(exit::FAILED, "interrupted");
    }
    if let Some(e) = failed {
        return fail(exit::FAILED, e);
    }
    compare(args, &rec, &new)
}

/// Matches every new horizon with the recorded one planned from the same
/// (else the nearest, within `window`) state and compares them: the rows
/// and whether the replay passes (at least one matched, and at least
/// `agreement` of the matched within `tolerance` and of the same class).
fn matches(recorded: &[Planned], new: &[Planned], window: u64, tolerance: f64, agreement: f64) -> (Vec<Value>, bool) {
    let by_seq: BTreeMap<u64, &Planned> = recorded.iter().map(|p| (p.state_seq, p)).collect();
    let mut rows = Vec::new();
    for p in new {
        let below = by_seq.range(..=p.state_seq).next_back();
        let above = by_seq.range(p.state_seq..).next();
        let best = [below, above]
            .into_iter()
            .flatten()
            .min_by_key(|(s, _)| s.abs_diff(p.state_seq))
            .filter(|(s, _)| s.abs_diff(p.state_seq) <= window);
        if let Some((&s, r)) = best {
            let dq = max_dq(p, r);
            rows.push(json!({
                "state_seq": p.state_seq, "recorded_state_seq": s, "max_dq": dq,
                "status": p.status, "recorded_status": r.status, "same_class": p.executable == r.executable,
                "within": dq <= tolerance && p.executable == r.executable,
            }));
        }
    }
    let within = rows.iter().filter(|r| r["within"] == true).count();
    let pass = !rows.is_empty() && within as f64 >= agreement * rows.len() as f64;
    (rows, pass)
}

fn compare(args: &Args, rec: &Recording, new: &[Planned]) -> u8 {
    let recorded: Vec<Planned> =
        rec.topic("plan/horizon").iter().map(|m: &Recorded| planned_of_recorded(&m.value)).collect();
    let (rows, pass) = matches(&recorded, new, args.match_window, args.tolerance, args.agreement);
    let matched = rows.len();
    let exact = rows.iter().filter(|r| r["state_seq"] == r["recorded_state_seq"]).count();
    let worst = rows.iter().map(|r| r["max_dq"].as_f64().unwrap_or(0.0)).fold(0.0, f64::max);
    let outside = rows.iter().filter(|r| r["within"] != true).count();
    let class_differs = rows.iter().filter(|r| r["same_class"] != true).count();
    let within_share = if matched > 0 { Some((matched - outside) as f64 / matched as f64) } else { None };
    let v = json!({
        "recording": args.file.display().to_string(),
        "recorded_horizons": recorded.len(),
        "new_horizons": new.len(),
        "matched": matched,
        "matched_exactly": exact,
        "max_dq": if matched > 0 { json!(worst) } else { Value::Null },
        "tolerance": args.tolerance,
        "outside_tolerance": outside,
        "within_share": within_share,
        "agreement": args.agreement,
        "status_class_differs": class_differs,
        "pass": pass,
        "rows": rows,
    });
    if args.json {
        println!("{v}");
    } else {
        println!("replay of {}: {} new horizons, {} recorded", args.file.display(), new.len(), recorded.len());
        println!("  {:>10} {:>10} {:>10} {:>8} {:>8}", "state_seq", "recorded", "max |Δq|", "status", "recorded");
        // Only the rows outside (--json has every row).
        for r in rows.iter().filter(|r| r["within"] != true).take(50) {
            println!(
                "  {:>10} {:>10} {:>10.5} {:>8} {:>8}{}",
                r["state_seq"],
                r["recorded_state_seq"],
                r["max_dq"].as_f64().unwrap_or(0.0),
                r["status"],
                r["recorded_status"],
                if r["within"] == true { "" } else { "  OUTSIDE" }
            );
        }
        println!(
            "matched {matched} ({exact} from the same state), max |Δq| {worst:.5} rad (tolerance {}), {outside} outside (at most {:.0} % may be), status class differs on {class_differs}: {}",
            args.tolerance,
            (1.0 - args.agreement) * 100.0,
            if pass { "PASS" } else { "FAIL" }
        );
    }
    if pass {
        exit::OK
    } else {
        if matched == 0 {
            eprintln!(
                "horizon replay: no new horizon was planned within --match-window {} states of a recorded one",
                args.match_window
            );
        }
        exit::FAILED
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(state_seq: u64, q: f64, status: i32) -> Planned {
        Planned { state_seq, executable: msg::status::is_success(status), status, q: vec![vec![q, q]; 4] }
    }

    #[test]
    fn horizons_match_by_state_and_fail_beyond_the_tolerance() {
        let recorded = [plan(10, 0.0, 1), plan(20, 1.0, 1), plan(30, 2.0, 1)];
        // The same plans, one from a state 2 later: all within.
        let same = [plan(10, 0.0, 1), plan(22, 1.0, 1), plan(30, 2.0, 1)];
        let (rows, pass) = matches(&recorded, &same, 5, 0.05, 1.0);
        assert!(pass && rows.len() == 3);
        assert_eq!(rows[1]["recorded_state_seq"], 20);
        // A changed planner: 0.1 rad off everywhere.
        let moved = [plan(10, 0.1, 1), plan(20, 1.1, 1), plan(30, 2.1, 1)];
        assert!(!matches(&recorded, &moved, 5, 0.05, 0.95).1);
        // Another status class fails although the nodes agree.
        let failed = [plan(10, 0.0, 4), plan(20, 1.0, 1), plan(30, 2.0, 1)];
        assert!(!matches(&recorded, &failed, 5, 0.05, 1.0).1);
        assert!(matches(&recorded, &failed, 5, 0.05, 0.6).1);
        // Nothing within the window: no match, no pass.
        let (rows, pass) = matches(&recorded, &[plan(100, 0.0, 1)], 5, 0.05, 0.5);
        assert!(rows.is_empty() && !pass);
    }
}
