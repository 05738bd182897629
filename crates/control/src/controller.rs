//! The [`Controller`]: its state (the active plan, the braking state, the
//! counters) and the two entry points of a tick, [`Controller::offer`] and
//! [`Controller::tick`].

use horizon_arm::{Arm, Joints};
use horizon_messages::{mode, status, Horizon};

use crate::{interpolate, ControllerConfig, Counters, Law, Reject};

/// The controller's output for one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Output {
    /// Saturated torque.
    pub tau: Joints,
    /// [`mode`] bits.
    pub mode: u32,
    /// Seq of the plan tracked (0: none).
    pub horizon_seq: u64,
}

/// The controller: the active plan, the braking state and the counters.
pub struct Controller {
    pub(crate) arm: Arm,
    pub(crate) cfg: ControllerConfig,
    /// The active plan's slot, allocated once; valid only with `has_active`.
    pub(crate) active: Box<Horizon>,
    pub(crate) has_active: bool,
    /// Monotonic ns at which the active plan expires.
    pub(crate) active_expires_ns: u64,
    /// The interpolation's segment cursor into the active plan.
    pub(crate) cursor: usize,
    /// The position being held once the arm came to rest without a plan.
    pub(crate) hold: Option<Joints>,
    /// The stop along the expired plan's path, if one is under way.
    pub(crate) stop: crate::path_stop::PathStop,
    pub(crate) seen_seq: u64,
    /// What the controller did so far, for the service's summary.
    pub counters: Counters,
}

impl Controller {
    /// Allocates the plan slot; nothing allocates after this.
    pub fn new(arm: Arm, cfg: ControllerConfig) -> Controller {
        Controller {
            arm,
            cfg,
            active: Horizon::boxed_zeroed(),
            has_active: false,
            active_expires_ns: 0,
            cursor: 0,
            hold: None,
            stop: crate::path_stop::PathStop::default(),
            seen_seq: 0,
            counters: Counters::default(),
        }
    }
    /// The arm the controller drives.
    pub fn arm(&self) -> &Arm {
        &self.arm
    }
    /// The settings the controller was built with.
    pub fn config(&self) -> &ControllerConfig {
        &self.cfg
    }
    /// The active plan, if any.
    pub fn active(&self) -> Option<&Horizon> {
        self.has_active.then_some(&*self.active)
    }
    /// Seq of the newest horizon offered.
    pub fn seen_seq(&self) -> u64 {
        self.seen_seq
    }

    /// Offers a newly received horizon: validates it against the measured
    /// state and, if valid, copies it into the active slot.
    pub fn offer(&mut self, h: &Horizon, q: &Joints, qd: &Joints, now_ns: u64) -> Result<(), Reject> {
        self.counters.offered += 1;
        self.seen_seq = h.header.seq;
        match self.validate(h, q, qd, now_ns) {
            Ok(()) => {
                // Only the used rows (and the gains only when present): a few
                // KiB for a 16-node plan rather than the whole ~150 KiB message.
                self.active.copy_used_from(h);
                self.active_expires_ns = self.expiry_ns(h);
                self.has_active = true;
                self.cursor = 0;
                self.hold = None;
                self.stop.on = false;
                self.counters.accepted += 1;
                if h.status == status::SOLVED_ELASTIC {
                    self.counters.accepted_relaxed += 1;
                }
                Ok(())
            }
            Err(r) => {
                self.counters.rejected[r as usize] += 1;
                Err(r)
            }
        }
    }

    /// Screens a received horizon before it is kept for offering: a lie
    /// ([`Controller::integrity`] fails) is counted as offered and rejected
    /// by its reason, and `false` says drop it. Every received horizon goes
    /// through here, so a lie is counted even when a sound one follows it
    /// in the same drain and is the one offered.
    pub fn screen(&mut self, h: &Horizon, now_ns: u64) -> bool {
        match self.integrity(h, now_ns) {
            Ok(()) => true,
            Err(r) => {
                self.counters.offered += 1;
                self.counters.rejected[r as usize] += 1;
                false
            }
        }
    }

    /// Counts a received horizon as offered and rejected for `r` without
    /// judging it (the caller found the reason, e.g. its state unknown).
    pub fn refuse(&mut self, h: &Horizon, r: Reject) {
        self.counters.offered += 1;
        self.seen_seq = h.header.seq;
        self.counters.rejected[r as usize] += 1;
    }

    /// Drops the active plan (e.g. on operator request).
    pub fn drop_plan(&mut self) {
        self.has_active = false;
        self.stop.on = false;
    }

    /// One control tick on the measured state at `now_ns`.
    pub fn tick(&mut self, q: &Joints, qd: &Joints, now_ns: u64) -> Output {
        self.counters.ticks += 1;
        let n = self.arm.n();
        if !q.as_slice()[..n].iter().chain(qd.as_slice()[..n].iter()).all(|x| x.is_finite()) {
            self.counters.no_state_ticks += 1;
            return Output { tau: Joints::zeros(), mode: mode::NO_STATE, horizon_seq: 0 };
        }
        if self.has_active && now_ns >= self.active_expires_ns {
            self.has_active = false;
            self.counters.expired += 1;
            self.begin_path_stop(now_ns);
        }
        let (raw, mut mode_bits, seq) = if self.has_active {
            self.counters.tracking_ticks += 1;
            let s = (now_ns as f64 - self.active.t0_ns as f64) * 1e-9;
            let r = interpolate(&self.active, n, s, &mut self.cursor);
            let (tau, law_bits) = if self.uses_gains() {
                self.counters.gains_ticks += 1;
                (self.track_gains(&r, q, qd), mode::GAINS)
            } else {
                let (tau, limited) = self.track(&r, q, qd);
                let law = if self.cfg.law == Law::Workspace { mode::WORKSPACE } else { 0 };
                (tau, if limited { law | mode::SATURATED } else { law })
            };
            (tau, mode::TRACKING | law_bits, self.active.header.seq)
        } else if let Some((tau, m)) = self.path_stop(q, qd, now_ns) {
            // Braking (along the expired plan's path), not executing it: no seq.
            (tau, m, 0)
        } else {
            let (tau, m) = self.brake_or_hold(q, qd);
            (tau, m, 0)
        };
        let tau = self.arm.saturate(&raw);
        // (The brake may already have put joints at their limits itself.)
        if mode_bits & mode::SATURATED != 0 || (0..n).any(|i| tau[i] != raw[i]) {
            mode_bits |= mode::SATURATED;
            self.counters.saturated_ticks += 1;
        }
        Output { tau, mode: mode_bits, horizon_seq: seq }
    }

    /// Output when no fresh measured state exists: gravity compensation at
    /// the last known position (`None`: zero torque).
    pub fn no_state(&mut self, last_q: Option<&Joints>) -> Output {
        self.counters.ticks += 1;
        self.counters.no_state_ticks += 1;
        let tau = match last_q {
            Some(q) if q.iter().all(|x| x.is_finite()) => self.arm.saturate(&self.arm.gravity_torque(q)),
            _ => Joints::zeros(),
        };
        Output { tau, mode: mode::NO_STATE, horizon_seq: 0 }
    }
}
