//! `horizon-planner`: the receding-horizon planner service.
//!
//! Best effort: no real-time priority (`ops/graph.toml` only pins it, to
//! core 0 beside the plant and the obstacle source), driven by the runtime
//! back to back ([`Pacing::Free`]), pacing itself. It replans every `--period-ms` (default 10 ms)
//! and whenever a new obstacle set arrives, from the newest joint state and
//! the newest obstacles (constant-velocity prediction), warm-started from the
//! previous horizon, and publishes a [`Horizon`] stamped with the state and
//! obstacle sequence numbers it was planned from.
//!
//! Feedback gains: with `[controller] law = "planned-gains"` in the experiment
//! (or `--gains`), each plan also gets time-varying LQR gains
//! ([`horizon_receding::TvLqr`]), computed after the solve into preallocated
//! buffers and sent with `HAS_GAINS`; their wall time is `gains_us` in the
//! summary (not part of `solve_us`). A plan whose gains fail is sent without.
//!
//! Goals from outside: goals on `plan/goal` are checked and, accepted,
//! become the task (module `goal`); the outcome per goal id goes out on
//! `plan/goal_status`. Until one arrives the planner aims at the file's
//! goal, or holds the start pose when the file has none.
//!
//! Preemption: a watcher thread (its own iceoryx2 node) follows the obstacle
//! topic every millisecond; when the newest set makes the solve in flight
//! stale ([`horizon_receding::is_stale`]), it raises the solver's cancellation
//! flag and the main thread restarts from the fresh data. Counted.

use std::sync::atomic::{AtomicBool, AtomicU64};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use clap::Parser;
use horizon_messages::{self as msg, Horizon, JointState};
use horizon_receding::{GuideRequest, PlannerSettings, RecedingHorizon, TvLqr};
use horizon_rt::Latency;
use horizon_scenario::experiment;
use horizon_scenario::TrackingLaw;
use horizon_service::{real, CommonArgs, Pacing};

mod goal;
mod task;

use task::{watcher, PlannerTask, Shared};

#[derive(Parser, Debug)]
#[command(name = "horizon-planner", about = "horizon's receding-horizon planner: newest state + obstacles → horizon")]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
    /// Replan period (ms, in (0, 1000]); new obstacle data also triggers a replan.
    #[arg(long, default_value_t = 10.0, allow_hyphen_values = true, value_parser = real(0.0, true, 1_000.0, "a replan period in ms"))]
    period_ms: f64,
    /// Wall-clock budget of one replan (ms): the solve, and the elastic retry
    /// in its last 30 % when the solve fails; in (0, 10000].
    #[arg(long, default_value_t = 50.0, allow_hyphen_values = true, value_parser = real(0.0, true, 10_000.0, "a replan budget in ms"))]
    budget_ms: f64,
    /// Obstacle change (m, in [0, 10]) that makes a solve in flight stale.
    #[arg(long, default_value_t = 0.01, allow_hyphen_values = true, value_parser = real(0.0, false, 10.0, "a distance in m"))]
    preempt_m: f64,
    /// Also compute time-varying LQR feedback gains for every plan (weights:
    /// the experiment's `[controller] lqr_q`, `lqr_qd`, `lqr_r`, `lqr_step`).
    /// On by default when the experiment's `[controller] law` is `planned-gains`.
    #[arg(long)]
    gains: bool,
}

pub(crate) fn fail(m: impl std::fmt::Display) -> ! {
    horizon_service::fail("planner", m)
}

fn main() {
    let start_ns = horizon_service::begin();
    let args = Args::parse();
    let c = &args.common;
    let setup = horizon_service::setup("planner", c, start_ns, experiment::load);
    let (names, scenario) = (&setup.names, &setup.experiment);
    let mut settings = PlannerSettings::from_scenario(scenario).unwrap_or_else(|e| fail(e));
    settings.budget = Duration::from_secs_f64(args.budget_ms * 1e-3);
    settings.preempt_distance = args.preempt_m;
    let control = scenario.rhc.map(|r| r.control).unwrap_or(settings.prediction / 2.0);
    let prediction = settings.prediction;
    let controller_section = scenario.rhc.map(|r| r.controller).unwrap_or_default();
    let with_gains = args.gains || controller_section.law == TrackingLaw::PlannedGains;
    let objective_name = settings.objective.name().to_string();
    // The whole-task guide is solved on a worker thread, never in a replan:
    // it takes 20 ms to a second, and the windows must keep coming.
    settings.guide_inline = false;
    let margin = settings.clearance_margin;
    // Without a goal in the file the planner holds the start pose until a
    // goal arrives on plan/goal.
    let planner = RecedingHorizon::holding(scenario, settings).unwrap_or_else(|e| fail(e));
    let (guide_tx, guide_rx) = std::sync::mpsc::channel::<GuideRequest>();
    let (solved_tx, solved_rx) = std::sync::mpsc::channel();
    std::thread::Builder::new()
        .name("guide".into())
        .spawn(move || {
            for req in guide_rx {
                if solved_tx.send(req.solve()).is_err() {
                    break;
                }
            }
        })
        .unwrap_or_else(|e| fail(format!("cannot start the guide thread: {e}")));
    let lqr = with_gains.then(|| TvLqr::new(&scenario.arm, controller_section.lqr, msg::MAX_NODES));
    let n = scenario.arm.n();
    let duration = setup.duration(c);

    let ports = setup.connect();
    let (state_svc, state_sub) = ports.subscriber::<JointState>();
    let (horizon_svc, horizon_pub) = ports.publisher::<Horizon>();
    let report = horizon_rt::apply(&c.rt_config());

    let shared = Arc::new(Shared {
        newest: Mutex::new(None),
        in_flight: Mutex::new(None),
        cancel: AtomicBool::new(false),
        stop: AtomicBool::new(false),
        received: AtomicU64::new(0),
        rejected: Mutex::new(Default::default()),
        hop_ns: Mutex::new(Latency::new("hop_obstacles")),
    });
    let watch = {
        let (shared, names) = (shared.clone(), names.clone());
        std::thread::spawn(move || watcher(shared, names, prediction, args.preempt_m))
    };

    let runtime = setup.runtime(c, duration);
    let goals = goal::GoalPort::new(&ports, scenario, margin, runtime.epoch_ns);
    let task = PlannerTask {
        planner,
        goals,
        n,
        epoch_ns: runtime.epoch_ns,
        period_ns: (args.period_ms * 1e6) as u64,
        control,
        objective_name,
        shared,
        watch: Some(watch),
        guide_tx,
        solved_rx,
        window: (0, 0.0, f64::INFINITY, f64::NEG_INFINITY, f64::NAN),
        lqr,
        gains_time: Latency::new("gains"),
        gains_failed: 0,
        hop_state: Latency::new("hop_state"),
        hop_obstacles: Latency::new("hop_obstacles"),
        solve: Latency::new("solve"),
        state: None,
        seq: 0,
        published: 0,
        send_failures: 0,
        last_obstacle_seq: 0,
        next_ns: runtime.epoch_ns,
        rejected_states: Default::default(),
        stale_world_skips: 0,
        stale_state_skips: 0,
        first_published_s: None,
        horizon_pub,
        state_sub,
        _horizon_svc: horizon_svc,
        _state_svc: state_svc,
    };
    runtime.run(ports, task, Pacing::Free, report);
}
