//! The plant's [`Task`]: its tick under the `poll` and `legacy` schedules
//! (the ports here, the simulation in [`PlantLoop`]), its summary and its
//! files.

use horizon_messages::{self as msg, JointState, ObstacleSet, TorqueCommand};
use horizon_plant_model::{PlantLoop, TrueWorld};
use horizon_rt::{monotonic_ns, Latency, LoopStats};
use horizon_service::summary::{ObservedWorld, PlantSummary};
use horizon_service::{End, Factory, Schedule, StatusWindow, Step, Task};

/// The plant's task: the simulated arm's loop and its two ports.
pub(crate) struct PlantTask {
    pub(crate) sim: PlantLoop,
    pub(crate) schedule: Schedule,
    pub(crate) torque_wait_ns: u64,
    /// Ticks the first tick is late by (joining after epoch + period): the
    /// legacy schedule integrates them with it.
    pub(crate) late_ticks: u64,
    pub(crate) hop_torque: Latency,
    pub(crate) e2e: Latency,
    pub(crate) torque_wait: Latency,
    pub(crate) torque_wait_timeouts: u64,
    pub(crate) torque_matched: u64,
    /// The trajectory's writer when it is streamed to `--out` (finished in `stop`).
    pub(crate) writer: Option<horizon_plant_model::TrajectoryWriter>,
    /// Rows the writer wrote (or, kept in memory, the rows recorded).
    pub(crate) trajectory_rows: u64,
    // Ports before their services: dropped in this order.
    pub(crate) state_pub: msg::iceoryx2::port::publisher::Publisher<msg::Ipc, JointState, ()>,
    pub(crate) torque_sub: msg::iceoryx2::port::subscriber::Subscriber<msg::Ipc, TorqueCommand, ()>,
    /// With an external world: the obstacle sets the true clearance is judged against.
    pub(crate) world:
        Option<(Factory<ObstacleSet>, msg::iceoryx2::port::subscriber::Subscriber<msg::Ipc, ObstacleSet, ()>)>,
    pub(crate) _state_svc: Factory<JointState>,
    pub(crate) _torque_svc: Factory<TorqueCommand>,
}

impl Task for PlantTask {
    type Summary = PlantSummary;

    fn tick(&mut self, step: &Step) {
        let tick = &step.tick;
        if let Some((_, sub)) = &self.world {
            // Every set is judged (a lie is counted, never taken); the
            // newest sound one is the world. No allocation.
            let plant = &mut self.sim.plant;
            msg::drain_each(sub, |set| {
                plant.observe(set);
            });
        }
        match self.schedule {
            Schedule::Poll => {
                // 1. Catch up to run time k·period (first tick, skipped ticks,
                //    joining late) with the held torque.
                self.sim.catch_up(tick.deadline_ns, monotonic_ns);
                // 2. Publish the state of run time k·period at its deadline.
                let state = self.sim.next_state();
                if !horizon_rt::silence::withhold() {
                    msg::publish(&self.state_pub, state);
                }
                let published_ns = monotonic_ns();
                // 3. Busy-poll (bounded) for the torque computed from this state.
                let (sim, sub) = (&mut self.sim, &self.torque_sub);
                let (hop, e2e) = (&mut self.hop_torque, &mut self.e2e);
                let (hit, now) = horizon_rt::spin_poll(published_ns + self.torque_wait_ns, || {
                    // Every command is judged (a lie is counted even if a
                    // sound one follows it in the same drain).
                    let mut answered = false;
                    let mut now = 0;
                    let count = msg::drain_each(sub, |s| {
                        now = monotonic_ns();
                        hop.record_since(s.header.publish_ns, now);
                        e2e.record_since(s.header.origin_ns, now);
                        answered |= sim.receive(s, 1, now);
                    });
                    (count > 0 && answered).then_some(())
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
                let now = monotonic_ns();
                let (sim, hop, e2e) = (&mut self.sim, &mut self.hop_torque, &mut self.e2e);
                msg::drain_each(&self.torque_sub, |s| {
                    hop.record_since(s.header.publish_ns, now);
                    e2e.record_since(s.header.origin_ns, now);
                    sim.receive(s, 1, now);
                });
                // Skipped ticks are integrated too (same held torque, same
                // step), so simulated time stays locked to the wall clock.
                let pending = step.skipped + std::mem::take(&mut self.late_ticks);
                self.sim.step_ticks(now, pending + 1);
                let state = self.sim.next_state();
                if !horizon_rt::silence::withhold() {
                    msg::publish(&self.state_pub, state);
                }
            }
        }
    }

    fn stop(&mut self) {
        if let Some(w) = self.writer.take() {
            match w.finish() {
                Ok(rows) => self.trajectory_rows = rows,
                Err(e) => eprintln!("horizon-plant: trajectory.csv: {e}"),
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
            silenced_publishes: horizon_rt::silence::withheld(),
            states_published: self.sim.seq(),
            torque_received: self.sim.torque_received,
            commanded_steps: st.commanded_steps,
            trajectory_rows: if plant.is_streaming() { self.trajectory_rows } else { plant.record().len() as u64 },
            trajectory_dropped_rows: st.dropped_rows,
            zero_torque_steps: st.zero_torque_steps,
            brake_steps: st.brake_steps,
            locked_steps: st.locked_steps,
            brake_locks: st.brake_locks,
            rejected_commands: st.rejected_commands,
            rejected_commands_by_reason: self
                .sim
                .rejected_by_reason()
                .iter()
                .map(|(reason, count)| (reason.to_string(), *count))
                .collect(),
            over_limit_commands: st.over_limit_commands,
            max_torque_ratio: st.max_torque_ratio,
            collisions: st.collisions,
            collisions_at_rest: st.collisions_at_rest,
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
            observed_world: match plant.world() {
                TrueWorld::Observed(w) => Some(ObservedWorld { taken: w.taken, refused: w.refused }),
                TrueWorld::Script(_) => None,
            },
            rt: end.rt.clone(),
        }
    }

    fn histograms<'a>(&'a self, stats: Option<&'a LoopStats>) -> Vec<&'a Latency> {
        let mut h: Vec<&Latency> = stats.map(|s| vec![&s.lateness, &s.compute]).unwrap_or_default();
        h.extend([&self.hop_torque, &self.e2e, &self.torque_wait]);
        h
    }

    fn status(&mut self, w: &mut StatusWindow<'_>) {
        w.series(&mut self.hop_torque);
        w.series(&mut self.e2e);
        w.counters.published = self.sim.seq();
        w.counters.received = self.sim.torque_received;
        w.counters.rejected = self.sim.plant.stats.rejected_commands;
        w.counters.lost = self.sim.torque_lost;
        w.counters.collisions = self.sim.plant.stats.collisions;
    }

    fn write_files(&self, dir: &std::path::Path) {
        // A streamed trajectory is already in place (see `stop`).
        if self.sim.plant.is_streaming() {
            return;
        }
        if let Err(e) = self.sim.plant.write_csv(&dir.join("trajectory.csv")) {
            eprintln!("horizon-plant: trajectory.csv: {e}");
        }
    }
}
