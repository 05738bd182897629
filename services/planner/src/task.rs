//! The planner's [`Task`] and what runs beside it: the obstacle watcher
//! (which preempts a stale solve), the horizon publisher, the summary.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, Sender};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use horizon_arm::{ArmState, Joints, Point};
use horizon_messages::{self as msg, Header, Horizon, JointState, ObstacleSet, ServiceNames};
use horizon_receding::inputs::{self, LieCounts};
use horizon_receding::{
    is_stale, GuideRequest, GuideSolution, ObstacleEstimate, Plan, PlanOutcome, RecedingHorizon, TvLqr,
};
use horizon_rt::{monotonic_ns, shutdown, Latency, LoopStats};
use horizon_service::summary::{NlpSize, PlannerHops, PlannerSummary, WindowObjective};
use horizon_service::{End, Factory, Ports, StatusWindow, Step, Task};

pub(crate) fn estimates(set: &ObstacleSet) -> Vec<ObstacleEstimate> {
    set.active()
        .iter()
        .map(|o| ObstacleEstimate { at: Point::new(o.x, o.y), velocity: Point::new(o.vx, o.vy), radius: o.radius })
        .collect()
}

/// Rejections by reason name, for the summary.
fn lie_map(c: &LieCounts) -> std::collections::BTreeMap<String, u64> {
    use horizon_receding::inputs::Lie;
    [Lie::WrongJoints, Lie::BadCount, Lie::NonFinite, Lie::FutureStamp]
        .into_iter()
        .map(|l| (l.name().to_string(), c.0[l as usize]))
        .collect()
}

/// What the watcher shares with the planning thread.
pub(crate) struct Shared {
    pub(crate) newest: Mutex<Option<ObstacleSet>>,
    /// The obstacle data (and its run time) the solve in flight started from.
    pub(crate) in_flight: Mutex<Option<(f64, Vec<ObstacleEstimate>)>>,
    pub(crate) cancel: AtomicBool,
    pub(crate) stop: AtomicBool,
    pub(crate) received: AtomicU64,
    /// Obstacle sets refused (`horizon_receding::inputs`), by reason.
    pub(crate) rejected: Mutex<LieCounts>,
    pub(crate) hop_ns: Mutex<Latency>,
}

pub(crate) fn watcher(shared: Arc<Shared>, names: ServiceNames, prediction: f64, preempt_m: f64) {
    let ports = Ports::new("planner-watch", &names);
    let (_svc, sub) = ports.subscriber::<ObstacleSet>();
    while !shared.stop.load(Ordering::Relaxed) && !shutdown::requested() {
        // Every set is judged (a lie is counted even when a sound set
        // follows it in the same drain); the newest sound one is used.
        let (s, _) = msg::drain_latest_kept(&sub, |o| {
            let now = monotonic_ns();
            shared.hop_ns.lock().unwrap().record_since(o.header.publish_ns, now);
            shared.received.fetch_add(1, Ordering::Relaxed);
            match inputs::check_obstacles(o, now) {
                Ok(()) => true,
                Err(lie) => {
                    shared.rejected.lock().unwrap().add(lie);
                    false
                }
            }
        });
        if let Some(s) = s {
            let set = *s;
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
pub(crate) fn publish(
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
pub(crate) struct PlannerTask {
    pub(crate) planner: RecedingHorizon,
    /// Goals from `plan/goal` and their statuses.
    pub(crate) goals: crate::goal::GoalPort,
    pub(crate) n: usize,
    pub(crate) epoch_ns: u64,
    pub(crate) period_ns: u64,
    pub(crate) control: f64,
    pub(crate) objective_name: String,
    pub(crate) shared: Arc<Shared>,
    pub(crate) watch: Option<std::thread::JoinHandle<()>>,
    pub(crate) guide_tx: Sender<GuideRequest>,
    pub(crate) solved_rx: Receiver<GuideSolution>,
    /// The windows' own objective values (what each solve minimised), to
    /// set beside the executed effort: (count, sum, min, max, last).
    pub(crate) window: (u64, f64, f64, f64, f64),
    pub(crate) lqr: Option<TvLqr>,
    pub(crate) gains_time: Latency,
    pub(crate) gains_failed: u64,
    pub(crate) hop_state: Latency,
    /// Taken from the watcher when it has stopped.
    pub(crate) hop_obstacles: Latency,
    pub(crate) solve: Latency,
    pub(crate) state: Option<JointState>,
    pub(crate) seq: u64,
    pub(crate) published: u64,
    pub(crate) send_failures: u64,
    pub(crate) last_obstacle_seq: u64,
    pub(crate) next_ns: u64,
    /// Joint states refused, by reason.
    pub(crate) rejected_states: LieCounts,
    /// Replan slots skipped because the newest obstacle data (the world) or
    /// the newest state was older than its timeout.
    pub(crate) stale_world_skips: u64,
    pub(crate) stale_state_skips: u64,
    /// Run time of this process's first published horizon (s).
    pub(crate) first_published_s: Option<f64>,
    // The ports before their services: dropped in this order.
    pub(crate) horizon_pub: msg::iceoryx2::port::publisher::Publisher<msg::Ipc, Horizon, ()>,
    pub(crate) state_sub: msg::iceoryx2::port::subscriber::Subscriber<msg::Ipc, JointState, ()>,
    pub(crate) _horizon_svc: Factory<Horizon>,
    pub(crate) _state_svc: Factory<JointState>,
}

impl Task for PlannerTask {
    type Summary = PlannerSummary;

    fn tick(&mut self, step: &Step) {
        let now = step.tick.woke_ns;
        let n = self.n;
        // Every state is judged; the newest sound one is planned from.
        let (hop, rejected) = (&mut self.hop_state, &mut self.rejected_states);
        let (s, _) = msg::drain_latest_kept(&self.state_sub, |s| {
            hop.record_since(s.header.publish_ns, now);
            match inputs::check_state(s, n, now) {
                Ok(()) => true,
                Err(lie) => {
                    rejected.add(lie);
                    false
                }
            }
        });
        if let Some(s) = s {
            self.state = Some(*s);
        }
        self.goals.poll(&mut self.planner, self.state.as_ref(), now);
        if !self.goals.ready(now) {
            std::thread::sleep(Duration::from_millis(1));
            return;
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
        self.next_ns = now + self.period_ns;
        self.last_obstacle_seq = obs.header.seq;
        // Never plan on a stale world or from a stale state: no horizon then,
        // and the controller brakes and holds once its horizon runs out.
        // Data published before the epoch is the world and the state as of
        // run time 0 (the sources publish one before they start ticking), so
        // its age counts from the epoch.
        let since = |publish_ns: u64| publish_ns.max(self.epoch_ns);
        if inputs::too_old(since(obs.header.publish_ns), now, inputs::WORLD_TIMEOUT_NS) {
            self.stale_world_skips += 1;
            return;
        }
        // By its publish stamp and by the run time it was measured at: a
        // plant waking from a stall publishes, freshly, the state of the
        // moment it froze, and a horizon planned from it starts in the past.
        let measured_ns = self.epoch_ns.saturating_add((st.t.max(0.0) * 1e9) as u64);
        if inputs::too_old(since(st.header.publish_ns), now, inputs::STATE_TIMEOUT_NS)
            || inputs::too_old(measured_ns, now, inputs::STATE_TIMEOUT_NS)
        {
            self.stale_state_skips += 1;
            return;
        }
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
                if !horizon_rt::silence::withhold()
                    && publish(
                        &self.horizon_pub,
                        &plan,
                        gains,
                        self.epoch_ns,
                        self.control,
                        self.seq,
                        &st,
                        obs.header.seq,
                    )
                {
                    self.published += 1;
                    if self.first_published_s.is_none() {
                        self.first_published_s = Some((monotonic_ns() as f64 - self.epoch_ns as f64) * 1e-9);
                    }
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
            silenced_publishes: horizon_rt::silence::withheld(),
            obstacle_sets_received: self.shared.received.load(Ordering::Relaxed),
            rejected_states: lie_map(&self.rejected_states),
            rejected_obstacle_sets: lie_map(&self.shared.rejected.lock().unwrap()),
            stale_world_skips: self.stale_world_skips,
            stale_state_skips: self.stale_state_skips,
            first_published_s: self.first_published_s,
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
            goals: self.goals.counts(),
            rt: end.rt.clone(),
        }
    }

    fn status(&mut self, w: &mut StatusWindow<'_>) {
        w.series(&mut self.solve);
        w.series(&mut self.hop_state);
        w.counters.published = self.published;
        w.counters.received = self.hop_state.count();
        w.counters.rejected = self.rejected_states.total();
    }

    fn histograms<'a>(&'a self, _stats: Option<&'a LoopStats>) -> Vec<&'a Latency> {
        vec![&self.solve, &self.gains_time, &self.hop_state, &self.hop_obstacles]
    }
}
