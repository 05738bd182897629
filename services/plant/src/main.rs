//! `horizon-plant`: the simulated arm as a service.
//!
//! Every tick (1 kHz by default, absolute deadlines from the run's epoch) it
//! takes the newest [`TorqueCommand`] without blocking, applies it if it is
//! fresh (published less than `--torque-timeout-ms` ago; otherwise zero
//! torque), integrates one step (one more per skipped tick, so that simulated
//! time stays locked to the wall clock: run time t is published at about
//! epoch + t), publishes the [`JointState`] and
//! tracks the true clearance against the experiment's obstacles. At the end
//! of the run or on SIGINT/SIGTERM it prints one JSON line of counters and,
//! with `--out`, writes `trajectory.csv`, `plant.hlog` and `plant.json`.

use clap::Parser;
use horizon_arm::{ArmState, Joints};
use horizon_messages::{self as msg, JointState, TorqueCommand};
use horizon_plant_model::{Plant, PlantConfig, PlantLoop};
use horizon_rt::{first_deadline_on_grid, monotonic_ns, DeadlineLoop, Latency, LoopStats, US};
use horizon_service::summary::PlantSummary;
use horizon_service::{real, whole, Choice, CommonArgs, End, Factory, Pacing, Schedule, Step, Task};
use horizon_world::{experiment, ObstacleScript};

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
    /// A torque command older than this (ms, in (0, 10000]) is not applied (zero torque instead).
    #[arg(long, default_value_t = 5.0, allow_hyphen_values = true, value_parser = real(0.0, true, 10_000.0, "a timeout in ms"))]
    torque_timeout_ms: f64,
    /// Extra scripted obstacles (circle:…, walk:…, point:…), also given to the obstacle service.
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
}

/// The plant's task: the simulated arm's loop and its two ports.
struct PlantTask {
    sim: PlantLoop,
    schedule: Schedule,
    torque_wait_ns: u64,
    /// Ticks the first tick is late by (joining after epoch + period): the
    /// legacy schedule integrates them with it.
    late_ticks: u64,
    hop_torque: Latency,
    e2e: Latency,
    torque_wait: Latency,
    torque_wait_timeouts: u64,
    torque_matched: u64,
    // Ports before their services: dropped in this order.
    state_pub: msg::iceoryx2::port::publisher::Publisher<msg::Ipc, JointState, ()>,
    torque_sub: msg::iceoryx2::port::subscriber::Subscriber<msg::Ipc, TorqueCommand, ()>,
    _state_svc: Factory<JointState>,
    _torque_svc: Factory<TorqueCommand>,
}

impl Task for PlantTask {
    type Summary = PlantSummary;

    fn tick(&mut self, step: &Step) {
        let tick = &step.tick;
        match self.schedule {
            Schedule::Poll => {
                // 1. Catch up to run time k·period (first tick, skipped ticks,
                //    joining late) with the held torque.
                self.sim.catch_up(tick.deadline_ns, monotonic_ns);
                // 2. Publish the state of run time k·period at its deadline.
                msg::publish(&self.state_pub, self.sim.next_state());
                let published_ns = monotonic_ns();
                // 3. Busy-poll (bounded) for the torque computed from this state.
                let (sim, sub) = (&mut self.sim, &self.torque_sub);
                let (hop, e2e) = (&mut self.hop_torque, &mut self.e2e);
                let (hit, now) = horizon_rt::spin_poll(published_ns + self.torque_wait_ns, || {
                    let (sample, count) = msg::drain_latest(sub);
                    let s = sample?;
                    let now = monotonic_ns();
                    hop.record_since(s.header.publish_ns, now);
                    e2e.record_since(s.header.origin_ns, now);
                    sim.receive(&s, count).then_some(())
                });
                self.torque_wait.record(now.saturating_sub(published_ns));
                if hit.is_some() {
                    self.torque_matched += 1;
                } else {
                    self.torque_wait_timeouts += 1;
                }
                // 4. Integrate the step k·period → (k+1)·period with it (or
                //    with the newest fresh torque on a timeout).
                self.sim.step(now);
            }
            Schedule::Legacy => {
                let (sample, count) = msg::drain_latest(&self.torque_sub);
                let now = monotonic_ns();
                if let Some(s) = sample {
                    self.hop_torque.record_since(s.header.publish_ns, now);
                    self.e2e.record_since(s.header.origin_ns, now);
                    self.sim.receive(&s, count);
                }
                // Skipped ticks are integrated too (same held torque, same
                // step), so simulated time stays locked to the wall clock.
                let pending = step.skipped + std::mem::take(&mut self.late_ticks);
                self.sim.step_ticks(now, pending + 1);
                msg::publish(&self.state_pub, self.sim.next_state());
            }
        }
    }

    fn summary(&self, end: &End<'_>) -> PlantSummary {
        let plant = &self.sim.plant;
        let st = plant.stats;
        let n = plant.arm().n();
        PlantSummary {
            service: "plant".into(),
            run_id: end.run_id.into(),
            exit: end.exit,
            sim_time: plant.time(),
            loop_stats: end.stats.map(LoopStats::summary).unwrap_or_default(),
            states_published: self.sim.seq(),
            torque_received: self.sim.torque_received,
            commanded_steps: st.commanded_steps,
            zero_torque_steps: st.zero_torque_steps,
            over_limit_commands: st.over_limit_commands,
            max_torque_ratio: st.max_torque_ratio,
            collisions: st.collisions,
            collision_samples: st.collision_samples,
            min_clearance: st.min_clearance.is_finite().then_some(st.min_clearance),
            min_clearance_t: st.min_clearance_t,
            limit_violations: st.limit_violations,
            diverged: st.diverged,
            final_q: plant.state().q.as_slice()[..n].to_vec(),
            final_qd: plant.state().qd.as_slice()[..n].to_vec(),
            hop_torque_us: self.hop_torque.summary(),
            schedule: self.schedule.name().into(),
            torque_wait_timeouts: self.torque_wait_timeouts,
            torque_matched: self.torque_matched,
            torque_wait_us: self.torque_wait.summary(),
            e2e_state_to_torque_us: self.e2e.summary(),
            rt: end.rt.clone(),
        }
    }

    fn histograms<'a>(&'a self, stats: Option<&'a LoopStats>) -> Vec<&'a Latency> {
        let mut h: Vec<&Latency> = stats.map(|s| vec![&s.lateness, &s.compute]).unwrap_or_default();
        h.extend([&self.hop_torque, &self.e2e, &self.torque_wait]);
        h
    }

    fn write_files(&self, dir: &std::path::Path) {
        if let Err(e) = self.sim.plant.write_csv(&dir.join("trajectory.csv")) {
            eprintln!("horizon-plant: trajectory.csv: {e}");
        }
    }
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
    let steps = (duration / dt).ceil() as usize + 16;
    let cfg =
        PlantConfig { dt, substeps: args.substeps.max(1), record_capacity: steps.min(2_000_000), record_every: 1 };
    let plant = Plant::new(arm, script, start, cfg);

    let ports = setup.connect();
    let (state_svc, state_pub) = ports.publisher::<JointState>();
    let (torque_svc, torque_sub) = ports.subscriber::<TorqueCommand>();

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
        state_pub,
        torque_sub,
        _state_svc: state_svc,
        _torque_svc: torque_svc,
    };
    runtime.run(ports, task, Pacing::Deadlines(lp), report);
}
