//! `horizon-controller`: the 1 kHz horizon-tracking controller as a service.
//!
//! Setup: load the experiment (for the arm), open the services, apply the
//! real-time settings (`--core`, `--priority`, `--lock-memory`: each reported,
//! none required), run the bare floor loop (`--floor-ticks`) to measure the
//! machine's own wake-up lateness, then the deadline loop. Each tick:
//!
//! 1. take the newest [`JointState`] and the newest [`Horizon`] without
//!    blocking (latest-value QoS, drained to the newest sample), recording
//!    each hop's receive − publish latency;
//! 2. offer a new horizon to the control law, which validates it (counting
//!    each rejection reason) against the measured state;
//! 3. compute the torque (tracking, braking or holding; gravity compensation
//!    only if no fresh state) and publish it as a [`TorqueCommand`].
//!
//! A counting global allocator is armed for the ticks after the first ten,
//! by phase: `law_allocations` counts heap allocations of the control law
//! (validation, interpolation, computed torque: expected 0) and
//! `ipc_allocations` those of the iceoryx2 calls (receive: none). iceoryx2
//! 0.10 boxes one small reference count per loaned sample; the loop thread
//! serves such small allocations from horizon-alloc-count's static block
//! pool (lock-free, no system call, memory locked before the loop), counted
//! as `ipc_pool_allocations` — expect one per published command and 0 heap
//! allocations (`--heap-in-loop` turns the pool off to compare). At the end
//! of the run or on SIGINT/SIGTERM the service prints one JSON line of
//! counters and percentiles.

use clap::Parser;
use horizon_arm::Joints;
use horizon_control::{Controller, ControllerConfig, Law, Reject};
use horizon_messages::{self as msg, Header, Horizon, JointState, TorqueCommand};
use horizon_rt::{cli, first_deadline_on_grid, floor_loop, monotonic_ns, shutdown, DeadlineLoop, Latency, US};
use horizon_world::experiment;
use serde_json::{json, Map, Value};

/// Counts heap allocations by phase of the tick: [`PHASE_IPC`] = iceoryx2
/// receive/publish, [`PHASE_LAW`] = the control law (0 = not counted).
#[global_allocator]
static GLOBAL: horizon_alloc_count::CountingAlloc = horizon_alloc_count::CountingAlloc;
const PHASE_IPC: usize = 1;
const PHASE_LAW: usize = 2;
use horizon_alloc_count::set_phase as phase;

#[derive(Parser, Debug)]
#[command(
    name = "horizon-controller",
    about = "horizon's 1 kHz controller: track the newest valid horizon, else brake"
)]
struct Args {
    #[command(flatten)]
    common: cli::CommonArgs,
    /// Tick period (µs, 100-100000: 10 kHz to 10 Hz).
    #[arg(long, default_value_t = 1000, allow_hyphen_values = true, value_parser = cli::whole::<u64>(100, 100_000, "a tick period in µs"))]
    period_us: u64,
    /// Tracking law: joint | workspace (thesis eq. 5.3) | planned-gains (the
    /// planner's time-varying LQR gains, τ = τ_plan + K·e; joint PD for a
    /// horizon without gains). Default: the experiment's `[controller] law`,
    /// else joint.
    #[arg(long)]
    law: Option<String>,
    /// Joint-space PD gains (1/s², 1/s; each in [0, 1e6]).
    #[arg(long, default_value_t = 400.0, allow_hyphen_values = true, value_parser = cli::real(0.0, false, 1e6, "a gain"))]
    kp: f64,
    #[arg(long, default_value_t = 40.0, allow_hyphen_values = true, value_parser = cli::real(0.0, false, 1e6, "a gain"))]
    kd: f64,
    /// Validity of a horizon without `valid_until` (ms, in (0, 10000]); default: the experiment's control horizon.
    #[arg(long, allow_hyphen_values = true, value_parser = cli::real(0.0, true, 10_000.0, "a validity in ms"))]
    validity_ms: Option<f64>,
    /// Far-state thresholds: max |q_plan(now) − q| (rad, in (0, 10]) and |q̇_plan(now) − q̇| (rad/s, in (0, 100]).
    #[arg(long, default_value_t = 0.15, allow_hyphen_values = true, value_parser = cli::real(0.0, true, 10.0, "an angle in rad"))]
    max_q_error: f64,
    #[arg(long, default_value_t = 1.5, allow_hyphen_values = true, value_parser = cli::real(0.0, true, 100.0, "a speed in rad/s"))]
    max_qd_error: f64,
    /// Braking rate (1/s, in (0, 1000]).
    #[arg(long, default_value_t = 10.0, allow_hyphen_values = true, value_parser = cli::real(0.0, true, 1_000.0, "a braking rate in 1/s"))]
    brake_rate: f64,
    /// A joint state older than this counts as missing (ms, in (0, 10000]).
    #[arg(long, default_value_t = 5.0, allow_hyphen_values = true, value_parser = cli::real(0.0, true, 10_000.0, "a timeout in ms"))]
    state_timeout_ms: f64,
    /// Tick schedule: `poll` (default): wake at the plant's publish time and
    /// busy-poll (≤ `--state-wait-us`) for the new state, then compute and
    /// publish at once; `legacy`: tick `--phase-us` after the plant and take
    /// whatever state is there.
    #[arg(long, default_value = "poll")]
    schedule: String,
    /// Phase of the ticks after the plant's (µs) on the same grid; default 0
    /// with `poll` (the loop's spin margin already wakes it early), 250 with
    /// `legacy` (the state is read this long after the plant published it). 0-100000.
    #[arg(long, allow_hyphen_values = true, value_parser = cli::whole::<u64>(0, 100_000, "a phase in µs"))]
    phase_us: Option<u64>,
    /// `poll` schedule: the longest busy-poll for a new state after the
    /// tick's deadline (µs; clamped to half the period). On timeout the tick
    /// runs on the previous state (`state_wait_timeouts`). 0-100000.
    #[arg(long, default_value_t = 200, allow_hyphen_values = true, value_parser = cli::whole::<u64>(0, 100_000, "a wait in µs"))]
    state_wait_us: u64,
    /// Ticks of the bare floor loop before the run (0: none; at most 100000).
    #[arg(long, default_value_t = 1000, allow_hyphen_values = true, value_parser = cli::whole::<u64>(0, 100_000, "a tick count"))]
    floor_ticks: u64,
    /// Run only horizons solved as posed: brake instead of executing a
    /// least-violating (elastic) plan, even one the planner found clear of
    /// the obstacles themselves (it cuts into the planner's safety margin).
    #[arg(long)]
    no_relaxed_plans: bool,
    /// Do not run the floor companion: by default a bare floor loop runs
    /// beside the control loop for the whole run (same core and priority,
    /// deadlines half a period apart), the fair floor to compare the
    /// controller's lateness with.
    #[arg(long = "no-floor-companion", action = clap::ArgAction::SetFalse)]
    floor_companion: bool,
    /// Experimental: keep the controller's core from idling with a
    /// SCHED_IDLE busy thread pinned to it (horizon_rt::KeepAwake). On a VM
    /// an idle vCPU halts and its next wake-up waits for the host, which is
    /// where the millisecond lateness tails come from (single runs: p99
    /// 0.1 µs instead of 0.2-1.6 ms). Burns the rest of the core, and under
    /// sustained use a host with a CPU quota throttles the whole VM for it
    /// (p99 10-15 ms, ticks lost): off by default.
    #[arg(long)]
    keep_awake: bool,
    /// Serve the loop's small allocations (iceoryx2's per-loan reference
    /// count) from the heap instead of the real-time block pool.
    #[arg(long)]
    heap_in_loop: bool,
}

fn fail(m: String) -> ! {
    cli::fail("controller", m)
}

fn main() {
    let start_ns = cli::begin();
    let args = Args::parse();
    let c = &args.common;
    let setup = cli::setup("controller", c, start_ns, experiment::load);
    let (policy, scenario) = (setup.policy, &setup.experiment);
    let law = match &args.law {
        Some(name) => Law::from_name(name)
            .unwrap_or_else(|| fail(format!("--law: expected joint, workspace or planned-gains, got {name:?}"))),
        None => Law::from_scenario(scenario.rhc.map(|r| r.controller.law).unwrap_or_default()),
    };
    let arm = scenario.arm.clone();
    let n = arm.n();
    let validity_s = args.validity_ms.map(|m| m * 1e-3).or(scenario.rhc.map(|r| r.control)).unwrap_or(0.3);
    let cfg = ControllerConfig {
        law,
        kp: args.kp,
        kd: args.kd,
        default_validity_ns: (validity_s * 1e9) as u64,
        max_q_error: args.max_q_error,
        max_qd_error: args.max_qd_error,
        brake_rate: args.brake_rate,
        run_relaxed_plans: !args.no_relaxed_plans,
        ..ControllerConfig::default()
    };
    let mut ctl = Controller::new(arm, cfg);
    let duration = c.run_duration(scenario.run.map(|r| r.duration), scenario.task.duration + 1.0);
    let period_ns = args.period_us.max(10) * US;
    let state_timeout_ns = (args.state_timeout_ms * 1e6) as u64;
    let poll_schedule = match args.schedule.as_str() {
        "poll" => true,
        "legacy" => false,
        other => fail(format!("--schedule: expected poll or legacy, got {other:?}")),
    };
    let phase_us = args.phase_us.unwrap_or(if poll_schedule { 0 } else { 250 });
    let state_wait_ns = (args.state_wait_us * US).min(period_ns / 2);

    let ports = setup.connect();
    let (state_svc, state_sub) = ports.subscriber::<JointState>();
    let (horizon_svc, horizon_sub) = ports.subscriber::<Horizon>();
    let (torque_svc, torque_pub) = ports.publisher::<TorqueCommand>();

    let report = horizon_rt::apply(&c.rt_config());
    let floor = if args.floor_ticks > 0 { Some(floor_loop(period_ns, c.spin_us * US, args.floor_ticks)) } else { None };

    let epoch = c.epoch(start_ns);
    let end_ns = epoch + (duration * 1e9) as u64;
    let mut hop_state = Latency::new("hop_state");
    let mut hop_horizon = Latency::new("hop_horizon");
    let mut e2e_horizon = Latency::new("e2e_horizon");
    let mut state: Option<JointState> = None;
    let mut horizons_without_state = 0u64;
    let mut pending = None;
    let mut seq = 0u64;
    let mut send_failures = 0u64;
    let mut state_wait = Latency::new("state_wait");
    let mut state_wait_timeouts = 0u64;
    let mut last_state_seq = 0u64;
    let first = first_deadline_on_grid(epoch + phase_us * US, period_ns, monotonic_ns() + period_ns);
    let mut lp = DeadlineLoop::new(period_ns, c.spin_us * US, policy, first);
    // From here on this thread's small allocations come from the static pool.
    horizon_alloc_count::use_pool(!args.heap_in_loop);
    let companion = if args.floor_companion {
        match horizon_rt::FloorCompanion::spawn(c.rt_config(), period_ns, c.spin_us * US, first + period_ns / 2) {
            Ok(f) => Some(f),
            Err(e) => {
                eprintln!("controller: floor companion not started: {e}");
                None
            }
        }
    } else {
        None
    };
    let keep_awake = if args.keep_awake {
        match horizon_rt::KeepAwake::spawn(c.rt_config().core) {
            Ok(k) => Some(k),
            Err(e) => {
                eprintln!("controller: keep-awake thread not started: {e}");
                None
            }
        }
    } else {
        None
    };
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
        let counting = lp.stats.ticks >= 10;
        if counting {
            phase(PHASE_IPC);
        }
        let now = if poll_schedule {
            // Busy-poll (bounded) for the state the plant publishes at this
            // deadline; on a timeout, tick on the previous state. Only a state
            // published in the last half period ends the wait: an unseen
            // older one (the plant's previous state, late past the previous
            // window) is taken but the wait goes on, else the loop would stay
            // a tick behind the plant for good once a state came late.
            let this_tick_ns = tick.deadline_ns.saturating_sub(period_ns / 2);
            let (got, now) = horizon_rt::spin_poll(tick.woke_ns + state_wait_ns, || {
                let (s, _) = msg::drain_latest(&state_sub);
                let s = s?;
                // The state published before the epoch (start-up, kept by the
                // service's history) is not a hop of the running loop.
                if s.header.publish_ns >= epoch {
                    hop_state.record_since(s.header.publish_ns, monotonic_ns());
                }
                let new = s.header.seq > last_state_seq;
                if new {
                    last_state_seq = s.header.seq;
                }
                state = Some(*s);
                (new && s.header.publish_ns >= this_tick_ns).then_some(s.header.seq)
            });
            state_wait.record(now.saturating_sub(tick.woke_ns));
            if got.is_none() {
                state_wait_timeouts += 1;
            }
            now
        } else {
            let (s, _) = msg::drain_latest(&state_sub);
            let now = monotonic_ns();
            if let Some(s) = s {
                if s.header.publish_ns >= epoch {
                    hop_state.record_since(s.header.publish_ns, now);
                }
                last_state_seq = s.header.seq;
                state = Some(*s);
            }
            now
        };
        let fresh =
            state.as_ref().filter(|s| now.saturating_sub(s.header.publish_ns) <= state_timeout_ns && s.n as usize == n);
        let (q, qd) = match fresh {
            Some(s) => (Joints::from_fn(|i, _| s.q[i]), Joints::from_fn(|i, _| s.qd[i])),
            None => (Joints::zeros(), Joints::zeros()),
        };
        let (h, _) = msg::drain_latest(&horizon_sub);
        if let Some(h) = h {
            hop_horizon.record_since(h.header.publish_ns, now);
            e2e_horizon.record_since(h.header.origin_ns, now);
            // Kept (zero-copy) until it can be checked against a fresh state;
            // a newer horizon replaces it.
            pending = Some(h);
        }
        if counting {
            phase(PHASE_LAW);
        }
        if fresh.is_some() {
            if let Some(h) = pending.take() {
                let _ = ctl.offer(&h, &q, &qd, now);
            }
        } else if pending.is_some() {
            horizons_without_state += 1;
        }
        let out = if fresh.is_some() {
            ctl.tick(&q, &qd, now)
        } else {
            let last_q = state.as_ref().map(|s| Joints::from_fn(|i, _| s.q[i]));
            ctl.no_state(last_q.as_ref())
        };
        if counting {
            phase(PHASE_IPC);
        }
        seq += 1;
        let (state_seq, origin) = match fresh {
            Some(s) => (s.header.seq, s.header.origin_ns),
            None => (0, now),
        };
        let mut cmd = TorqueCommand {
            header: Header::default(),
            n: n as u32,
            mode: out.mode,
            state_seq,
            horizon_seq: out.horizon_seq,
            seen_horizon_seq: ctl.seen_seq(),
            tau: [0.0; msg::MAX_JOINTS],
        };
        for i in 0..n {
            cmd.tau[i] = out.tau[i];
        }
        cmd.header = Header::derived(seq, origin);
        if !msg::publish(&torque_pub, cmd) {
            send_failures += 1;
        }
        phase(0);
        lp.finish(&tick);
    }
    phase(0);
    let floor_concurrent = companion.and_then(|f| f.stop());
    let keep_awake = keep_awake.and_then(|k| k.stop());
    let law_allocations = horizon_alloc_count::phase_total(PHASE_LAW);
    let ipc_allocations = horizon_alloc_count::phase_total(PHASE_IPC);
    let ipc_pool_allocations = horizon_alloc_count::pool_phase_total(PHASE_IPC);
    let law_pool_allocations = horizon_alloc_count::pool_phase_total(PHASE_LAW);
    horizon_alloc_count::use_pool(false);
    let counted_ticks = lp.stats.ticks.saturating_sub(10);
    let run_s = monotonic_ns().saturating_sub(epoch) as f64 * 1e-9;

    let k = ctl.counters;
    let mut rejected = Map::new();
    for r in Reject::ALL {
        rejected.insert(r.name().into(), json!(k.rejected(r)));
    }
    let summary = json!({
        "service": "controller",
        "run_id": c.run_id,
        "exit": exit,
        "law": law.name(),
        "overrun_policy": policy.name(),
        "loop": lp.stats.to_json(),
        "floor": floor.as_ref().map(|f| f.to_json()).unwrap_or(Value::Null),
        "floor_concurrent": floor_concurrent.as_ref().map(|(f, rt)| {
            let mut j = f.to_json();
            j["rt"] = rt.to_json();
            j
        }).unwrap_or(Value::Null),
        "keep_awake": keep_awake.as_ref().map(|g| g.to_json()).unwrap_or(Value::Null),
        "law_allocations": law_allocations,
        "ipc_allocations": ipc_allocations,
        "ipc_pool_allocations": ipc_pool_allocations,
        "law_pool_allocations": law_pool_allocations,
        "pool_in_loop": !args.heap_in_loop,
        "counted_ticks": counted_ticks,
        "torque_published": seq,
        "send_failures": send_failures,
        "horizons": {
            "offered": k.offered,
            "accepted": k.accepted,
            "accepted_relaxed": k.accepted_relaxed,
            "expired": k.expired,
            "rejected_total": k.rejected_total(),
            "rejected": rejected,
            "ticks_waiting_for_state": horizons_without_state,
        },
        "modes": {
            "tracking": k.tracking_ticks,
            "gains": k.gains_ticks,
            "braking": k.braking_ticks,
            "holding": k.holding_ticks,
            "no_state": k.no_state_ticks,
            "saturated": k.saturated_ticks,
        },
        "hop_state_us": hop_state.summary_us(),
        "schedule": args.schedule,
        "phase_us": phase_us,
        "state_wait_timeouts": state_wait_timeouts,
        "state_wait_us": state_wait.summary_us(),
        "hop_horizon_us": hop_horizon.summary_us(),
        "e2e_horizon_us": e2e_horizon.summary_us(),
        "rt": report.to_json(),
    });
    if let Some(dir) = &c.out {
        let _ = std::fs::create_dir_all(dir);
        let mut hists: Vec<&Latency> = vec![
            &lp.stats.lateness,
            &lp.stats.sleep_lateness,
            &lp.stats.compute,
            &hop_state,
            &hop_horizon,
            &e2e_horizon,
            &state_wait,
        ];
        if let Some(f) = &floor {
            hists.push(&f.lateness);
            hists.push(&f.sleep_lateness);
        }
        if let Some((f, _)) = &floor_concurrent {
            hists.push(&f.lateness);
            hists.push(&f.sleep_lateness);
        }
        let _ = horizon_rt::write_hlog(&dir.join("controller.hlog"), run_s, &hists);
    }
    drop(pending);
    drop(torque_pub);
    drop(horizon_sub);
    drop(state_sub);
    drop(torque_svc);
    drop(horizon_svc);
    drop(state_svc);
    drop(ports);
    cli::emit_summary("controller", c.out.as_deref(), &summary);
}
