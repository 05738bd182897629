//! One tick of the controller service's loop, without the transport: the
//! service drains its subscribers and hands the newest joint state and the
//! pending horizon to [`ControlLoop::step`], which checks the state's
//! freshness, offers the horizon to the law, computes the torque and
//! returns the command to publish. Nothing here allocates.

use horizon_arm::Joints;
use horizon_messages::{Header, Horizon, JointState, TorqueCommand, MAX_JOINTS};

use crate::Controller;

/// The controller's side of the loop: the control law and the counters
/// that belong to the tick rather than to the law.
pub struct ControlLoop {
    /// The control law.
    pub ctl: Controller,
    n: usize,
    state_timeout_ns: u64,
    seq: u64,
    /// Ticks on which a received horizon waited for a fresh state.
    pub horizons_without_state: u64,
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
        ControlLoop { ctl, n, state_timeout_ns, seq: 0, horizons_without_state: 0 }
    }

    /// Commands built so far (the seq of the last one).
    pub fn seq(&self) -> u64 {
        self.seq
    }

    /// One tick at `now_ns` on the newest `state` (if any) and the horizon
    /// received and not yet offered (if any): a fresh state (published
    /// within the timeout, for this arm) gets the horizon offered and the
    /// law's torque (tracking, braking or holding); without one the law
    /// holds on the last state seen (gravity compensation only).
    #[inline]
    pub fn step(&mut self, state: Option<&JointState>, pending: Option<&Horizon>, now_ns: u64) -> ControlStep {
        let n = self.n;
        let fresh =
            state.filter(|s| now_ns.saturating_sub(s.header.publish_ns) <= self.state_timeout_ns && s.n as usize == n);
        let (q, qd) = match fresh {
            Some(s) => (Joints::from_fn(|i, _| s.q[i]), Joints::from_fn(|i, _| s.qd[i])),
            None => (Joints::zeros(), Joints::zeros()),
        };
        let mut took_horizon = false;
        if fresh.is_some() {
            if let Some(h) = pending {
                let _ = self.ctl.offer(h, &q, &qd, now_ns);
                took_horizon = true;
            }
        } else if pending.is_some() {
            self.horizons_without_state += 1;
        }
        let out = if fresh.is_some() {
            self.ctl.tick(&q, &qd, now_ns)
        } else {
            let last_q = state.map(|s| Joints::from_fn(|i, _| s.q[i]));
            self.ctl.no_state(last_q.as_ref())
        };
        self.seq += 1;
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
