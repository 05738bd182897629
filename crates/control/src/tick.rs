//! One tick of the controller service's loop, without the transport: the
//! service drains its subscribers and hands the newest joint state and the
//! pending horizon to [`ControlLoop::step`], which checks the state
//! ([`check_state`]: joint count, finite values, no stamp from the future,
//! not older than the timeout), offers the horizon to the law, computes the
//! torque and returns the command to publish. A state that fails a check is
//! counted by [`StateReject`] reason and treated as no fresh state; its
//! values are never used, not even for the gravity compensation of the
//! no-state output. Nothing here allocates.

use horizon_arm::Joints;
use horizon_messages::{mode, Header, Horizon, JointState, TorqueCommand, MAX_JOINTS};

use crate::state::{check_state, lags, StateReject};
use crate::time_base::{Lookup, StateTimes, TimeBase};
use crate::{Controller, EventTimes, Reject};

/// The controller's side of the loop: the control law and the counters
/// that belong to the tick rather than to the law.
pub struct ControlLoop {
    /// The control law.
    pub ctl: Controller,
    n: usize,
    state_timeout_ns: u64,
    epoch_ns: Option<u64>,
    seq: u64,
    /// Ticks on which a received horizon waited for a fresh state.
    pub horizons_without_state: u64,
    /// Received states not used, by [`StateReject`] reason (index = `as
    /// usize`). Each state is counted once per verdict: a state taken again
    /// on the next tick is not counted again, and a state that was used and
    /// then aged past the timeout (the plant silent) counts once as stale.
    pub state_rejected: [u64; StateReject::COUNT],
    /// The (seq, publish stamp, verdict) of the state judged last, so that a
    /// state held over several ticks is counted once.
    last_verdict: Option<(u64, u64, Result<(), StateReject>)>,
    /// The position of the newest state that passed the integrity checks
    /// (joint count, finite, no future stamp), fresh or not: where the
    /// no-state output compensates gravity. A lying state never replaces it.
    last_sound_q: Option<Joints>,
    /// Run times (s since the epoch, [`ControlLoop::with_epoch`]; else
    /// since CLOCK_MONOTONIC 0) at which tracking began again after a tick
    /// without it (braking, holding, no state), the first start included.
    pub tracking_resumed: EventTimes,
    /// Run times at which a horizon from a new planner process was first
    /// executed: its seq is below the one executed before (each process
    /// counts from 1). A process that had published a single horizon
    /// before it died is not told apart.
    pub new_planner_executed: EventTimes,
    was_tracking: bool,
    last_executed_seq: u64,
    time_base: TimeBase,
    /// The run times of the recent states (for [`TimeBase::PlannedState`]).
    state_times: StateTimes,
    /// A horizon read in this host's clock ([`TimeBase::PlannedState`]).
    rebased: Box<Horizon>,
}

/// What one tick produced.
#[derive(Clone, Copy, Debug)]
pub struct ControlStep {
    /// The command to publish (stamped with its seq and the state's origin).
    pub cmd: TorqueCommand,
    /// Whether the pending horizon was offered to the law (the service drops
    /// it then; else it keeps it for a tick with a fresh state).
    pub took_horizon: bool,
}

impl ControlLoop {
    /// The loop of `ctl`; a joint state older than `state_timeout_ns` counts
    /// as missing.
    pub fn new(ctl: Controller, state_timeout_ns: u64) -> ControlLoop {
        let n = ctl.arm().n();
        ControlLoop {
            ctl,
            n,
            state_timeout_ns,
            epoch_ns: None,
            seq: 0,
            horizons_without_state: 0,
            state_rejected: [0; StateReject::COUNT],
            last_verdict: None,
            last_sound_q: None,
            tracking_resumed: EventTimes::default(),
            new_planner_executed: EventTimes::default(),
            was_tracking: false,
            last_executed_seq: 0,
            time_base: TimeBase::PlannerClock,
            state_times: StateTimes::default(),
            rebased: Horizon::boxed_zeroed(),
        }
    }

    /// Reads horizons in `time_base` ([`crate::time_base`]).
    pub fn with_time_base(mut self, time_base: TimeBase) -> ControlLoop {
        self.time_base = time_base;
        self
    }

    /// The clock horizons are read in.
    pub fn time_base(&self) -> TimeBase {
        self.time_base
    }

    /// Screens a received horizon for lies ([`Controller::screen`]). With
    /// [`TimeBase::PlannedState`] its stamps are another host's, so only
    /// what does not depend on a clock is judged here; its times are judged
    /// when it is offered, read in this host's clock.
    pub fn screen(&mut self, h: &Horizon, now_ns: u64) -> bool {
        match self.time_base {
            TimeBase::PlannerClock => self.ctl.screen(h, now_ns),
            // No stamp is from the future of the far future: the timed checks pass here.
            TimeBase::PlannedState => self.ctl.screen(h, u64::MAX / 4),
        }
    }

    /// Offers `h` to the law, read in this host's clock.
    fn offer(&mut self, h: &Horizon, q: &Joints, qd: &Joints, now_ns: u64) {
        match self.time_base {
            TimeBase::PlannerClock => {
                let _ = self.ctl.offer(h, q, qd, now_ns);
            }
            TimeBase::PlannedState => match self.state_times.lookup(h.state_seq) {
                Lookup::At(t0) => {
                    let r = &mut *self.rebased;
                    r.copy_used_from(h);
                    r.t0_ns = t0;
                    r.valid_until_ns = if h.valid_until_ns != 0 {
                        t0.saturating_add(h.valid_until_ns.saturating_sub(h.t0_ns))
                    } else {
                        0
                    };
                    // Received now: its age is the age of its state.
                    r.header.publish_ns = now_ns;
                    let _ = self.ctl.offer(&self.rebased, q, qd, now_ns);
                }
                Lookup::TooOld => self.ctl.refuse(h, Reject::Stale),
                Lookup::NotYet => self.ctl.refuse(h, Reject::FutureStart),
            },
        }
    }

    /// Judges states also by the run time they were measured at (seconds
    /// since `epoch_ns`, [`lags`](crate::state::lags)): one measured more
    /// than the state timeout ago is [`StateReject::Stale`] however freshly
    /// it was published.
    pub fn with_epoch(mut self, epoch_ns: u64) -> ControlLoop {
        self.epoch_ns = Some(epoch_ns);
        self
    }

    /// Received states not used for reason `r`.
    pub fn state_rejected(&self, r: StateReject) -> u64 {
        self.state_rejected[r as usize]
    }
    /// Received states not used, all reasons.
    pub fn state_rejected_total(&self) -> u64 {
        self.state_rejected.iter().sum()
    }

    /// Commands built so far (the seq of the last one).
    pub fn seq(&self) -> u64 {
        self.seq
    }

    /// One tick at `now_ns` on the newest `state` (if any) and the horizon
    /// received and not yet offered (if any): a fresh state (one that passes
    /// [`check_state`]) gets the horizon offered and the law's torque
    /// (tracking, braking or holding); without one the law holds on the
    /// last sound state seen (gravity compensation only), and the horizon
    /// waits.
    #[inline]
    pub fn step(&mut self, state: Option<&JointState>, pending: Option<&Horizon>, now_ns: u64) -> ControlStep {
        let n = self.n;
        let fresh = match state {
            Some(s) => {
                let verdict = check_state(s, n, self.state_timeout_ns, now_ns).and_then(|()| match self.epoch_ns {
                    Some(epoch) if lags(s, epoch, self.state_timeout_ns, now_ns) => Err(StateReject::Stale),
                    _ => Ok(()),
                });
                let judged = (s.header.seq, s.header.publish_ns, verdict);
                if self.last_verdict != Some(judged) {
                    if let Err(r) = verdict {
                        self.state_rejected[r as usize] += 1;
                    }
                    self.last_verdict = Some(judged);
                }
                // An old state still says where the arm was; a lying one says nothing.
                if matches!(verdict, Ok(()) | Err(StateReject::Stale)) {
                    self.last_sound_q = Some(first_n(&s.q, n));
                    // The planner starts a plan at its state's run time (epoch + t).
                    let at = match self.epoch_ns {
                        Some(epoch) => epoch.saturating_add((s.t * 1e9) as u64),
                        None => s.header.origin_ns,
                    };
                    self.state_times.record(s.header.seq, at);
                }
                verdict.ok().map(|()| s)
            }
            None => None,
        };
        let (q, qd) = match fresh {
            Some(s) => (first_n(&s.q, n), first_n(&s.qd, n)),
            None => (Joints::zeros(), Joints::zeros()),
        };
        let mut took_horizon = false;
        if fresh.is_some() {
            if let Some(h) = pending {
                self.offer(h, &q, &qd, now_ns);
                took_horizon = true;
            }
        } else if pending.is_some() {
            self.horizons_without_state += 1;
        }
        let out = if fresh.is_some() {
            self.ctl.tick(&q, &qd, now_ns)
        } else {
            self.ctl.no_state(self.last_sound_q.as_ref())
        };
        self.seq += 1;
        let tracking = out.mode & (mode::TRACKING | mode::GAINS) != 0;
        if tracking {
            let t_s = now_ns.saturating_sub(self.epoch_ns.unwrap_or(0)) as f64 * 1e-9;
            if !self.was_tracking {
                self.tracking_resumed.push(t_s);
            }
            if out.horizon_seq != 0 {
                if out.horizon_seq < self.last_executed_seq {
                    self.new_planner_executed.push(t_s);
                }
                self.last_executed_seq = out.horizon_seq;
            }
        }
        self.was_tracking = tracking;
        let (state_seq, origin) = match fresh {
            Some(s) => (s.header.seq, s.header.origin_ns),
            None => (0, now_ns),
        };
        let mut cmd = TorqueCommand {
            header: Header::default(),
            n: n as u32,
            mode: out.mode,
            state_seq,
            horizon_seq: out.horizon_seq,
            seen_horizon_seq: self.ctl.seen_seq(),
            tau: [0.0; MAX_JOINTS],
        };
        for i in 0..n {
            cmd.tau[i] = out.tau[i];
        }
        cmd.header = Header::derived(self.seq, origin);
        ControlStep { cmd, took_horizon }
    }
}

/// The first `n` values of a message's joint array, zeros after them: the
/// padding beyond n is never checked, so it is never used either.
#[inline]
fn first_n(a: &[f64; MAX_JOINTS], n: usize) -> Joints {
    Joints::from_fn(|i, _| if i < n { a[i] } else { 0.0 })
}
