//! `horizon-controller`: the 1 kHz horizon-tracking controller as a service.
//!
//! Setup: load the experiment (for the arm), open the services, apply the
//! real-time settings (`--core`, `--priority`, `--lock-memory`: each reported,
//! none required), run the bare floor loop (`--floor-ticks`) to measure the
//! machine's own wake-up lateness, then the deadline loop. Each tick:
//!
//! 1. take the newest [`JointState`] and the newest [`Horizon`] without
//!    blocking (latest-value QoS, drained to the newest sample), recording
//!    each hop's receive − publish latency; a state for another joint
//!    count, with a NaN or infinity, stamped more than 1 ms in the future
//!    ([`horizon_control::FUTURE_TOLERANCE_NS`]) or older than
//!    `--state-timeout-ms` is not used (`states_rejected`, by reason), and a
//!    lying one does not end the `poll` wait for the plant's own state;
//! 2. offer a new horizon to the control law, which validates it (counting
//!    each rejection reason, `future_stamp` and `future_start` among them)
//!    against the measured state, with a fresh state only;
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
use horizon_control::{ControlLoop, Controller, ControllerConfig, Law, TimeBase};
use horizon_messages::{Horizon, JointState, TorqueCommand};
use horizon_rt::{
    first_deadline_on_grid, floor_loop, monotonic_ns, DeadlineLoop, FloorCompanion, KeepAwake, Latency, US,
};
use horizon_scenario::experiment;
use horizon_service::{real, whole, Choice, CommonArgs, Pacing, Schedule};

mod task;

use task::ControllerTask;

/// Counts heap allocations by phase of the tick: [`PHASE_IPC`] = iceoryx2
/// receive/publish, [`PHASE_LAW`] = the control law (0 = not counted).
#[global_allocator]
static GLOBAL: horizon_alloc_count::CountingAlloc = horizon_alloc_count::CountingAlloc;
pub(crate) const PHASE_IPC: usize = 1;
pub(crate) const PHASE_LAW: usize = 2;
pub(crate) use horizon_alloc_count::set_phase as phase;

/// `--time-base`: the clock a horizon's times are read in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum TimeBaseArg {
    /// The planner's clock is this host's (the planner on this machine).
    Clock,
    /// Read each horizon from the state it was planned from, on this
    /// host's clock (the planner on another machine: no shared clock).
    State,
}

/// `--law`: the tracking laws by their names in the experiment files.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum LawArg {
    /// Joint-space computed-torque PD.
    Joint,
    /// Workspace PD on the tip (thesis eq. 5.3).
    Workspace,
    /// The planner's time-varying LQR gains (joint PD for a horizon without).
    PlannedGains,
}

impl LawArg {
    fn law(self) -> Law {
        match self {
            LawArg::Joint => Law::Joint,
            LawArg::Workspace => Law::Workspace,
            LawArg::PlannedGains => Law::PlannedGains,
        }
    }
}

#[derive(Parser, Debug)]
#[command(
    name = "horizon-controller",
    about = "horizon's 1 kHz controller: track the newest valid horizon, else brake"
)]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
    /// Tick period (µs, 100-100000: 10 kHz to 10 Hz).
    #[arg(long, default_value_t = 1000, allow_hyphen_values = true, value_parser = whole::<u64>(100, 100_000, "a tick period in µs"))]
    period_us: u64,
    /// Tracking law: joint | workspace (thesis eq. 5.3) | planned-gains (the
    /// planner's time-varying LQR gains, τ = τ_plan + K·e; joint PD for a
    /// horizon without gains). Default: the experiment's `[controller] law`,
    /// else joint.
    #[arg(long, value_parser = Choice::<LawArg>::new())]
    law: Option<LawArg>,
    /// Joint-space PD gains (1/s², 1/s; each in [0, 1e6]).
    #[arg(long, default_value_t = 400.0, allow_hyphen_values = true, value_parser = real(0.0, false, 1e6, "a gain"))]
    kp: f64,
    #[arg(long, default_value_t = 40.0, allow_hyphen_values = true, value_parser = real(0.0, false, 1e6, "a gain"))]
    kd: f64,
    /// Validity of a horizon without `valid_until` (ms, in (0, 10000]); default: the experiment's control horizon.
    #[arg(long, allow_hyphen_values = true, value_parser = real(0.0, true, 10_000.0, "a validity in ms"))]
    validity_ms: Option<f64>,
    /// Far-state thresholds: max |q_plan(now) − q| (rad, in (0, 10]) and |q̇_plan(now) − q̇| (rad/s, in (0, 100]).
    #[arg(long, default_value_t = 0.15, allow_hyphen_values = true, value_parser = real(0.0, true, 10.0, "an angle in rad"))]
    max_q_error: f64,
    #[arg(long, default_value_t = 1.5, allow_hyphen_values = true, value_parser = real(0.0, true, 100.0, "a speed in rad/s"))]
    max_qd_error: f64,
    /// Braking rate (1/s, in (0, 1000]).
    #[arg(long, default_value_t = 10.0, allow_hyphen_values = true, value_parser = real(0.0, true, 1_000.0, "a braking rate in 1/s"))]
    brake_rate: f64,
    /// When the active plan runs out of validity, slow down along its
    /// remaining planned (collision-checked) path over this long instead of
    /// braking in place (ms, in [0, 10000]; shortened to fit the path left;
    /// 0: brake in place at once).
    #[arg(long, default_value_t = 250.0, allow_hyphen_values = true, value_parser = real(0.0, false, 10_000.0, "a duration in ms"))]
    path_stop_ms: f64,
    /// The clock a horizon's times are read in: `clock` (default), the
    /// planner's clock is this host's; `state`, the planner is on another
    /// host: a horizon starts at the run time of the state it was planned
    /// from, as this controller received it (horizon_control::time_base),
    /// so nothing is assumed about the other host's clock.
    #[arg(long, default_value = "clock", value_parser = Choice::<TimeBaseArg>::new())]
    time_base: TimeBaseArg,
    /// A joint state older than this counts as missing (ms, in (0, 10000]).
    #[arg(long, default_value_t = 5.0, allow_hyphen_values = true, value_parser = real(0.0, true, 10_000.0, "a timeout in ms"))]
    state_timeout_ms: f64,
    /// Tick schedule: `poll` (default): wake at the plant's publish time and
    /// busy-poll (≤ `--state-wait-us`) for the new state, then compute and
    /// publish at once; `legacy`: tick `--phase-us` after the plant and take
    /// whatever state is there.
    #[arg(long, default_value = "poll", value_parser = Choice::<Schedule>::new())]
    schedule: Schedule,
    /// Phase of the ticks after the plant's (µs) on the same grid; default 0
    /// with `poll` (the loop's spin margin already wakes it early), 250 with
    /// `legacy` (the state is read this long after the plant published it). 0-100000.
    #[arg(long, allow_hyphen_values = true, value_parser = whole::<u64>(0, 100_000, "a phase in µs"))]
    phase_us: Option<u64>,
    /// `poll` schedule: the longest busy-poll for a new state after the
    /// tick's deadline (µs; clamped to half the period). On timeout the tick
    /// runs on the previous state (`state_wait_timeouts`). 0-100000.
    #[arg(long, default_value_t = 200, allow_hyphen_values = true, value_parser = whole::<u64>(0, 100_000, "a wait in µs"))]
    state_wait_us: u64,
    /// Ticks of the bare floor loop before the run (0: none; at most 100000).
    #[arg(long, default_value_t = 1000, allow_hyphen_values = true, value_parser = whole::<u64>(0, 100_000, "a tick count"))]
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

fn main() {
    let start_ns = horizon_service::begin();
    let args = Args::parse();
    let c = &args.common;
    let setup = horizon_service::setup("controller", c, start_ns, experiment::load);
    let scenario = &setup.experiment;
    let law = match args.law {
        Some(l) => l.law(),
        None => Law::from_scenario(scenario.rhc.map(|r| r.controller.law).unwrap_or_default()),
    };
    let arm = scenario.arm.clone();
    let validity_s = args.validity_ms.map(|m| m * 1e-3).or(scenario.rhc.map(|r| r.control)).unwrap_or(0.3);
    let cfg = ControllerConfig {
        law,
        kp: args.kp,
        kd: args.kd,
        default_validity_ns: (validity_s * 1e9) as u64,
        max_q_error: args.max_q_error,
        max_qd_error: args.max_qd_error,
        brake_rate: args.brake_rate,
        path_stop_s: args.path_stop_ms * 1e-3,
        run_relaxed_plans: !args.no_relaxed_plans,
        ..ControllerConfig::default()
    };
    let state_timeout_ns = (args.state_timeout_ms * 1e6) as u64;
    let duration = setup.duration(c);
    let period_ns = args.period_us.max(10) * US;
    let phase_us = args.phase_us.unwrap_or(if args.schedule == Schedule::Poll { 0 } else { 250 });

    let ports = setup.connect();
    let (state_svc, state_sub) = ports.subscriber::<JointState>();
    let (horizon_svc, horizon_sub) = ports.subscriber::<Horizon>();
    let (torque_svc, torque_pub) = ports.publisher::<TorqueCommand>();

    let report = horizon_rt::apply(&c.rt_config());
    let floor = (args.floor_ticks > 0).then(|| floor_loop(period_ns, c.spin_us * US, args.floor_ticks));

    let runtime = setup.runtime(c, duration);
    let epoch = runtime.epoch_ns;
    let time_base = match args.time_base {
        TimeBaseArg::Clock => TimeBase::PlannerClock,
        TimeBaseArg::State => TimeBase::PlannedState,
    };
    let ctl = ControlLoop::new(Controller::new(arm, cfg), state_timeout_ns).with_epoch(epoch).with_time_base(time_base);
    let first = first_deadline_on_grid(epoch + phase_us * US, period_ns, monotonic_ns() + period_ns);
    let lp = DeadlineLoop::new(period_ns, c.spin_us * US, setup.policy, first);
    // From here on this thread's small allocations come from the static pool.
    horizon_alloc_count::use_pool(!args.heap_in_loop);
    let mut companion = if args.floor_companion {
        FloorCompanion::spawn(c.rt_config(), period_ns, c.spin_us * US, first + period_ns / 2)
            .map_err(|e| eprintln!("controller: floor companion not started: {e}"))
            .ok()
    } else {
        None
    };
    let floor_windows = companion.as_mut().and_then(|c| c.take_windows());
    let keep_awake = if args.keep_awake {
        KeepAwake::spawn(c.rt_config().core)
            .map_err(|e| eprintln!("controller: keep-awake thread not started: {e}"))
            .ok()
    } else {
        None
    };
    let task = ControllerTask {
        ctl,
        law,
        policy: setup.policy,
        schedule: args.schedule,
        phase_us,
        period_ns,
        epoch_ns: epoch,
        state_wait_ns: (args.state_wait_us * US).min(period_ns / 2),
        pool_in_loop: !args.heap_in_loop,
        floor,
        companion,
        floor_windows,
        floor_concurrent: None,
        keep_awake,
        keep_awake_grant: None,
        state: None,
        last_state_seq: 0,
        states_lost: 0,
        send_failures: 0,
        state_wait_timeouts: 0,
        allocations: [0; 4],
        hop_state: Latency::new("hop_state"),
        hop_horizon: Latency::new("hop_horizon"),
        e2e_horizon: Latency::new("e2e_horizon"),
        state_wait: Latency::new("state_wait"),
        pending: None,
        torque_pub,
        horizon_sub,
        state_sub,
        _torque_svc: torque_svc,
        _horizon_svc: horizon_svc,
        _state_svc: state_svc,
    };
    runtime.run(ports, task, Pacing::Deadlines(lp), report);
}
