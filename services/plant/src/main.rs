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
use horizon_messages::{self as msg, Header, JointState, TorqueCommand, MAX_JOINTS};
use horizon_plant_model::{Plant, PlantConfig};
use horizon_rt::{cli, first_deadline_on_grid, monotonic_ns, shutdown, DeadlineLoop, Latency, US};
use horizon_world::{experiment, ObstacleScript};
use serde_json::json;

#[derive(Parser, Debug)]
#[command(name = "horizon-plant", about = "horizon's simulated arm: integrate, publish joint state, count collisions")]
struct Args {
    #[command(flatten)]
    common: cli::CommonArgs,
    /// Step period (µs, 100-100000: 10 kHz to 10 Hz).
    #[arg(long, default_value_t = 1000, allow_hyphen_values = true, value_parser = cli::whole::<u64>(100, 100_000, "a step period in µs"))]
    period_us: u64,
    /// RK4 substeps per step (1-100).
    #[arg(long, default_value_t = 4, allow_hyphen_values = true, value_parser = cli::whole::<usize>(1, 100, "a substep count"))]
    substeps: usize,
    /// A torque command older than this (ms, in (0, 10000]) is not applied (zero torque instead).
    #[arg(long, default_value_t = 5.0, allow_hyphen_values = true, value_parser = cli::real(0.0, true, 10_000.0, "a timeout in ms"))]
    torque_timeout_ms: f64,
    /// Extra scripted obstacles (circle:…, walk:…, point:…), also given to the obstacle service.
    #[arg(long = "obstacle")]
    obstacles: Vec<String>,
    /// Start state override: q1,q2,… (rad, each in [-100, 100]).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, value_parser = cli::real(-100.0, false, 100.0, "a joint angle in rad"))]
    start_q: Option<Vec<f64>>,
    /// Tick schedule: `poll` (default): publish the state at the deadline,
    /// busy-poll for the controller's answer to it (≤ `--torque-wait-us`),
    /// then integrate the step with it; `legacy`: take the newest torque at
    /// the deadline, integrate, publish (the torque is a tick old).
    #[arg(long, default_value = "poll")]
    schedule: String,
    /// `poll` schedule: the longest busy-poll for the torque answering the
    /// state just published (µs; clamped to half the period). On timeout the
    /// newest fresh torque is used (`torque_wait_timeouts`). 0-100000.
    #[arg(long, default_value_t = 300, allow_hyphen_values = true, value_parser = cli::whole::<u64>(0, 100_000, "a wait in µs"))]
    torque_wait_us: u64,
}

fn fail(m: String) -> ! {
    cli::fail("plant", m)
}

/// The torque to integrate with: the newest command if it is fresh (published
/// ≤ `timeout_ns` before `now`) and for this arm, else none (zero torque);
/// with its seq (0: none).
#[inline]
fn held_torque(latest: &Option<TorqueCommand>, now: u64, timeout_ns: u64, n: usize) -> (Option<Joints>, u64) {
    match latest.as_ref().filter(|t| now.saturating_sub(t.header.publish_ns) <= timeout_ns && t.n as usize == n) {
        Some(t) => (Some(Joints::from_fn(|i, _| if i < n { t.tau[i] } else { 0.0 })), t.header.seq),
        None => (None, 0),
    }
}

fn main() {
    let start_ns = cli::begin();
    let args = Args::parse();
    let c = &args.common;
    let setup = cli::setup("plant", c, start_ns, experiment::load);
    let (policy, scenario) = (setup.policy, &setup.experiment);
    let mut script = ObstacleScript::from_scenario(scenario);
    for spec in &args.obstacles {
        script.add_spec(spec).unwrap_or_else(|e| fail(e.to_string()));
    }
    let arm = scenario.arm.clone();
    let n = arm.n();
    let duration = c.run_duration(scenario.run.map(|r| r.duration), scenario.task.duration + 1.0);
    let period_ns = args.period_us.max(10) * US;
    let dt = period_ns as f64 * 1e-9;
    let mut start = scenario.task.start;
    if let Some(q) = &args.start_q {
        if q.len() != n {
            fail(format!("--start-q: expected {n} values, got {}", q.len()));
        }
        start = ArmState::new(Joints::from_fn(|i, _| q.get(i).copied().unwrap_or(0.0)), Joints::zeros());
    }
    let poll_schedule = match args.schedule.as_str() {
        "poll" => true,
        "legacy" => false,
        other => fail(format!("--schedule: expected poll or legacy, got {other:?}")),
    };
    let torque_wait_ns = (args.torque_wait_us * US).min(period_ns / 2);
    let steps = (duration / dt).ceil() as usize + 16;
    let cfg =
        PlantConfig { dt, substeps: args.substeps.max(1), record_capacity: steps.min(2_000_000), record_every: 1 };
    let mut plant = Plant::new(arm, script, start, cfg);

    let ports = setup.connect();
    let (state_svc, state_pub) = ports.publisher::<JointState>();
    let (torque_svc, torque_sub) = ports.subscriber::<TorqueCommand>();

    let report = horizon_rt::apply(&c.rt_config());
    let epoch = c.epoch(start_ns);
    let end_ns = epoch + (duration * 1e9) as u64;
    let timeout_ns = (args.torque_timeout_ms * 1e6) as u64;

    let mut hop_torque = Latency::new("hop_torque");
    let mut e2e = Latency::new("e2e_state_to_torque");
    let mut seq = 0u64;
    let state_msg = |plant: &Plant, seq: u64, applied_seq: u64| {
        let s = plant.state();
        let mut m = JointState {
            header: Header::source(seq),
            n: n as u32,
            t: plant.time(),
            applied_torque_seq: applied_seq,
            ..Default::default()
        };
        for i in 0..n.min(MAX_JOINTS) {
            m.q[i] = s.q[i];
            m.qd[i] = s.qd[i];
            m.tau[i] = plant.applied_torque()[i];
        }
        m
    };
    // The state at run time 0, so that subscribers have one before the first tick.
    seq += 1;
    msg::publish(&state_pub, state_msg(&plant, seq, 0));

    let mut latest: Option<TorqueCommand> = None;
    let mut torque_received = 0u64;
    let mut torque_wait_timeouts = 0u64;
    let mut torque_matched = 0u64;
    let mut torque_wait = Latency::new("torque_wait");
    let mut applied_seq = 0u64;
    // Steps integrated so far (`poll` schedule): the state published at the
    // deadline epoch + k·period must describe run time k·period.
    let mut steps_done = 0u64;
    // Tick k (k ≥ 1) at epoch + k·period integrates to run time k·period, so
    // the published run time matches the wall clock since the epoch.
    let first = first_deadline_on_grid(epoch + period_ns, period_ns, monotonic_ns());
    let mut lp = DeadlineLoop::new(period_ns, c.spin_us * US, policy, first);
    // Joining late (first tick after the epoch + period): catch the simulation up.
    let mut pending_skipped = (first - (epoch + period_ns)) / period_ns;
    let mut exit = "duration";
    loop {
        let tick = lp.wait();
        if shutdown::requested() {
            exit = "signal";
            break;
        }
        if tick.deadline_ns > end_ns {
            break;
        }
        if poll_schedule {
            // 1. Catch up to run time k·period (first tick, skipped ticks,
            //    joining late) with the held torque, as the legacy schedule does.
            let k = (tick.deadline_ns - epoch) / period_ns;
            if steps_done < k {
                let now = monotonic_ns();
                let (tau, a) = held_torque(&latest, now, timeout_ns, n);
                while steps_done < k {
                    plant.step(tau.as_ref(), dt);
                    steps_done += 1;
                }
                applied_seq = a;
            }
            // 2. Publish the state of run time k·period at its deadline.
            seq += 1;
            msg::publish(&state_pub, state_msg(&plant, seq, applied_seq));
            let published_ns = monotonic_ns();
            // 3. Busy-poll (bounded) for the torque computed from this state.
            let want = seq;
            let (hit, now) = horizon_rt::spin_poll(published_ns + torque_wait_ns, || {
                let (sample, count) = msg::drain_latest(&torque_sub);
                let s = sample?;
                let now = monotonic_ns();
                torque_received += count as u64;
                hop_torque.record_since(s.header.publish_ns, now);
                e2e.record_since(s.header.origin_ns, now);
                let matched = s.state_seq == want;
                latest = Some(*s);
                matched.then_some(())
            });
            torque_wait.record(now.saturating_sub(published_ns));
            if hit.is_some() {
                torque_matched += 1;
            } else {
                torque_wait_timeouts += 1;
            }
            // 4. Integrate the step k·period → (k+1)·period with it (or with
            //    the newest fresh torque on a timeout).
            let (tau, a) = held_torque(&latest, now, timeout_ns, n);
            plant.step(tau.as_ref(), dt);
            steps_done += 1;
            applied_seq = a;
        } else {
            let (sample, count) = msg::drain_latest(&torque_sub);
            let now = monotonic_ns();
            if let Some(s) = sample {
                torque_received += count as u64;
                hop_torque.record_since(s.header.publish_ns, now);
                e2e.record_since(s.header.origin_ns, now);
                latest = Some(*s);
            }
            let (tau, a) = held_torque(&latest, now, timeout_ns, n);
            applied_seq = a;
            // Skipped ticks are integrated too (same held torque, same step), so
            // simulated time stays locked to the wall clock.
            for _ in 0..=pending_skipped {
                plant.step(tau.as_ref(), dt);
            }
            seq += 1;
            msg::publish(&state_pub, state_msg(&plant, seq, applied_seq));
        }
        pending_skipped = lp.finish(&tick);
    }
    let run_s = (monotonic_ns().saturating_sub(epoch)) as f64 * 1e-9;

    let st = plant.stats;
    let fin = |x: f64| if x.is_finite() { json!(x) } else { json!(null) };
    let summary = json!({
        "service": "plant",
        "run_id": c.run_id,
        "exit": exit,
        "sim_time": plant.time(),
        "loop": lp.stats.to_json(),
        "states_published": seq,
        "torque_received": torque_received,
        "commanded_steps": st.commanded_steps,
        "zero_torque_steps": st.zero_torque_steps,
        "over_limit_commands": st.over_limit_commands,
        "max_torque_ratio": st.max_torque_ratio,
        "collisions": st.collisions,
        "collision_samples": st.collision_samples,
        "min_clearance": fin(st.min_clearance),
        "min_clearance_t": st.min_clearance_t,
        "limit_violations": st.limit_violations,
        "diverged": st.diverged,
        "final_q": plant.state().q.as_slice()[..n].to_vec(),
        "final_qd": plant.state().qd.as_slice()[..n].to_vec(),
        "hop_torque_us": hop_torque.summary_us(),
        "schedule": args.schedule,
        "torque_wait_timeouts": torque_wait_timeouts,
        "torque_matched": torque_matched,
        "torque_wait_us": torque_wait.summary_us(),
        "e2e_state_to_torque_us": e2e.summary_us(),
        "rt": report.to_json(),
    });
    if let Some(dir) = &c.out {
        let _ = std::fs::create_dir_all(dir);
        if let Err(e) = plant.write_csv(&dir.join("trajectory.csv")) {
            eprintln!("horizon-plant: trajectory.csv: {e}");
        }
        let _ = horizon_rt::write_hlog(
            &dir.join("plant.hlog"),
            run_s,
            &[&lp.stats.lateness, &lp.stats.compute, &hop_torque, &e2e, &torque_wait],
        );
    }
    // Ports and node go before the summary, so a collector that waits for the
    // line finds the run's services already gone.
    drop(torque_sub);
    drop(state_pub);
    drop(torque_svc);
    drop(state_svc);
    drop(ports);
    cli::emit_summary("plant", c.out.as_deref(), &summary);
}
