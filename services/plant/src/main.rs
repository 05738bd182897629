//! `horizon-plant`: the simulated arm as a service.
//!
//! Every tick (1 kHz by default, absolute deadlines from the run's epoch) it
//! takes the newest [`TorqueCommand`] without blocking, applies it if it is
//! fresh (published less than `--torque-timeout-ms` ago; otherwise the
//! drive brakes and then locks its holding brake, see horizon-plant-model),
//! integrates one step (one more per skipped tick, so that simulated
//! time stays locked to the wall clock: run time t is published at about
//! epoch + t), publishes the [`JointState`] and
//! tracks the true clearance against the experiment's obstacles (with
//! `--external-obstacles`, against the newest set on world/obstacles: the
//! world is an outside publisher). At the end
//! of the run or on SIGINT/SIGTERM it prints one JSON line of counters and,
//! with `--out`, writes `trajectory.csv`, `plant.hlog` and `plant.json`.

use clap::Parser;
use horizon_arm::{ArmState, Joints};
use horizon_messages::{self as msg, JointState, ObstacleSet, TorqueCommand};
use horizon_plant_model::{Plant, PlantConfig, PlantLoop, TrajectoryWriter};
use horizon_rt::{first_deadline_on_grid, monotonic_ns, DeadlineLoop, Latency, US};
use horizon_scenario::experiment;
use horizon_service::{real, whole, Choice, CommonArgs, Pacing, Schedule};
use horizon_world::ObstacleScript;

mod task;

use task::PlantTask;

#[derive(Parser, Debug)]
#[command(name = "horizon-plant", about = "horizon's simulated arm: integrate, publish joint state, count collisions")]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
    /// Step period (µs, 100-100000: 10 kHz to 10 Hz).
    #[arg(long, default_value_t = 1000, allow_hyphen_values = true, value_parser = whole::<u64>(100, 100_000, "a step period in µs"))]
    period_us: u64,
    /// RK4 substeps per step (1-100).
    #[arg(long, default_value_t = 4, allow_hyphen_values = true, value_parser = whole::<usize>(1, 100, "a substep count"))]
    substeps: usize,
    /// A torque command older than this (ms, in (0, 10000]) is not applied: the drive brakes to rest and locks its holding brake.
    #[arg(long, default_value_t = 5.0, allow_hyphen_values = true, value_parser = real(0.0, true, 10_000.0, "a timeout in ms"))]
    torque_timeout_ms: f64,
    /// Extra scripted obstacles (circle:…, walk:…, point:…, cross:…, roam:…), also given to the obstacle service.
    #[arg(long = "obstacle")]
    obstacles: Vec<String>,
    /// Start state override: q1,q2,… (rad, each in [-100, 100]).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, value_parser = real(-100.0, false, 100.0, "a joint angle in rad"))]
    start_q: Option<Vec<f64>>,
    /// Tick schedule: `poll` (default): publish the state at the deadline,
    /// busy-poll for the controller's answer to it (≤ `--torque-wait-us`),
    /// then integrate the step with it; `legacy`: take the newest torque at
    /// the deadline, integrate, publish (the torque is a tick old).
    #[arg(long, default_value = "poll", value_parser = Choice::<Schedule>::new())]
    schedule: Schedule,
    /// `poll` schedule: the longest busy-poll for the torque answering the
    /// state just published (µs; clamped to half the period). On timeout the
    /// newest fresh torque is used (`torque_wait_timeouts`). 0-100000.
    #[arg(long, default_value_t = 300, allow_hyphen_values = true, value_parser = whole::<u64>(0, 100_000, "a wait in µs"))]
    torque_wait_us: u64,
    /// With --out, write no trajectory.csv (the summary and the histograms
    /// still go there): a long-running set (`horizon up`) would otherwise
    /// stream ~140 bytes a step to disk for as long as it runs.
    #[arg(long)]
    no_trajectory: bool,
    /// The set's world is an outside publisher on world/obstacles (graph
    /// `[obstacles] external = true`: no scripted obstacle source): judge
    /// collisions against the newest set observed there, not the script.
    #[arg(long)]
    external_obstacles: bool,
}

fn main() {
    let start_ns = horizon_service::begin();
    let args = Args::parse();
    let c = &args.common;
    let setup = horizon_service::setup("plant", c, start_ns, experiment::load);
    let scenario = &setup.experiment;
    let mut script = ObstacleScript::from_scenario(scenario);
    for spec in &args.obstacles {
        script.add_spec(spec).unwrap_or_else(|e| setup.fail(e));
    }
    let arm = scenario.arm.clone();
    let n = arm.n();
    let duration = setup.duration(c);
    let period_ns = args.period_us.max(10) * US;
    let dt = period_ns as f64 * 1e-9;
    let mut start = scenario.task.start;
    if let Some(q) = &args.start_q {
        if q.len() != n {
            setup.fail(format!("--start-q: expected {n} values, got {}", q.len()));
        }
        start = ArmState::new(Joints::from_fn(|i, _| q.get(i).copied().unwrap_or(0.0)), Joints::zeros());
    }
    let cfg = PlantConfig {
        dt,
        substeps: args.substeps.max(1),
        // With --out the trajectory is streamed to disk (bounded memory,
        // any length); without, nothing reads it: one row.
        record_capacity: 1,
        record_every: 1,
        ..PlantConfig::default()
    };
    let mut plant = Plant::new(arm, script, start, cfg);
    if args.external_obstacles {
        plant.observe_world();
    }
    let writer = c.out.as_ref().filter(|_| !args.no_trajectory).map(|dir| {
        let made = std::fs::create_dir_all(dir).and_then(|_| TrajectoryWriter::spawn(&dir.join("trajectory.csv"), n));
        match made {
            Ok((producer, writer)) => {
                plant.stream_to(producer);
                writer
            }
            Err(e) => setup.fail(format!("{}: cannot write the trajectory: {e}", dir.display())),
        }
    });

    let ports = setup.connect();
    let (state_svc, state_pub) = ports.publisher::<JointState>();
    let (torque_svc, torque_sub) = ports.subscriber::<TorqueCommand>();
    let world = args.external_obstacles.then(|| ports.subscriber::<ObstacleSet>());

    let report = horizon_rt::apply(&c.rt_config());
    let runtime = setup.runtime(c, duration);
    let epoch = runtime.epoch_ns;
    let mut sim = PlantLoop::new(plant, (args.torque_timeout_ms * 1e6) as u64, epoch, period_ns);
    // The state at run time 0, so that subscribers have one before the first tick.
    msg::publish(&state_pub, sim.next_state());
    // Tick k (k ≥ 1) at epoch + k·period integrates to run time k·period, so
    // the published run time matches the wall clock since the epoch.
    let first = first_deadline_on_grid(epoch + period_ns, period_ns, monotonic_ns());
    let lp = DeadlineLoop::new(period_ns, c.spin_us * US, setup.policy, first);
    let task = PlantTask {
        sim,
        schedule: args.schedule,
        torque_wait_ns: (args.torque_wait_us * US).min(period_ns / 2),
        late_ticks: (first - (epoch + period_ns)) / period_ns,
        hop_torque: Latency::new("hop_torque"),
        e2e: Latency::new("e2e_state_to_torque"),
        torque_wait: Latency::new("torque_wait"),
        torque_wait_timeouts: 0,
        torque_matched: 0,
        writer,
        trajectory_rows: 0,
        state_pub,
        torque_sub,
        world,
        _state_svc: state_svc,
        _torque_svc: torque_svc,
    };
    runtime.run(ports, task, Pacing::Deadlines(lp), report);
}
