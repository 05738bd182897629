//! `horizon run`: start the four services of an experiment, watch them,
//! stop them all, and report.
//!
//! The services are separate processes (`horizon-plant`, `horizon-obstacles`,
//! `horizon-planner`, `horizon-controller`, found next to this binary or in
//! `--bin-dir`) sharing one run id (their iceoryx2 namespace) and one epoch
//! (CLOCK_MONOTONIC time of run time 0). Placement and priorities come from a
//! graph file (`ops/graph.toml` by default). Every process started is stopped:
//! at the end of the run, once the goal is held, on Ctrl-C, or as soon as any
//! service fails; the run's iceoryx2 resources are then checked and cleaned.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use horizon_messages::{self as msg, JointState, Qos, ServiceNames};
use horizon_rt::{monotonic_ns, shutdown, LatencySummary};
use horizon_scenario::reach;
use horizon_service::summary::{ControllerSummary, ObstaclesSummary, PlannerSummary, PlantSummary};
use horizon_supervisor::{Event, Fault, FaultKind, ServiceSpec, Supervisor};
use serde::de::DeserializeOwned;
use serde::Serialize;
use serde_json::{json, Value};

pub use crate::graph::check_graph_file;
use crate::graph::{load_graph, Launch, SERVICES};
use plots::Row as TrajectoryRow;

pub(crate) mod faults;
pub mod goals;
mod plots;
use crate::exit;
use crate::limits::{self, real};

/// `horizon run`'s command line.
#[derive(clap::Args, Debug)]
#[command(
    about = "Run an experiment: plant, obstacles, planner and controller as real processes",
    long_about = "Run an experiment: start the plant, obstacle, planner and controller services \
as separate processes talking over iceoryx2 under a supervisor, show live progress on stderr, \
stop them all (at the end, once the goal is held, on Ctrl-C, or on a protective stop), and report \
collisions, clearance, goal, per-hop latencies, controller lateness and deadline misses, \
planner solve times, replans, preemptions and rejected horizons, and the effort \
∫‖τ‖² dt of the executed motion beside the one-shot optimum of the whole task (solved after \
the services have stopped; see the README).\n\n\
The service binaries must be built: `cargo build --release --workspace`.\n\n\
Examples:\n  \
horizon run                                   # data/experiments/default.toml\n  \
horizon run data/experiments/exp2.toml --json\n  \
horizon run data/experiments/default.toml --duration 4 --out out/run1\n  \
horizon run data/experiments/orbit-walk.toml --fault kill:planner@0.5   # restarted, see `restarts`\n\n\
Goals: the file's goal goes to the planner over the plan/goal topic as goal 1; with --set NAME, `horizon goal --set NAME Q...` gives the running set other goals (see `horizon goal --help`). The report counts them under `goals` (with every status the planner published); goal_reached and time_to_goal stay those of the file's goal.\n\n\
Supervision (the graph file, per service): restart = \"on-failure\" | \"always\" | \"never\", \
critical = true | false, restart_backoff_ms (20), restart_backoff_max_ms (2000), max_restarts (5) \
within restart_window_s (60). Defaults: the planner and the obstacle source restart on failure; \
the controller and the plant are critical, and their loss is a protective stop of the set \
(reported as protective_stop, exit 1). A service given up on ends the run as failed.\n\n\
An external world: with `[obstacles] external = true` in the graph file no obstacle source is \
started; whatever publishes on horizon/NAME/world/obstacles (run with --set NAME; e.g. \
python/examples/obstacle_into_path.py) is the world, for the planner and for the plant's \
collision count (the report's obstacles_external and observed_world).\n\n\
Everything is checked before any process starts, and refused with exit 2 naming the \
file or flag, the key and the bound: the experiment (it needs task.goal.q), --duration \
in (0, 86400] s, each --fault (kill:SERVICE@T, stall:SERVICE@T:MS, silence:SERVICE@T:MS, \
corrupt:TOPIC@T) and --stall \
(SERVICE@AT:MS) with T within the run, MS in (0, 10000], at most 64 in all, and the graph file \
(its supervision keys included): each service's core must be an online CPU of this \
machine (0 to the number of online CPUs - 1) and its priority a SCHED_FIFO priority \
(sched_get_priority_min/max: 1 to 99 on Linux).\n\n\
Exit status: 0 the run went through (see the report for collisions and the goal); 1 a \
well-formed task that is impossible (the pre-check) or a failed run (a service failed, \
resources left behind, interrupted); 2 a bad file, graph or command line."
)]
pub struct Args {
    /// Experiment file (TOML with [rhc] and [run]).
    #[arg(value_name = "EXPERIMENT", default_value = "data/experiments/default.toml")]
    pub experiment: PathBuf,
    /// Run length (s), in (0, 86400] (24 h); default: the file's [run] duration.
    #[arg(long, value_name = "S", allow_hyphen_values = true,
          value_parser = real(0.0, true, limits::MAX_RUN_S, "a run length in seconds"))]
    pub duration: Option<f64>,
    /// Write HdrHistogram logs, the executed trajectory (CSV), plots and report.json here.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print exactly one JSON object on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Where the service binaries are (default: next to this program).
    #[arg(long, value_name = "DIR")]
    pub bin_dir: Option<PathBuf>,
    /// Placement, priorities and extra arguments of the services (TOML with
    /// [plant], [obstacles], [planner], [controller] tables). Default:
    /// `ops/graph.toml` if it exists, else no pinning and no priorities; a
    /// file named here must exist.
    #[arg(long, value_name = "FILE")]
    pub graph: Option<PathBuf>,
    /// Keep running to the end even once the goal is held.
    #[arg(long)]
    pub no_early_stop: bool,
    /// Fault injection: freeze SERVICE (SIGSTOP) at run time AT seconds for MS
    /// milliseconds, then resume it (SIGCONT) — a host stall of one vCPU.
    /// AT within the run's duration, MS in (0, 10000]; at most 64.
    /// Repeatable, e.g. `--stall controller@1.0:30 --stall plant@1.5:30`.
    #[arg(long, value_name = "SERVICE@AT:MS", allow_hyphen_values = true)]
    pub stall: Vec<String>,
    /// Fault injection, repeatable: `kill:SERVICE@T` (SIGKILL at run time T
    /// s; the supervisor restarts the planner and the obstacle source, the
    /// loss of the controller or the plant is a protective stop) or
    /// `stall:SERVICE@T:MS` (as --stall), `silence:SERVICE@T:MS` (it runs
    /// but publishes nothing) or `corrupt:TOPIC@T` (one message with a NaN
    /// on state, torque, horizon or obstacles, which its receivers must
    /// refuse). At most 64 faults.
    #[arg(long, value_name = "KIND:TARGET@T[:MS]", allow_hyphen_values = true)]
    pub fault: Vec<String>,
    /// The set name: the services are named `horizon/NAME/...` (1-64 of
    /// [A-Za-z0-9_.-]), so that other tools (`iox2`, `horizon goal`, a
    /// script) can find them. Default: a fresh `run-PID-TIME` per run.
    #[arg(long, value_name = "NAME")]
    pub set: Option<String>,
    /// Record every topic of the run to this MCAP file (as `horizon record`
    /// does, from a thread of this process: an observer, never on the
    /// loop's path), with the experiment and the run's report inside; the
    /// report gains `recorded` (per topic) and `recording_dropped`.
    #[arg(long, value_name = "FILE.mcap")]
    pub record: Option<PathBuf>,
}

/// One `--stall` spec of a run of `duration` seconds.
pub(crate) fn parse_stall(spec: &str, duration: f64) -> Result<Fault, String> {
    let bad = || {
        format!(
            "--stall {spec:?}: expected SERVICE@AT:MS with SERVICE one of {SERVICES:?}, AT in [0, {}) s (within the run's duration), MS in (0, {}]",
            limits::show_number(duration),
            limits::show_number(limits::MAX_STALL_MS)
        )
    };
    let (service, rest) = spec.split_once('@').ok_or_else(bad)?;
    let (at, ms) = rest.split_once(':').ok_or_else(bad)?;
    let at: f64 = at.trim().parse().map_err(|_| bad())?;
    let ms: f64 = ms.trim().parse().map_err(|_| bad())?;
    if !(SERVICES.contains(&service) && at >= 0.0 && at < duration && ms > 0.0 && ms <= limits::MAX_STALL_MS) {
        return Err(bad());
    }
    Ok(Fault { kind: FaultKind::Stall { ms }, target: service.to_string(), at })
}

fn fail(code: u8, m: impl std::fmt::Display) -> u8 {
    eprintln!("horizon run: {m}");
    code
}

/// Where the service binaries are: `given` (`--bin-dir`), else next to this
/// program; each must be there.
pub(crate) fn bin_dir(given: Option<&Path>) -> Result<PathBuf, String> {
    let dir = match given {
        Some(d) => d.to_path_buf(),
        None => std::env::current_exe()
            .map_err(|e| format!("cannot locate this program: {e}"))?
            .parent()
            .map(Path::to_path_buf)
            .ok_or("cannot locate this program's folder")?,
    };
    for s in SERVICES {
        let p = dir.join(format!("horizon-{s}"));
        if !p.is_file() {
            return Err(format!(
                "service binary {} not found; build them with `cargo build --release --workspace` \
                 (or pass --bin-dir)",
                p.display()
            ));
        }
    }
    Ok(dir)
}

/// The last line of a service's stdout that is its summary.
fn last_summary<T: DeserializeOwned>(text: &str) -> Option<T> {
    text.lines().rev().find_map(|l| serde_json::from_str::<T>(l.trim()).ok())
}

/// The summaries of the run's services (None: the service printed none).
#[derive(Default)]
struct Summaries {
    plant: Option<PlantSummary>,
    obstacles: Option<ObstaclesSummary>,
    planner: Option<PlannerSummary>,
    controller: Option<ControllerSummary>,
}

impl Summaries {
    /// Reads `name`'s summary from its stdout; whether there was one.
    fn read(&mut self, name: &str, text: &str) -> bool {
        match name {
            "plant" => self.plant = last_summary(text),
            "obstacles" => self.obstacles = last_summary(text),
            "planner" => self.planner = last_summary(text),
            _ => self.controller = last_summary(text),
        }
        match name {
            "plant" => self.plant.is_some(),
            "obstacles" => self.obstacles.is_some(),
            "planner" => self.planner.is_some(),
            _ => self.controller.is_some(),
        }
    }
}

/// The percentiles of the report (`{p50, p99, p999, max, count}`; every
/// figure null when the service or the histogram's values are missing).
#[derive(Serialize)]
struct Percentiles {
    p50: Option<f64>,
    p99: Option<f64>,
    p999: Option<f64>,
    max: Option<f64>,
    count: Option<u64>,
}

fn percentiles(l: Option<&LatencySummary>) -> Percentiles {
    Percentiles {
        p50: l.and_then(|l| l.p50),
        p99: l.and_then(|l| l.p99),
        p999: l.and_then(|l| l.p999),
        max: l.and_then(|l| l.max),
        count: l.map(|l| l.count),
    }
}

/// The controller's lateness p99 over the two floors measured beside it in
/// the same run (the floor companion): the bare `clock_nanosleep` floor
/// (`vs_bare_sleep`, the "floor loop") and the same sleep + spin
/// loop doing no work (`vs_sleep_spin`, the stricter one: a ratio near 1
/// says the controller's work adds nothing to the host's tail). Null when a
/// figure is missing or the floor's p99 is 0.
fn lateness_ratios(ctl: Option<&ControllerSummary>) -> Value {
    let lateness = ctl.and_then(|c| c.loop_stats.lateness_us.p99);
    let floor = ctl.and_then(|c| c.floor_concurrent.as_ref()).map(|f| &f.stats);
    let ratio = |floor: Option<f64>| match (lateness, floor) {
        (Some(c), Some(f)) if f > 0.0 => json!((c / f * 1000.0).round() / 1000.0),
        _ => Value::Null,
    };
    json!({
        "vs_bare_sleep": ratio(floor.and_then(|f| f.sleep_lateness_us.p99)),
        "vs_sleep_spin": ratio(floor.and_then(|f| f.lateness_us.p99)),
    })
}

/// Reads the plant's trajectory CSV: (t, q, qd) rows.
fn read_trajectory(path: &Path, n: usize) -> Vec<TrajectoryRow> {
    let Ok(text) = std::fs::read_to_string(path) else { return Vec::new() };
    text.lines()
        .skip(1)
        .filter_map(|l| {
            let v: Vec<f64> = l.split(',').filter_map(|x| x.trim().parse().ok()).collect();
            (v.len() > 3 * n)
                .then(|| (v[0], v[1..1 + n].to_vec(), v[1 + n..1 + 2 * n].to_vec(), v[1 + 2 * n..1 + 3 * n].to_vec()))
        })
        .collect()
}

/// Time spent braking or holding (s): the controller's braking and holding
/// ticks, plus the plant's own braking and locked steps (1 kHz) when its
/// commands were lost; `None` when neither summary is there.
fn braking_s(ctl: Option<&ControllerSummary>, plant: Option<&PlantSummary>) -> Option<f64> {
    let c = ctl.map(|c| (c.modes.braking + c.modes.holding) as f64 * c.period_us as f64 * 1e-6);
    let p = plant.map(|p| (p.brake_steps + p.locked_steps) as f64 * 1e-3);
    match (c, p) {
        (None, None) => None,
        (c, p) => Some(c.unwrap_or(0.0) + p.unwrap_or(0.0)),
    }
}

/// Largest |τ| ÷ its limit over the executed trajectory (the applied,
/// saturated torque: ≤ 1 unless the plant's own saturation failed); `None`
/// without a trajectory.
fn max_torque_ratio(traj: &[TrajectoryRow], arm: &horizon_arm::Arm) -> Option<f64> {
    let (lo, hi) = arm.torque_limits();
    traj.iter()
        .flat_map(|(_, _, _, tau)| {
            tau.iter().enumerate().map(move |(i, &t)| if t >= 0.0 { t / hi[i] } else { t / lo[i] })
        })
        .fold(None, |m: Option<f64>, r| Some(m.map_or(r, |m| m.max(r))))
}

/// First time the goal is reached (`horizon_scenario::reach`: within 0.02
/// rad, at rest within 0.05 rad/s) after which it is held (within 0.05 rad)
/// to the end.
fn goal_time(traj: &[TrajectoryRow], goal: &[f64]) -> Option<f64> {
    let rest = vec![0.0; goal.len()];
    let mut reach = reach::Reach::default();
    let mut reached = None;
    for (t, q, qd, _) in traj {
        reached = reach.update(*t, q, qd, goal, &rest);
    }
    reached
}

/// ∫‖τ‖² dt of the executed motion (N²m²s) and the time of its last row.
/// Row k holds the torque the plant applied over (t_{k−1}, t_k] (it records
/// the torque of the step that ended at t_k; row 0 is the start, before any
/// torque), so the rectangle rule over the rows is exact for the plant's
/// zero-order hold. None without at least two rows.
fn executed_effort(traj: &[TrajectoryRow]) -> Option<(f64, f64)> {
    if traj.len() < 2 {
        return None;
    }
    let effort = traj.windows(2).map(|w| w[1].3.iter().map(|x| x * x).sum::<f64>() * (w[1].0 - w[0].0)).sum();
    Some((effort, traj[traj.len() - 1].0))
}

/// Wall-clock budget of each interior-point solve of the one-shot
/// comparison: it runs after the services have stopped and must never hold
/// the report up for long.
const ONESHOT_BUDGET: Duration = Duration::from_secs(20);

/// The one-shot optimum of the whole task, the problem `horizon solve` would
/// solve from the experiment file (the goal as hard end conditions at
/// task.duration, the file's `[solver]` section): ∫₀^T‖τ‖² dt of its torque
/// interpolant sampled every millisecond (trapezoid rule), or None, and a
/// status (`solved`, `almost_solved`, or why there is no figure). Never
/// panics.
fn oneshot_effort(s: &horizon_scenario::Scenario) -> (Option<f64>, String) {
    let solved = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let mut o = horizon_ocp::SolveOptions::from_section(&s.solver);
        o.max_time = Some(ONESHOT_BUDGET);
        horizon_ocp::plan_scenario(s, &o)
    }));
    let plan = match solved {
        Ok(Ok(plan)) => plan,
        Ok(Err(e)) => return (None, format!("not posed: {e}")),
        Err(_) => return (None, "not solved: the one-shot solve panicked".into()),
    };
    let status = super::solve::snake_case(&format!("{:?}", plan.status));
    if !plan.is_success() {
        return (None, format!("not solved: {status} after {} iterations", plan.iterations));
    }
    let t_end = s.task.duration;
    let steps = ((t_end / 1e-3).ceil() as usize).max(1);
    let h = t_end / steps as f64;
    let n = s.arm.n();
    let sq = |t: f64| {
        let tau = plan.transcription.torque_at(&plan.x, t);
        (0..n).map(|i| tau[i] * tau[i]).sum::<f64>()
    };
    let effort = (0..steps).map(|k| 0.5 * (sq(k as f64 * h) + sq((k + 1) as f64 * h)) * h).sum::<f64>();
    if effort.is_finite() {
        (Some(effort), status)
    } else {
        (None, format!("not solved: {status} but its torque is not finite"))
    }
}

/// JSON number or null (JSON has no infinity or NaN).
fn num(x: Option<f64>) -> Value {
    match x {
        Some(x) if x.is_finite() => json!(x),
        _ => Value::Null,
    }
}

/// The effort comparison of the report: the executed motion against the
/// one-shot optimum on one interval, max(run end, task.duration); the
/// shorter side is extended by holding at the goal, ‖g(q_goal)‖² per second
/// (zero for a horizontal arm), the executed side only if the goal was
/// reached.
fn effort_report(s: &horizon_scenario::Scenario, goal: &[f64], traj: &[TrajectoryRow], goal_reached: bool) -> Value {
    let executed = executed_effort(traj);
    let (oneshot, oneshot_status) = oneshot_effort(s);
    let t_task = s.task.duration;
    let interval = executed.map_or(t_task, |(_, end)| end.max(t_task));
    let mut qg = horizon_arm::Joints::zeros();
    qg.as_mut_slice()[..goal.len()].copy_from_slice(goal);
    let g = s.arm.gravity_torque(&qg);
    let hold = (0..s.arm.n()).map(|i| g[i] * g[i]).sum::<f64>();
    let mut notes = Vec::new();
    let executed_total = executed.map(|(e, end)| {
        let gap = interval - end;
        if gap <= 0.0 {
            e
        } else if goal_reached {
            notes.push(format!("executed: run ended at {end:.3} s, extended by holding at the goal for {gap:.3} s"));
            e + hold * gap
        } else {
            notes.push(format!("executed: run ended at {end:.3} s without reaching the goal: not extended (its effort covers {end:.3} s only)"));
            e
        }
    });
    let oneshot_total = oneshot.map(|e| {
        let gap = interval - t_task;
        if gap > 0.0 {
            notes.push(format!(
                "one-shot: ends at task.duration {t_task:.3} s, extended by holding at the goal for {gap:.3} s"
            ));
        }
        e + hold * gap.max(0.0)
    });
    if executed.is_none() {
        notes.push("executed: no trajectory rows (plant/trajectory.csv missing or empty)".into());
    }
    let ratio = match (executed_total, oneshot_total) {
        (Some(a), Some(b)) if b > 0.0 => Some(a / b),
        _ => None,
    };
    json!({
        "executed_effort": num(executed_total),
        "oneshot_effort": num(oneshot_total),
        "oneshot_status": oneshot_status,
        "effort_ratio": num(ratio),
        "effort_interval_s": num(Some(interval)),
        "effort_hold_torque_sq": num(Some(hold)),
        "effort_notes": notes,
    })
}

/// Runs the command; returns the exit status.
pub fn run(args: &Args) -> u8 {
    let scenario = match horizon_scenario::load(&args.experiment) {
        Ok(s) => s,
        Err(e) => return fail(exit::BAD_INPUT, e),
    };
    if scenario.rhc.is_none() || scenario.run.is_none() {
        return fail(
            exit::BAD_INPUT,
            format!(
                "{}: an experiment needs [rhc] and [run] tables (this is a one-shot scenario: use `horizon solve`)",
                args.experiment.display()
            ),
        );
    }
    // Bad input first (exit 2), then the impossible (exit 1): the goal is
    // part of the file's form for `horizon run` (the planner refuses an
    // experiment without one at its setup), so its absence is bad input.
    let Some(goal) = scenario.task.goal.q else {
        return fail(
            exit::BAD_INPUT,
            format!(
                "{}: task.goal.q: missing; `horizon run` needs a goal to reach and hold (expected task.goal = {{ q = [...] }}, one angle per joint)",
                args.experiment.display()
            ),
        );
    };
    let n = scenario.arm.n();
    let goal: Vec<f64> = goal.as_slice()[..n].to_vec();
    // --duration is bounded by its parser; the file's [run] duration by the loader.
    let duration = args.duration.unwrap_or(scenario.run.unwrap().duration);
    if !(duration.is_finite() && duration > 0.0 && duration <= limits::MAX_RUN_S) {
        return fail(
            exit::BAD_INPUT,
            format!(
                "{}: run.duration: expected a run length in seconds in (0, {}], got {duration}",
                args.experiment.display(),
                limits::MAX_RUN_S
            ),
        );
    }
    let mut injections = match faults::parse(&args.fault, &args.stall, duration) {
        Ok(f) => f,
        Err(e) => return fail(exit::BAD_INPUT, e),
    };
    let graph = match load_graph(args.graph.as_deref()) {
        Ok(g) => g,
        Err(e) => return fail(exit::BAD_INPUT, e),
    };
    if graph.external_obstacles() {
        // The obstacle source is not started: nothing to kill or stall.
        if let Some(inj) =
            injections.iter().find(|i| i.fault.target == "obstacles" && i.fault.kind != FaultKind::Corrupt)
        {
            return fail(
                exit::BAD_INPUT,
                format!(
                    "{} {}: the graph's [obstacles] external = true starts no obstacle source to target (expected a target among plant, planner, controller)",
                    inj.flag, inj.fault
                ),
            );
        }
    }
    if let Some(Err(e)) = args.set.as_deref().map(ServiceNames::new) {
        return fail(exit::BAD_INPUT, format!("--set: {e}"));
    }
    if let Err(problems) = horizon_scenario::precheck(&scenario) {
        for p in problems {
            eprintln!("horizon run: {}: {p}", args.experiment.display());
        }
        return exit::FAILED;
    }
    if let Some(r) = &args.record {
        let dir = r.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
        if !dir.is_dir() || r.is_dir() {
            return fail(
                exit::BAD_INPUT,
                format!("--record {}: expected a file in an existing directory", r.display()),
            );
        }
    }
    let bins = match bin_dir(args.bin_dir.as_deref()) {
        Ok(d) => d,
        Err(e) => return fail(exit::FAILED, e),
    };
    // Our own outputs go to --out, or to a scratch folder removed afterwards.
    let scratch = args.out.is_none();
    let out =
        args.out.clone().unwrap_or_else(|| std::env::temp_dir().join(format!("horizon-run-{}", std::process::id())));
    if let Err(e) = std::fs::create_dir_all(&out) {
        // --out that cannot be a directory is bad input; our scratch folder a failure.
        return fail(
            if scratch { exit::FAILED } else { exit::BAD_INPUT },
            format!("{}: cannot create the output directory: {e}", out.display()),
        );
    }

    // The set's iceoryx2 domain (HORIZON_IOX2_CONFIG, inherited by every
    // service): a bad file is bad input, refused before anything starts.
    if let Err(e) = msg::domain::config() {
        return fail(exit::BAD_INPUT, e);
    }
    shutdown::install();
    // iceoryx2 logs to the console; keep it to errors unless IOX2_LOG_LEVEL says otherwise.
    msg::iceoryx2::prelude::set_log_level_from_env_or(msg::iceoryx2::prelude::LogLevel::Error);
    msg::cleanup_dead_nodes();
    let run_id = args.set.clone().unwrap_or_else(|| ServiceNames::unique_run_id("run"));
    let names = match ServiceNames::new(&run_id) {
        Ok(n) => n,
        Err(e) => return fail(exit::FAILED, e),
    };
    // Start-up (the planner builds its transcription and symbolic analysis)
    // happens before run time 0.
    let epoch = monotonic_ns() + 2_000_000_000;
    let mut specs = Vec::with_capacity(SERVICES.len());
    for name in graph.services() {
        let p = graph.placement(name);
        let (stdout, stderr) = (out.join(format!("{name}.stdout.log")), out.join(format!("{name}.stderr.log")));
        // Each run starts its logs afresh; the supervisor appends per start.
        for f in [&stdout, &stderr] {
            if let Err(e) = std::fs::File::create(f) {
                return fail(exit::FAILED, format!("{}: {e}", f.display()));
            }
        }
        let launch = Launch {
            bins: &bins,
            experiment: &args.experiment,
            run_id: &run_id,
            epoch_ns: epoch,
            duration_s: duration,
            out: Some(&out),
        };
        // Checked by `load_graph` already.
        let policy = p.policy(name).unwrap_or_else(|_| horizon_supervisor::Policy::default_for(name));
        specs.push(
            ServiceSpec::new(name, launch.program(name), stdout, stderr).args(launch.args(&graph, name)).policy(policy),
        );
    }
    // The recorder subscribes before any service starts, so that it sees
    // the first state and the first horizon.
    let mut recorder = match &args.record {
        Some(path) => {
            let started = super::record::start_metadata(&run_id, Some(&args.experiment))
                .and_then(|meta| crate::record::Recorder::start(&names, &graph.services(), path, meta));
            match started {
                Ok(r) => Some(r),
                Err(e) => return fail(exit::FAILED, format!("--record: {e}")),
            }
        }
        None => None,
    };
    let mut sup = match Supervisor::start(specs) {
        Ok(s) => s,
        Err(e) => return fail(exit::FAILED, format!("cannot start horizon-{}: {}", e.service, e.error)),
    };

    // Watch: progress from the joint state; stop on failure, signal, goal or time.
    let watch = msg::node("run", &names)
        .and_then(|node| {
            let svc = msg::open_service::<JointState>(&node, &names, Qos::LATEST_VALUE)?;
            let sub = msg::subscriber(&svc, Qos::LATEST_VALUE)?;
            Ok((node, svc, sub))
        })
        .ok();
    // The file's goal goes to the planner over plan/goal, like any other.
    let goal_qd: Option<Vec<f64>> = scenario.task.goal.qd.map(|qd| qd.as_slice()[..n].to_vec());
    let mut relay = match &watch {
        Some((node, _, _)) => match goals::GoalRelay::start(node, &names, Some(&goal), goal_qd.as_deref(), epoch) {
            Ok(r) => Some(r),
            Err(e) => {
                eprintln!("horizon run: plan/goal: {e} (the planner keeps the file's goal)");
                None
            }
        },
        None => None,
    };
    let end_ns = epoch + (duration * 1e9) as u64;
    let mut corrupter = faults::Corrupter::new(&names, n);
    let mut failed: Option<String> = None;
    let mut stop_reason = "duration";
    let mut protective_stop: Option<Value> = None;
    let mut supervision: Vec<Value> = Vec::new();
    let mut held = reach::Reach::default();
    let rest = vec![0.0; n];
    let mut last_print = Instant::now();
    loop {
        std::thread::sleep(Duration::from_millis(20));
        let now = monotonic_ns();
        let t_run = (now as f64 - epoch as f64) * 1e-9;
        for event in sup.poll(Instant::now()) {
            eprintln!("horizon run: t = {t_run:5.2} s  {event}");
            supervision.push(json!({ "t_s": t_run, "service": event.service(), "event": event.to_string() }));
            match &event {
                // The dead process's iceoryx2 node holds publisher and
                // subscriber slots; free them before its restart opens new ones.
                Event::Exited { status, .. } if !status.success() => {
                    msg::cleanup_dead_nodes();
                }
                Event::CriticalFailure { service, reason } => {
                    failed = Some(format!("protective stop: horizon-{service} lost ({reason})"));
                    protective_stop = Some(json!({ "service": service, "reason": reason, "at_s": t_run }));
                }
                Event::GaveUp { service, reason } if failed.is_none() => {
                    failed = Some(format!("horizon-{service} stays down ({reason})"));
                }
                _ => {}
            }
        }
        if protective_stop.is_some() {
            stop_reason = "protective stop";
            break;
        }
        if failed.is_some() {
            stop_reason = "service failed";
            break;
        }
        if sup.all_down() {
            break;
        }
        if shutdown::requested() {
            stop_reason = "interrupted";
            break;
        }
        if now >= epoch {
            for line in faults::step(&mut injections, t_run, Instant::now(), &sup, &mut corrupter) {
                eprintln!("horizon run: {line}");
            }
        }
        if now > end_ns + 3_000_000_000 {
            stop_reason = "services overran the run";
            break;
        }
        if let Some(r) = relay.as_mut() {
            for line in r.poll() {
                eprintln!("horizon run: t = {t_run:5.2} s  {line}");
            }
        }
        if let Some((_, _, sub)) = &watch {
            if let (Some(s), _) = msg::drain_latest(sub) {
                let e = reach::distance(&s.q[..n], &goal);
                if let Some(since) = held.update(s.t, &s.q[..n], &s.qd[..n], &goal, &rest) {
                    if !args.no_early_stop && s.t - since > 0.5 && s.t < duration - 0.05 {
                        stop_reason = "goal held";
                        break;
                    }
                }
                if last_print.elapsed() > Duration::from_millis(500) {
                    last_print = Instant::now();
                    eprintln!(
                        "horizon run: t = {:5.2} s  goal error {:.3} rad{}",
                        s.t,
                        e,
                        if held.since.is_some() { "  (at goal)" } else { "" }
                    );
                }
            }
        }
    }
    // A protective stop lets the drive come to rest before the set stops:
    // the plant, alone now, brakes and locks its holding brake (within
    // horizon_plant_model::BRAKE_MAX_S); the report says when.
    if let (Some(ps), Some((_, _, sub))) = (protective_stop.as_mut(), &watch) {
        if ps["service"] != "plant" {
            let until = Instant::now() + Duration::from_secs_f64(horizon_plant_model::BRAKE_MAX_S + 1.0);
            let mut rest_at = None;
            while rest_at.is_none() && Instant::now() < until && sup.pid("plant").is_some() {
                std::thread::sleep(Duration::from_millis(5));
                if let (Some(s), _) = msg::drain_latest(sub) {
                    if (0..n).all(|i| s.qd[i] == 0.0) {
                        rest_at = Some(s.t);
                    }
                }
            }
            let at = ps["at_s"].as_f64().unwrap_or(0.0);
            ps["arm_at_rest_s"] = json!(rest_at);
            ps["rest_after_s"] = json!(rest_at.map(|t| (t - at).max(0.0)));
            eprintln!(
                "horizon run: protective stop: {}",
                match rest_at {
                    Some(t) => format!("arm at rest, brake locked at t = {t:.3} s"),
                    None => "the arm did not report rest".into(),
                }
            );
        }
    }
    let goal_statuses: Vec<Value> = relay.as_ref().map(|r| r.statuses().to_vec()).unwrap_or_default();
    drop(relay);
    drop(watch);
    drop(corrupter);
    faults::resume_all(&mut injections, &sup);
    sup.stop_all(Duration::from_secs(5));
    // Every service has stopped: the recorder has seen all it will, and its
    // iceoryx2 ports must be gone before the check for leftovers below.
    let record_counts = recorder.as_mut().map(|r| r.stop_receiving());
    let restarts: serde_json::Map<String, Value> =
        sup.restarts().into_iter().map(|(s, n)| (s.to_string(), json!(n))).collect();

    // Collect each service's one-line JSON summary (its last process's).
    let mut summaries = Summaries::default();
    for name in graph.services() {
        let text = std::fs::read_to_string(out.join(format!("{name}.stdout.log"))).unwrap_or_default();
        if !summaries.read(name, &text) && failed.is_none() && stop_reason != "interrupted" {
            failed = Some(format!("horizon-{name} printed no summary (see {}/{name}.stderr.log)", out.display()));
        }
    }
    // A `horizon goal` still waiting on this set, or a `horizon record`
    // recording it, leaves once it sees the set gone (each checks every
    // 100 ms); give it that time, so that its node and the services it
    // holds are not taken for ours.
    let clients_gone_by = Instant::now() + Duration::from_secs(2);
    while Instant::now() < clients_gone_by
        && msg::leftover_nodes(&names)
            .iter()
            .any(|(n, alive)| *alive && (n.starts_with("goal@") || n.starts_with("record@")))
    {
        std::thread::sleep(Duration::from_millis(20));
    }
    // The run must leave nothing behind in shared memory.
    let leftover: Vec<String> = msg::leftover_services(&names)
        .into_iter()
        .chain(msg::leftover_nodes(&names).into_iter().map(|(n, _)| n))
        .collect();
    if !leftover.is_empty() {
        msg::cleanup_dead_nodes();
    }

    let traj = read_trajectory(&out.join("plant").join("trajectory.csv"), n);
    let time_to_goal = goal_time(&traj, &goal);
    // The one-shot comparison solves now, with every service stopped, so it
    // never competes with the run for the cores.
    let effort = effort_report(&scenario, &goal, &traj, time_to_goal.is_some());
    let plant = summaries.plant.as_ref();
    let ctl = summaries.controller.as_ref();
    let planner = summaries.planner.as_ref();
    let obstacles = summaries.obstacles.as_ref();
    let ctl_loop = ctl.map(|c| &c.loop_stats);
    let floor_concurrent = ctl.and_then(|c| c.floor_concurrent.as_ref()).map(|f| &f.stats);
    let mut report = json!({
        "experiment": args.experiment.display().to_string(),
        "run_id": run_id,
        "stop": stop_reason,
        "error": failed,
        "duration_s": duration,
        "collisions": plant.map(|p| p.collisions),
        "collisions_at_rest": plant.map(|p| p.collisions_at_rest),
        "collision_samples": plant.map(|p| p.collision_samples),
        "min_clearance": plant.and_then(|p| p.min_clearance),
        "goal_reached": time_to_goal.is_some(),
        "time_to_goal": time_to_goal,
        "goal_deadline": scenario.task.duration,
        "goal_in_time": time_to_goal.map(|t| t <= scenario.task.duration),
        // Goals on plan/goal: the planner's counts (its last process's) and
        // every status it published, in order.
        "goals": {
            "received": planner.map(|p| p.goals.received),
            "accepted": planner.map(|p| p.goals.accepted),
            "refused": planner.map(|p| p.goals.refused),
            "reached": planner.map(|p| p.goals.reached),
            "superseded": planner.map(|p| p.goals.superseded),
            "failed": planner.map(|p| p.goals.failed),
            "statuses": goal_statuses,
        },
        "over_limit_commands": plant.map(|p| p.over_limit_commands),
        "rejected_commands": plant.map(|p| p.rejected_commands),
        "trajectory_rows": plant.map(|p| p.trajectory_rows),
        "trajectory_dropped_rows": plant.map(|p| p.trajectory_dropped_rows),
        "rejected_commands_by_reason": plant.map(|p| &p.rejected_commands_by_reason),
        "rejected_states": ctl.map(|c| &c.states_rejected),
        "latency_us": {
            "state_to_controller": percentiles(ctl.map(|c| &c.hop_state_us)),
            "torque_to_plant": percentiles(plant.map(|p| &p.hop_torque_us)),
            "horizon_to_controller": percentiles(ctl.map(|c| &c.hop_horizon_us)),
            "state_to_planner": percentiles(planner.map(|p| &p.hops.state_to_planner)),
            "obstacles_to_planner": percentiles(planner.map(|p| &p.hops.obstacles_to_planner)),
        },
        "controller": {
            "law": ctl.map(|c| &c.law),
            "lateness_us": percentiles(ctl_loop.map(|l| &l.lateness_us)),
            "compute_us": percentiles(ctl_loop.map(|l| &l.compute_us)),
            "ticks": ctl_loop.map(|l| l.ticks),
            "deadline_misses": ctl_loop.map(|l| l.deadline_misses),
            "skipped_ticks": ctl_loop.map(|l| l.skipped),
            "sleep_lateness_us": percentiles(ctl_loop.map(|l| &l.sleep_lateness_us)),
            "floor_lateness_us": percentiles(ctl.and_then(|c| c.floor.as_ref()).map(|f| &f.lateness_us)),
            "floor_concurrent_lateness_us": percentiles(floor_concurrent.map(|f| &f.lateness_us)),
            "floor_concurrent_sleep_lateness_us": percentiles(floor_concurrent.map(|f| &f.sleep_lateness_us)),
            "lateness_p99_ratio": lateness_ratios(ctl),
            "loop_heap_allocations": {
                "law": ctl.map(|c| c.law_allocations),
                "ipc": ctl.map(|c| c.ipc_allocations),
            },
            "loop_pool_allocations": ctl.map(|c| c.ipc_pool_allocations),
            "modes": ctl.map(|c| c.modes),
        },
        "planner": {
            "solve_us": percentiles(planner.map(|p| &p.solve_us)),
            "replans": planner.map(|p| p.replans),
            "replan_rate_hz": planner.map(|p| p.replan_rate_hz),
            "published": planner.map(|p| p.published),
            "preemptions": planner.map(|p| p.preemptions),
            "failed": planner.map(|p| p.failed),
            "escapes": planner.map(|p| p.escapes),
            "retries": planner.map(|p| p.retries),
            "relaxed": planner.map(|p| p.relaxed),
            "gains": planner.map(|p| p.gains),
            "gains_us": percentiles(planner.map(|p| &p.gains_us)),
            "gains_failed": planner.map(|p| p.gains_failed),
            "rejected_states": planner.map(|p| &p.rejected_states),
            "rejected_obstacle_sets": planner.map(|p| &p.rejected_obstacle_sets),
            "stale_world_skips": planner.map(|p| p.stale_world_skips),
            "stale_state_skips": planner.map(|p| p.stale_state_skips),
            "first_published_s": planner.and_then(|p| p.first_published_s),
        },
        "accepted_relaxed_horizons": ctl.map(|c| c.horizons.accepted_relaxed),
        "rejected_horizons": ctl.map(|c| c.horizons.rejected_total),
        "rejected_by_reason": ctl.map(|c| &c.horizons.rejected),
        "obstacle_sets_published": obstacles.map(|o| o.published),
        "silenced_publishes": {
            "plant": plant.map(|p| p.silenced_publishes),
            "obstacles": obstacles.map(|o| o.silenced_publishes),
            "planner": planner.map(|p| p.silenced_publishes),
            "controller": ctl.map(|c| c.silenced_publishes),
        },
        "rt": { "controller": ctl.map(|c| &c.rt), "plant": plant.map(|p| &p.rt) },
        "leftover_iceoryx2": leftover,
        "stalls": faults::stalls_report(&injections),
        "faults": faults::report(&injections, ctl, &supervision),
        "restarts": restarts,
        "protective_stop": protective_stop.unwrap_or(Value::Bool(false)),
        "supervision": supervision,
        // The controller's braking and holding, plus the drive's own
        // braking and locked time after the controller was lost.
        "braking_s": braking_s(ctl, plant),
        "max_torque_ratio": max_torque_ratio(&traj, &scenario.arm),
        // The planner's objective over its windows, as the planner gives it (when it does).
        "window_objective": planner.map(|p| &p.window_objective),
    });
    // The world: scripted, or from outside (`[obstacles] external = true`) and what the plant took of it.
    // (Outside the json! above: its macro recursion limit.)
    report["obstacles_external"] = json!(graph.external_obstacles());
    report["observed_world"] = json!(plant.and_then(|p| p.observed_world));
    if let (Value::Object(r), Value::Object(e)) = (&mut report, effort) {
        r.extend(e);
    }
    report["states_published"] = json!(plant.map(|p| p.states_published));
    if let (Some(rec), Some(counts)) = (recorder.take(), record_counts) {
        // What reached the writer, per topic (received less dropped).
        let recorded: serde_json::Map<String, Value> =
            counts.iter().map(|c| (c.topic.clone(), json!(c.received - c.dropped))).collect();
        report["recorded"] = Value::Object(recorded);
        report["recording_dropped"] = json!(counts.iter().map(|c| c.dropped).sum::<u64>());
        report["recording_missed"] = json!(counts.iter().map(|c| c.missed).sum::<u64>());
        let meta = vec![
            super::record::counts_metadata(&counts),
            crate::record::metadata("report", &[("json", report.to_string())]),
        ];
        match rec.finish(meta) {
            Ok(s) => {
                report["recording"] = json!(s.path.display().to_string());
                eprintln!(
                    "horizon run: recorded {} messages to {} ({} dropped, {} missed)",
                    s.written(),
                    s.path.display(),
                    s.dropped(),
                    s.missed()
                );
            }
            Err(e) => {
                report["recording"] = Value::Null;
                if failed.is_none() {
                    failed = Some(format!("--record: {e}"));
                }
            }
        }
    }

    if !scratch {
        let _ = std::fs::write(out.join("report.json"), format!("{report:#}\n"));
        if let Err(e) = plots::write(&out, &scenario, &traj, &report) {
            eprintln!("horizon run: plots: {e}");
        }
    } else {
        let _ = std::fs::remove_dir_all(&out);
    }
    if args.json {
        println!("{report}");
    } else {
        print_table(&report);
    }
    if let Some(e) = failed {
        return fail(exit::FAILED, e);
    }
    if !leftover.is_empty() {
        return fail(exit::FAILED, format!("iceoryx2 resources left behind: {leftover:?}"));
    }
    if stop_reason == "interrupted" {
        return fail(exit::FAILED, "interrupted");
    }
    exit::OK
}

fn print_table(r: &Value) {
    let f = |v: &Value| match v {
        Value::Null => "-".to_string(),
        Value::Number(x) => {
            let x = x.as_f64().unwrap_or(f64::NAN);
            if x.fract() == 0.0 && x.abs() < 1e12 {
                format!("{x:.0}")
            } else {
                format!("{x:.3}")
            }
        }
        other => other.to_string(),
    };
    let p = |v: &Value| {
        format!("p50 {:>9}  p99 {:>9}  p99.9 {:>9}  max {:>9}", f(&v["p50"]), f(&v["p99"]), f(&v["p999"]), f(&v["max"]))
    };
    println!("experiment        {}", r["experiment"].as_str().unwrap_or(""));
    println!("stopped           {}", r["stop"].as_str().unwrap_or(""));
    println!("collisions        {}", f(&r["collisions"]));
    println!("min clearance     {}", f(&r["min_clearance"]));
    println!(
        "goal reached      {} (at {} s; due {} s)",
        r["goal_reached"],
        f(&r["time_to_goal"]),
        f(&r["goal_deadline"])
    );
    let g = &r["goals"];
    println!(
        "goals (plan/goal) received {}, accepted {}, refused {}, reached {}, superseded {}, failed {}",
        f(&g["received"]),
        f(&g["accepted"]),
        f(&g["refused"]),
        f(&g["reached"]),
        f(&g["superseded"]),
        f(&g["failed"])
    );
    println!(
        "effort            executed {} N²m²s, one-shot {} (ratio {}) over {} s{}",
        f(&r["executed_effort"]),
        f(&r["oneshot_effort"]),
        f(&r["effort_ratio"]),
        f(&r["effort_interval_s"]),
        if r["oneshot_effort"].is_null() {
            format!("; one-shot {}", r["oneshot_status"].as_str().unwrap_or("?"))
        } else {
            String::new()
        }
    );
    for note in r["effort_notes"].as_array().into_iter().flatten() {
        println!("                  {}", note.as_str().unwrap_or(""));
    }
    let w = &r["window_objective"];
    if !w.is_null() {
        println!(
            "window objective  {} over {} plans: mean {}, last {} (each window's own cost, not comparable to effort)",
            w["objective"].as_str().unwrap_or("?"),
            f(&w["plans"]),
            f(&w["mean"]),
            f(&w["last"])
        );
    }
    println!("latency (µs)");
    for k in
        ["state_to_controller", "torque_to_plant", "horizon_to_controller", "state_to_planner", "obstacles_to_planner"]
    {
        println!("  {k:<22}{}", p(&r["latency_us"][k]));
    }
    println!("controller (µs)    law {}", r["controller"]["law"].as_str().unwrap_or("?"));
    println!("  {:<22}{}", "wake-up lateness", p(&r["controller"]["lateness_us"]));
    println!("  {:<22}{}", "floor before the run", p(&r["controller"]["floor_lateness_us"]));
    println!("  {:<22}{}", "floor, whole run", p(&r["controller"]["floor_concurrent_lateness_us"]));
    println!("  {:<22}{}", "bare nanosleep, run", p(&r["controller"]["floor_concurrent_sleep_lateness_us"]));
    println!(
        "  lateness p99 / floor p99: {} against the bare nanosleep, {} against the sleep + spin floor",
        f(&r["controller"]["lateness_p99_ratio"]["vs_bare_sleep"]),
        f(&r["controller"]["lateness_p99_ratio"]["vs_sleep_spin"])
    );
    println!("  {:<22}{}", "compute", p(&r["controller"]["compute_us"]));
    println!(
        "  deadline misses     {} of {} ticks",
        f(&r["controller"]["deadline_misses"]),
        f(&r["controller"]["ticks"])
    );
    println!(
        "  heap allocations in the loop: law {}, iceoryx2 {} (+{} from the real-time block pool)",
        f(&r["controller"]["loop_heap_allocations"]["law"]),
        f(&r["controller"]["loop_heap_allocations"]["ipc"]),
        f(&r["controller"]["loop_pool_allocations"])
    );
    println!("planner");
    println!("  {:<22}{}", "solve (µs)", p(&r["planner"]["solve_us"]));
    println!(
        "  replans {} ({} Hz), published {}, preemptions {}, failed {}, escapes {}, elastic retries {} ({} least-violating)",
        f(&r["planner"]["replans"]),
        f(&r["planner"]["replan_rate_hz"]),
        f(&r["planner"]["published"]),
        f(&r["planner"]["preemptions"]),
        f(&r["planner"]["failed"]),
        f(&r["planner"]["escapes"]),
        f(&r["planner"]["retries"]),
        f(&r["planner"]["relaxed"])
    );
    if r["planner"]["gains"] == true {
        println!(
            "  {:<22}{}  (failed {})",
            "LQR gains (µs)",
            p(&r["planner"]["gains_us"]),
            f(&r["planner"]["gains_failed"])
        );
    }
    println!(
        "rejected horizons {} {}; least-violating horizons run (clear of the obstacles) {}",
        f(&r["rejected_horizons"]),
        r["rejected_by_reason"],
        f(&r["accepted_relaxed_horizons"])
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn executed_effort_is_the_rectangle_rule_over_the_rows() {
        // Row 0 is the start (no torque applied yet); row k's torque was
        // applied over (t_{k-1}, t_k].
        let row = |t: f64, tau: [f64; 2]| (t, vec![0.0; 2], vec![0.0; 2], tau.to_vec());
        let traj = [row(0.0, [0.0, 0.0]), row(0.001, [3.0, 4.0]), row(0.003, [1.0, 0.0])];
        let (e, end) = executed_effort(&traj).unwrap();
        assert!((e - (25.0 * 0.001 + 1.0 * 0.002)).abs() < 1e-15, "{e}");
        assert_eq!(end, 0.003);
        assert!(executed_effort(&traj[..1]).is_none());
    }

    #[test]
    fn snake_case_names_statuses_like_solve() {
        use crate::commands::solve::snake_case;
        assert_eq!(snake_case("AlmostSolved"), "almost_solved");
        assert_eq!(snake_case("Solved"), "solved");
    }
}
