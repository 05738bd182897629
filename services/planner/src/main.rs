//! `horizon-planner`: the receding-horizon planner service.
//!
//! Best effort, not pinned. It replans every `--period-ms` (default 10 ms)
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
//! Preemption: a watcher thread (its own iceoryx2 node) follows the obstacle
//! topic every millisecond; when the newest set makes the solve in flight
//! stale ([`horizon_receding::is_stale`]), it raises the solver's cancellation
//! flag and the main thread restarts from the fresh data. Counted.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use clap::Parser;
use horizon_arm::{ArmState, Joints, Point};
use horizon_messages::{self as msg, Header, Horizon, JointState, ObstacleSet, ServiceNames};
use horizon_receding::{is_stale, ObstacleEstimate, Plan, PlanOutcome, PlannerSettings, RecedingHorizon, TvLqr};
use horizon_rt::{cli, monotonic_ns, shutdown, Latency};
use horizon_scenario::TrackingLaw;
use horizon_world::experiment;
use serde_json::json;

#[derive(Parser, Debug)]
#[command(name = "horizon-planner", about = "horizon's receding-horizon planner: newest state + obstacles → horizon")]
struct Args {
    #[command(flatten)]
    common: cli::CommonArgs,
    /// Replan period (ms, in (0, 1000]); new obstacle data also triggers a replan.
    #[arg(long, default_value_t = 10.0, allow_hyphen_values = true, value_parser = cli::real(0.0, true, 1_000.0, "a replan period in ms"))]
    period_ms: f64,
    /// Wall-clock budget of one replan (ms): the solve, and the elastic retry
    /// in its last 30 % when the solve fails; in (0, 10000].
    #[arg(long, default_value_t = 50.0, allow_hyphen_values = true, value_parser = cli::real(0.0, true, 10_000.0, "a replan budget in ms"))]
    budget_ms: f64,
    /// Obstacle change (m, in [0, 10]) that makes a solve in flight stale.
    #[arg(long, default_value_t = 0.01, allow_hyphen_values = true, value_parser = cli::real(0.0, false, 10.0, "a distance in m"))]
    preempt_m: f64,
    /// Also compute time-varying LQR feedback gains for every plan (weights:
    /// the experiment's `[controller] lqr_q`, `lqr_qd`, `lqr_r`, `lqr_step`).
    /// On by default when the experiment's `[controller] law` is `planned-gains`.
    #[arg(long)]
    gains: bool,
}

fn fail(m: impl std::fmt::Display) -> ! {
    cli::fail("planner", m)
}

fn estimates(set: &ObstacleSet) -> Vec<ObstacleEstimate> {
    set.active()
        .iter()
        .map(|o| ObstacleEstimate { at: Point::new(o.x, o.y), velocity: Point::new(o.vx, o.vy), radius: o.radius })
        .collect()
}

/// What the watcher shares with the planning thread.
struct Shared {
    newest: Mutex<Option<ObstacleSet>>,
    /// The obstacle data (and its run time) the solve in flight started from.
    in_flight: Mutex<Option<(f64, Vec<ObstacleEstimate>)>>,
    cancel: AtomicBool,
    stop: AtomicBool,
    received: AtomicU64,
    hop_ns: Mutex<Latency>,
}

fn watcher(shared: Arc<Shared>, names: ServiceNames, prediction: f64, preempt_m: f64) {
    let ports = cli::Ports::new("planner-watch", &names);
    let (_svc, sub) = ports.subscriber::<ObstacleSet>();
    while !shared.stop.load(Ordering::Relaxed) && !shutdown::requested() {
        let (s, _) = msg::drain_latest(&sub);
        if let Some(s) = s {
            shared.hop_ns.lock().unwrap().record_since(s.header.publish_ns, monotonic_ns());
            let set = *s;
            shared.received.fetch_add(1, Ordering::Relaxed);
            if let Some((t_planned, planned)) = shared.in_flight.lock().unwrap().as_ref() {
                if is_stale(planned, &estimates(&set), set.t - t_planned, prediction, preempt_m) {
                    shared.cancel.store(true, Ordering::Relaxed);
                }
            }
            *shared.newest.lock().unwrap() = Some(set);
        }
        std::thread::sleep(Duration::from_millis(1));
    }
}

#[allow(clippy::too_many_arguments)]
fn publish(
    publ: &msg::iceoryx2::port::publisher::Publisher<msg::Ipc, Horizon, ()>,
    plan: &Plan,
    gains: Option<&TvLqr>,
    epoch: u64,
    control: f64,
    seq: u64,
    state: &JointState,
    obstacle_seq: u64,
) -> bool {
    let Ok(mut sample) = msg::loan_horizon(publ) else { return false };
    let h: &mut Horizon = sample.payload_mut();
    let t0_ns = epoch + (plan.t0 * 1e9) as u64;
    plan.write_horizon(h, state.n as usize, gains, t0_ns, (control * 1e9) as u64);
    h.header = Header::derived(seq, state.header.origin_ns);
    h.status = horizon_receding::status_code(plan.status);
    h.state_seq = state.header.seq;
    h.obstacle_seq = obstacle_seq;
    h.solve_ns = (plan.solve_time * 1e9) as u64;
    h.iterations = plan.iterations as u32;
    sample.send().is_ok()
}

fn main() {
    let start_ns = cli::begin();
    let args = Args::parse();
    let c = &args.common;
    let setup = cli::setup("planner", c, start_ns, experiment::load);
    let (names, scenario) = (&setup.names, &setup.experiment);
    let mut settings = PlannerSettings::from_scenario(scenario).unwrap_or_else(|e| fail(e));
    settings.budget = Duration::from_secs_f64(args.budget_ms * 1e-3);
    settings.preempt_distance = args.preempt_m;
    let control = scenario.rhc.map(|r| r.control).unwrap_or(settings.prediction / 2.0);
    let prediction = settings.prediction;
    let controller_section = scenario.rhc.map(|r| r.controller).unwrap_or_default();
    let with_gains = args.gains || controller_section.law == TrackingLaw::PlannedGains;
    let objective_name = settings.objective.name();
    // The whole-task guide is solved on a worker thread, never in a replan:
    // it takes 20 ms to a second, and the windows must keep coming.
    settings.guide_inline = false;
    let mut planner = RecedingHorizon::new(scenario, settings).unwrap_or_else(|e| fail(e));
    let (guide_tx, guide_rx) = std::sync::mpsc::channel::<horizon_receding::GuideRequest>();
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
    // The windows' own objective values (what each solve minimised), to set
    // beside the executed effort: (count, sum, min, max, last).
    let mut window = (0u64, 0.0f64, f64::INFINITY, f64::NEG_INFINITY, f64::NAN);
    let mut lqr = with_gains.then(|| TvLqr::new(&scenario.arm, controller_section.lqr, msg::MAX_NODES));
    let mut gains_time = Latency::new("gains");
    let mut gains_failed = 0u64;
    let n = scenario.arm.n();
    let duration = c.run_duration(scenario.run.map(|r| r.duration), scenario.task.duration + 1.0);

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
        hop_ns: Mutex::new(Latency::new("hop_obstacles")),
    });
    let watch = {
        let (shared, names) = (shared.clone(), names.clone());
        std::thread::spawn(move || watcher(shared, names, prediction, args.preempt_m))
    };

    let epoch = c.epoch(start_ns);
    let end_ns = epoch + (duration * 1e9) as u64;
    let period_ns = (args.period_ms * 1e6) as u64;
    let mut hop_state = Latency::new("hop_state");
    let mut solve = Latency::new("solve");
    let mut state: Option<JointState> = None;
    let mut seq = 0u64;
    let mut published = 0u64;
    let mut send_failures = 0u64;
    let mut last_obstacle_seq = 0u64;
    let mut next_ns = epoch;
    let mut exit = "duration";
    loop {
        if shutdown::requested() {
            exit = "signal";
            break;
        }
        let now = monotonic_ns();
        if now > end_ns {
            break;
        }
        let (s, _) = msg::drain_latest(&state_sub);
        if let Some(s) = s {
            hop_state.record_since(s.header.publish_ns, now);
            state = Some(*s);
        }
        let obstacles = *shared.newest.lock().unwrap();
        let new_obstacles = obstacles.map(|o| o.header.seq != last_obstacle_seq).unwrap_or(false);
        let (Some(st), Some(obs)) = (state, obstacles) else {
            std::thread::sleep(Duration::from_millis(1));
            continue;
        };
        if now < next_ns && !new_obstacles {
            std::thread::sleep(Duration::from_micros(500));
            continue;
        }
        if st.n as usize != n {
            fail(format!("joint state has {} joints, the experiment's arm {}", st.n, n));
        }
        next_ns = now + period_ns;
        last_obstacle_seq = obs.header.seq;
        let est = estimates(&obs);
        let arm_state = ArmState::new(
            Joints::from_fn(|i, _| if i < n { st.q[i] } else { 0.0 }),
            Joints::from_fn(|i, _| if i < n { st.qd[i] } else { 0.0 }),
        );
        // Obstacles were observed at obs.t; move the estimate to the state's time.
        let lag = st.t - obs.t;
        let est_now: Vec<ObstacleEstimate> =
            est.iter().map(|o| ObstacleEstimate { at: o.at + o.velocity * lag, ..*o }).collect();
        shared.cancel.store(false, Ordering::Relaxed);
        *shared.in_flight.lock().unwrap() = Some((st.t, est_now.clone()));
        while let Ok(g) = solved_rx.try_recv() {
            planner.set_guide(g);
        }
        let t_solve = monotonic_ns();
        let outcome = planner.plan(st.t, &arm_state, &est_now, &shared.cancel);
        if let Some(req) = planner.take_guide_request() {
            let _ = guide_tx.send(req);
        }
        *shared.in_flight.lock().unwrap() = None;
        solve.record(monotonic_ns() - t_solve);
        match outcome {
            PlanOutcome::Planned(plan) => {
                seq += 1;
                if plan.objective.is_finite() {
                    window = (
                        window.0 + 1,
                        window.1 + plan.objective,
                        window.2.min(plan.objective),
                        window.3.max(plan.objective),
                        plan.objective,
                    );
                }
                let gains = match lqr.as_mut() {
                    Some(g) => {
                        let t_gains = monotonic_ns();
                        let ok = g.compute(&plan.t, &plan.q, &plan.qd, &plan.tau).is_ok();
                        gains_time.record(monotonic_ns() - t_gains);
                        if !ok {
                            gains_failed += 1;
                        }
                        ok.then_some(&*g)
                    }
                    None => None,
                };
                if publish(&horizon_pub, &plan, gains, epoch, control, seq, &st, obs.header.seq) {
                    published += 1;
                } else {
                    send_failures += 1;
                }
            }
            // Restart at once from the fresh data.
            PlanOutcome::Preempted { .. } => next_ns = now,
            PlanOutcome::Failed { .. } => {}
        }
    }
    shared.stop.store(true, Ordering::Relaxed);
    let _ = watch.join();
    let stats = planner.stats();
    let (vars, cons) = planner.size();
    let run_s = monotonic_ns().saturating_sub(epoch) as f64 * 1e-9;
    let hop_obstacles = shared.hop_ns.lock().unwrap();
    let summary = json!({
        "service": "planner",
        "run_id": c.run_id,
        "exit": exit,
        "nlp": { "variables": vars, "constraints": cons },
        "replans": stats.replans,
        "planned": stats.planned,
        "published": published,
        "preemptions": stats.preempted,
        "failed": stats.failed,
        "escapes": stats.escapes,
        "retries": stats.retries,
        "relaxed": stats.relaxed,
        "cold_starts": stats.cold_starts,
        "primal_warm_starts": stats.primal_warm_starts,
        "rebuilds": stats.rebuilds,
        "guides": stats.guides,
        "guide_failed": stats.guide_failed,
        "reguides": stats.reguides,
        "send_failures": send_failures,
        "obstacle_sets_received": shared.received.load(Ordering::Relaxed),
        "replan_rate_hz": if run_s > 0.0 { stats.replans as f64 / run_s } else { 0.0 },
        "solve_us": solve.summary_us(),
        "window_objective": {
            "objective": objective_name,
            "plans": window.0,
            "mean": if window.0 > 0 { Some(window.1 / window.0 as f64) } else { None },
            "min": (window.0 > 0).then_some(window.2),
            "max": (window.0 > 0).then_some(window.3),
            "last": (window.0 > 0).then_some(window.4),
        },
        "gains": with_gains,
        "gains_us": gains_time.summary_us(),
        "gains_failed": gains_failed,
        "hops": { "state_to_planner": hop_state.summary_us(), "obstacles_to_planner": hop_obstacles.summary_us() },
        "rt": report.to_json(),
    });
    if let Some(dir) = &c.out {
        let _ = std::fs::create_dir_all(dir);
        let _ = horizon_rt::write_hlog(
            &dir.join("planner.hlog"),
            run_s,
            &[&solve, &gains_time, &hop_state, &hop_obstacles],
        );
    }
    drop(hop_obstacles);
    drop(horizon_pub);
    drop(state_sub);
    drop(horizon_svc);
    drop(state_svc);
    drop(ports);
    cli::emit_summary("planner", c.out.as_deref(), &summary);
}
