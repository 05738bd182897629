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
//! Preemption: a watcher thread (its own iceoryx2 node) follows the obstacle
//! topic every millisecond; when the newest set makes the solve in flight
//! stale ([`horizon_receding::is_stale`]), it raises the solver's cancellation
//! flag and the main thread restarts from the fresh data. Counted.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, Sender};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use clap::Parser;
use horizon_arm::{ArmState, Joints, Point};
use horizon_messages::{self as msg, Header, Horizon, JointState, ObstacleSet, ServiceNames};
use horizon_receding::{
    is_stale, GuideRequest, GuideSolution, ObstacleEstimate, Plan, PlanOutcome, PlannerSettings, RecedingHorizon, TvLqr,
};
use horizon_rt::{monotonic_ns, shutdown, Latency, LoopStats};
use horizon_scenario::TrackingLaw;
use horizon_service::summary::{NlpSize, PlannerHops, PlannerSummary, WindowObjective};
use horizon_service::{real, CommonArgs, End, Factory, Pacing, Ports, Step, Task};
use horizon_world::experiment;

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

fn fail(m: impl std::fmt::Display) -> ! {
    horizon_service::fail("planner", m)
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
    let ports = Ports::new("planner-watch", &names);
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

/// The planner's task: the receding-horizon planner, its guide worker,
/// its obstacle watcher and its ports.
struct PlannerTask {
    planner: RecedingHorizon,
    n: usize,
    epoch_ns: u64,
    period_ns: u64,
    control: f64,
    objective_name: String,
    shared: Arc<Shared>,
    watch: Option<std::thread::JoinHandle<()>>,
    guide_tx: Sender<GuideRequest>,
    solved_rx: Receiver<GuideSolution>,
    /// The windows' own objective values (what each solve minimised), to
    /// set beside the executed effort: (count, sum, min, max, last).
    window: (u64, f64, f64, f64, f64),
    lqr: Option<TvLqr>,
    gains_time: Latency,
    gains_failed: u64,
    hop_state: Latency,
    /// Taken from the watcher when it has stopped.
    hop_obstacles: Latency,
    solve: Latency,
    state: Option<JointState>,
    seq: u64,
    published: u64,
    send_failures: u64,
    last_obstacle_seq: u64,
    next_ns: u64,
    // The ports before their services: dropped in this order.
    horizon_pub: msg::iceoryx2::port::publisher::Publisher<msg::Ipc, Horizon, ()>,
    state_sub: msg::iceoryx2::port::subscriber::Subscriber<msg::Ipc, JointState, ()>,
    _horizon_svc: Factory<Horizon>,
    _state_svc: Factory<JointState>,
}

impl Task for PlannerTask {
    type Summary = PlannerSummary;

    fn tick(&mut self, step: &Step) {
        let now = step.tick.woke_ns;
        let n = self.n;
        let (s, _) = msg::drain_latest(&self.state_sub);
        if let Some(s) = s {
            self.hop_state.record_since(s.header.publish_ns, now);
            self.state = Some(*s);
        }
        let obstacles = *self.shared.newest.lock().unwrap();
        let new_obstacles = obstacles.map(|o| o.header.seq != self.last_obstacle_seq).unwrap_or(false);
        let (Some(st), Some(obs)) = (self.state, obstacles) else {
            std::thread::sleep(Duration::from_millis(1));
            return;
        };
        if now < self.next_ns && !new_obstacles {
            std::thread::sleep(Duration::from_micros(500));
            return;
        }
        if st.n as usize != n {
            fail(format!("joint state has {} joints, the experiment's arm {}", st.n, n));
        }
        self.next_ns = now + self.period_ns;
        self.last_obstacle_seq = obs.header.seq;
        let est = estimates(&obs);
        let arm_state = ArmState::new(
            Joints::from_fn(|i, _| if i < n { st.q[i] } else { 0.0 }),
            Joints::from_fn(|i, _| if i < n { st.qd[i] } else { 0.0 }),
        );
        // Obstacles were observed at obs.t; move the estimate to the state's time.
        let lag = st.t - obs.t;
        let est_now: Vec<ObstacleEstimate> =
            est.iter().map(|o| ObstacleEstimate { at: o.at + o.velocity * lag, ..*o }).collect();
        self.shared.cancel.store(false, Ordering::Relaxed);
        *self.shared.in_flight.lock().unwrap() = Some((st.t, est_now.clone()));
        while let Ok(g) = self.solved_rx.try_recv() {
            self.planner.set_guide(g);
        }
        let t_solve = monotonic_ns();
        let outcome = self.planner.plan(st.t, &arm_state, &est_now, &self.shared.cancel);
        if let Some(req) = self.planner.take_guide_request() {
            let _ = self.guide_tx.send(req);
        }
        *self.shared.in_flight.lock().unwrap() = None;
        self.solve.record(monotonic_ns() - t_solve);
        match outcome {
            PlanOutcome::Planned(plan) => {
                self.seq += 1;
                if plan.objective.is_finite() {
                    let w = self.window;
                    self.window = (
                        w.0 + 1,
                        w.1 + plan.objective,
                        w.2.min(plan.objective),
                        w.3.max(plan.objective),
                        plan.objective,
                    );
                }
                let gains = match self.lqr.as_mut() {
                    Some(g) => {
                        let t_gains = monotonic_ns();
                        let ok = g.compute(&plan.t, &plan.q, &plan.qd, &plan.tau).is_ok();
                        self.gains_time.record(monotonic_ns() - t_gains);
                        if !ok {
                            self.gains_failed += 1;
                        }
                        ok.then_some(&*g)
                    }
                    None => None,
                };
                if publish(&self.horizon_pub, &plan, gains, self.epoch_ns, self.control, self.seq, &st, obs.header.seq)
                {
                    self.published += 1;
                } else {
                    self.send_failures += 1;
                }
            }
            // Restart at once from the fresh data.
            PlanOutcome::Preempted { .. } => self.next_ns = now,
            PlanOutcome::Failed { .. } => {}
        }
    }

    fn stop(&mut self) {
        self.shared.stop.store(true, Ordering::Relaxed);
        if let Some(w) = self.watch.take() {
            let _ = w.join();
        }
        self.hop_obstacles = std::mem::replace(&mut *self.shared.hop_ns.lock().unwrap(), Latency::new("hop_obstacles"));
    }

    fn summary(&self, end: &End<'_>) -> PlannerSummary {
        let stats = self.planner.stats();
        let (vars, cons) = self.planner.size();
        let w = self.window;
        let planned = w.0 > 0;
        PlannerSummary {
            service: "planner".into(),
            run_id: end.run_id.into(),
            exit: end.exit,
            nlp: NlpSize { variables: vars as u64, constraints: cons as u64 },
            replans: stats.replans,
            planned: stats.planned,
            published: self.published,
            preemptions: stats.preempted,
            failed: stats.failed,
            escapes: stats.escapes,
            retries: stats.retries,
            relaxed: stats.relaxed,
            cold_starts: stats.cold_starts,
            primal_warm_starts: stats.primal_warm_starts,
            rebuilds: stats.rebuilds,
            guides: stats.guides,
            guide_failed: stats.guide_failed,
            reguides: stats.reguides,
            send_failures: self.send_failures,
            obstacle_sets_received: self.shared.received.load(Ordering::Relaxed),
            replan_rate_hz: if end.run_s > 0.0 { stats.replans as f64 / end.run_s } else { 0.0 },
            solve_us: self.solve.summary(),
            window_objective: WindowObjective {
                objective: self.objective_name.clone(),
                plans: w.0,
                mean: planned.then(|| w.1 / w.0 as f64),
                min: planned.then_some(w.2),
                max: planned.then_some(w.3),
                last: planned.then_some(w.4),
            },
            gains: self.lqr.is_some(),
            gains_us: self.gains_time.summary(),
            gains_failed: self.gains_failed,
            hops: PlannerHops {
                state_to_planner: self.hop_state.summary(),
                obstacles_to_planner: self.hop_obstacles.summary(),
            },
            rt: end.rt.clone(),
        }
    }

    fn histograms<'a>(&'a self, _stats: Option<&'a LoopStats>) -> Vec<&'a Latency> {
        vec![&self.solve, &self.gains_time, &self.hop_state, &self.hop_obstacles]
    }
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
    let planner = RecedingHorizon::new(scenario, settings).unwrap_or_else(|e| fail(e));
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
        hop_ns: Mutex::new(Latency::new("hop_obstacles")),
    });
    let watch = {
        let (shared, names) = (shared.clone(), names.clone());
        std::thread::spawn(move || watcher(shared, names, prediction, args.preempt_m))
    };

    let runtime = setup.runtime(c, duration);
    let task = PlannerTask {
        planner,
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
        horizon_pub,
        state_sub,
        _horizon_svc: horizon_svc,
        _state_svc: state_svc,
    };
    runtime.run(ports, task, Pacing::Free, report);
}
