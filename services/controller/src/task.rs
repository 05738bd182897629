//! The controller's [`Task`]: its tick (receive the state and the horizon,
//! step the control law, publish the command), what it stops at the end,
//! and its summary.

use horizon_control::{check_state, ControlLoop, Law, Reject, StateReject};
use horizon_messages::{self as msg, Horizon, JointState, TorqueCommand};
use horizon_rt::{
    monotonic_ns, FloorCompanion, FloorWindows, Grant, KeepAwake, Latency, LoopStats, OverrunPolicy, RtReport,
};
use horizon_service::summary::{ControllerSummary, FloorConcurrent, HorizonCounts, ModeCounts};
use horizon_service::{End, Factory, Schedule, StatusWindow, Step, Task};

use crate::{phase, PHASE_IPC, PHASE_LAW};

/// The controller's task: the control loop, its ports and the threads
/// that run beside it.
pub(crate) struct ControllerTask {
    pub(crate) ctl: ControlLoop,
    pub(crate) law: Law,
    pub(crate) policy: OverrunPolicy,
    pub(crate) schedule: Schedule,
    pub(crate) phase_us: u64,
    pub(crate) period_ns: u64,
    pub(crate) epoch_ns: u64,
    pub(crate) state_wait_ns: u64,
    pub(crate) pool_in_loop: bool,
    pub(crate) floor: Option<LoopStats>,
    pub(crate) companion: Option<FloorCompanion>,
    /// The companion's lateness windows, for the live status's `floor_lateness`.
    pub(crate) floor_windows: Option<FloorWindows>,
    pub(crate) floor_concurrent: Option<(LoopStats, RtReport)>,
    pub(crate) keep_awake: Option<KeepAwake>,
    pub(crate) keep_awake_grant: Option<Grant>,
    pub(crate) state: Option<JointState>,
    pub(crate) last_state_seq: u64,
    /// Joint states never received: forward gaps in their sequence numbers
    /// beyond those a drain took and superseded.
    pub(crate) states_lost: u64,
    pub(crate) send_failures: u64,
    pub(crate) state_wait_timeouts: u64,
    /// Allocation totals read when the loop stopped: law, ipc, ipc pool, law pool.
    pub(crate) allocations: [u64; 4],
    pub(crate) hop_state: Latency,
    pub(crate) hop_horizon: Latency,
    pub(crate) e2e_horizon: Latency,
    pub(crate) state_wait: Latency,
    // Kept (zero-copy) until it can be checked against a fresh state; a
    // newer horizon replaces it. Then the ports, then their services:
    // dropped in this order.
    pub(crate) pending: Option<msg::iceoryx2::sample::Sample<msg::Ipc, Horizon, ()>>,
    pub(crate) torque_pub: msg::iceoryx2::port::publisher::Publisher<msg::Ipc, TorqueCommand, ()>,
    pub(crate) horizon_sub: msg::iceoryx2::port::subscriber::Subscriber<msg::Ipc, Horizon, ()>,
    pub(crate) state_sub: msg::iceoryx2::port::subscriber::Subscriber<msg::Ipc, JointState, ()>,
    pub(crate) _torque_svc: Factory<TorqueCommand>,
    pub(crate) _horizon_svc: Factory<Horizon>,
    pub(crate) _state_svc: Factory<JointState>,
}

/// Messages never received between the newest taken before (`last`, 0:
/// none) and `seq`, a drain of `count` having taken the newest of them.
fn gap(last: u64, seq: u64, count: usize) -> u64 {
    if last == 0 || seq <= last {
        return 0;
    }
    (seq - last - 1).saturating_sub(count.saturating_sub(1) as u64)
}

impl ControllerTask {
    /// Takes the newest joint state: `poll` busy-polls (bounded) for the one
    /// the plant publishes at this deadline, `legacy` takes what is there.
    /// Returns the clock after it.
    fn receive_state(&mut self, step: &Step) -> u64 {
        let (tick, epoch) = (&step.tick, self.epoch_ns);
        match self.schedule {
            Schedule::Poll => {
                // On a timeout, tick on the previous state. Only a state
                // published in the last half period ends the wait: an unseen
                // older one (the plant's previous state, late past the
                // previous window) is taken but the wait goes on, else the
                // loop would stay a tick behind the plant for good once a
                // state came late.
                let this_tick_ns = tick.deadline_ns.saturating_sub(self.period_ns / 2);
                let n = self.ctl.ctl.arm().n();
                let (sub, hop, state, last, lost, lies) = (
                    &self.state_sub,
                    &mut self.hop_state,
                    &mut self.state,
                    &mut self.last_state_seq,
                    &mut self.states_lost,
                    &mut self.ctl.state_rejected,
                );
                let (got, now) = horizon_rt::spin_poll(tick.woke_ns + self.state_wait_ns, || {
                    let mut ended = None;
                    msg::drain_each(sub, |s| {
                        let received_ns = monotonic_ns();
                        // The state published before the epoch (start-up, kept by
                        // the service's history) is not a hop of the running loop.
                        if s.header.publish_ns >= epoch {
                            hop.record_since(s.header.publish_ns, received_ns);
                        }
                        // Every state is judged, and a lie (its age aside: the
                        // tick judges that) is counted here and dropped: it
                        // neither ends the wait nor moves `last`, so the
                        // plant's own state of this tick still comes, and a
                        // lying seq cannot make every later state look old.
                        match check_state(s, n, u64::MAX, received_ns) {
                            Err(r) => lies[r as usize] += 1,
                            Ok(()) => {
                                let new = s.header.seq > *last;
                                if new {
                                    *lost += gap(*last, s.header.seq, 1);
                                    *last = s.header.seq;
                                    if s.header.publish_ns >= this_tick_ns {
                                        ended = Some(s.header.seq);
                                    }
                                }
                                *state = Some(*s);
                            }
                        }
                    });
                    ended
                });
                self.state_wait.record(now.saturating_sub(tick.woke_ns));
                if got.is_none() {
                    self.state_wait_timeouts += 1;
                }
                now
            }
            Schedule::Legacy => {
                let now = monotonic_ns();
                let n = self.ctl.ctl.arm().n();
                let (hop, state, last, lost, lies) = (
                    &mut self.hop_state,
                    &mut self.state,
                    &mut self.last_state_seq,
                    &mut self.states_lost,
                    &mut self.ctl.state_rejected,
                );
                msg::drain_each(&self.state_sub, |s| {
                    if s.header.publish_ns >= epoch {
                        hop.record_since(s.header.publish_ns, now);
                    }
                    match check_state(s, n, u64::MAX, now) {
                        Err(r) => lies[r as usize] += 1,
                        Ok(()) => {
                            if s.header.seq > *last {
                                *lost += gap(*last, s.header.seq, 1);
                                *last = s.header.seq;
                            }
                            *state = Some(*s);
                        }
                    }
                });
                now
            }
        }
    }
}

impl Task for ControllerTask {
    type Summary = ControllerSummary;

    fn tick(&mut self, step: &Step) {
        let counting = step.ticks_done >= 10;
        if counting {
            phase(PHASE_IPC);
        }
        let now = self.receive_state(step);
        // Every horizon is screened for lies (counted, dropped); the newest
        // sound one waits to be offered.
        let ctl = &mut self.ctl;
        let (h, _) = msg::drain_latest_kept(&self.horizon_sub, |h| ctl.screen(h, monotonic_ns()));
        // The clock after the last receive: every message taken was then
        // stamped before it, so the future-stamp checks can only catch lies
        // (a horizon published after the state's wait ended would else look
        // early by however long this thread was preempted in between).
        let now = if h.is_some() { monotonic_ns() } else { now };
        if let Some(h) = h {
            self.hop_horizon.record_since(h.header.publish_ns, now);
            self.e2e_horizon.record_since(h.header.origin_ns, now);
            self.pending = Some(h);
        }
        if counting {
            phase(PHASE_LAW);
        }
        let out = self.ctl.step(self.state.as_ref(), self.pending.as_deref(), now);
        if counting {
            phase(PHASE_IPC);
        }
        if out.took_horizon {
            self.pending = None;
        }
        if !horizon_rt::silence::withhold() && !msg::publish(&self.torque_pub, out.cmd) {
            self.send_failures += 1;
        }
        phase(0);
    }

    fn stop(&mut self) {
        phase(0);
        self.floor_concurrent = self.companion.take().and_then(|f| f.stop());
        self.keep_awake_grant = self.keep_awake.take().and_then(|k| k.stop());
        self.allocations = [
            horizon_alloc_count::phase_total(PHASE_LAW),
            horizon_alloc_count::phase_total(PHASE_IPC),
            horizon_alloc_count::pool_phase_total(PHASE_IPC),
            horizon_alloc_count::pool_phase_total(PHASE_LAW),
        ];
        horizon_alloc_count::use_pool(false);
    }

    fn summary(&self, end: &End<'_>) -> ControllerSummary {
        let k = self.ctl.ctl.counters;
        let stats = end.stats.map(LoopStats::summary).unwrap_or_default();
        let [law_allocations, ipc_allocations, ipc_pool_allocations, law_pool_allocations] = self.allocations;
        ControllerSummary {
            service: "controller".into(),
            run_id: end.run_id.into(),
            exit: end.exit,
            law: self.law.name().into(),
            time_base: self.ctl.time_base().name().into(),
            period_us: self.period_ns / 1_000,
            overrun_policy: self.policy.name().into(),
            loop_stats: stats,
            floor: self.floor.as_ref().map(LoopStats::summary),
            floor_concurrent: self
                .floor_concurrent
                .as_ref()
                .map(|(f, rt)| FloorConcurrent { stats: f.summary(), rt: rt.clone() }),
            keep_awake: self.keep_awake_grant.clone(),
            law_allocations,
            ipc_allocations,
            ipc_pool_allocations,
            law_pool_allocations,
            pool_in_loop: self.pool_in_loop,
            counted_ticks: stats.ticks.saturating_sub(10),
            torque_published: self.ctl.seq(),
            send_failures: self.send_failures,
            silenced_publishes: horizon_rt::silence::withheld(),
            horizons: HorizonCounts {
                offered: k.offered,
                accepted: k.accepted,
                accepted_relaxed: k.accepted_relaxed,
                expired: k.expired,
                rejected_total: k.rejected_total(),
                rejected: Reject::ALL.iter().map(|r| (r.name().to_string(), k.rejected(*r))).collect(),
                ticks_waiting_for_state: self.ctl.horizons_without_state,
            },
            states_rejected_total: self.ctl.state_rejected_total(),
            states_rejected: StateReject::ALL
                .iter()
                .map(|r| (r.name().to_string(), self.ctl.state_rejected(*r)))
                .collect(),
            modes: ModeCounts {
                tracking: k.tracking_ticks,
                gains: k.gains_ticks,
                braking: k.braking_ticks,
                braking_along_path: k.path_stop_ticks,
                path_stops_abandoned: k.path_stops_abandoned,
                holding: k.holding_ticks,
                no_state: k.no_state_ticks,
                saturated: k.saturated_ticks,
            },
            tracking_resumed_s: self.ctl.tracking_resumed.as_slice().to_vec(),
            new_planner_executed_s: self.ctl.new_planner_executed.as_slice().to_vec(),
            events_dropped: self.ctl.tracking_resumed.dropped + self.ctl.new_planner_executed.dropped,
            hop_state_us: self.hop_state.summary(),
            schedule: self.schedule.name().into(),
            phase_us: self.phase_us,
            state_wait_timeouts: self.state_wait_timeouts,
            state_wait_us: self.state_wait.summary(),
            hop_horizon_us: self.hop_horizon.summary(),
            e2e_horizon_us: self.e2e_horizon.summary(),
            rt: end.rt.clone(),
        }
    }

    fn status(&mut self, w: &mut StatusWindow<'_>) {
        w.series(&mut self.hop_state);
        w.series(&mut self.hop_horizon);
        w.series(&mut self.e2e_horizon);
        // The floor measured beside the loop, window by window (what a
        // soak sets beside each window's lateness).
        if let Some(fw) = self.floor_windows.as_mut() {
            w.series_exchanged("floor_lateness", |fresh| fw.exchange(fresh));
        }
        let k = &self.ctl.ctl.counters;
        w.counters.published = self.ctl.seq();
        w.counters.received = self.hop_state.count() + k.offered;
        w.counters.rejected = self.ctl.state_rejected_total() + k.rejected_total();
        w.counters.lost = self.states_lost;
    }

    fn histograms<'a>(&'a self, stats: Option<&'a LoopStats>) -> Vec<&'a Latency> {
        let mut hists: Vec<&Latency> =
            stats.map(|s| vec![&s.lateness, &s.sleep_lateness, &s.compute]).unwrap_or_default();
        hists.extend([&self.hop_state, &self.hop_horizon, &self.e2e_horizon, &self.state_wait]);
        if let Some(f) = &self.floor {
            hists.push(&f.lateness);
            hists.push(&f.sleep_lateness);
        }
        if let Some((f, _)) = &self.floor_concurrent {
            hists.push(&f.lateness);
            hists.push(&f.sleep_lateness);
        }
        hists
    }
}
