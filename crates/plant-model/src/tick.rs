//! One tick of the plant service's loop, without the transport: the
//! service drains its torque subscriber and publishes what this returns;
//! this holds the newest command, decides whether it is fresh, keeps
//! simulated time locked to the wall clock and builds the joint state.
//!
//! A command that lies about what it is for is refused when it is received
//! and counted by reason: one for another joint count, or one published more
//! than [`PlantLoop::FUTURE_TOLERANCE_NS`] after the plant's clock (its age
//! would read 0, and the command watchdog would never see it go stale). The
//! refused command also drops the one held before it: the plant then has no
//! fresh command and its drive brakes ([`Plant::step`] with `None`), as it
//! does when the controller is silent. Non-finite torques are refused by
//! [`Plant::step`] itself (`rejected_commands`).

use horizon_arm::Joints;
use horizon_messages::{Header, JointState, TorqueCommand, MAX_JOINTS};

use crate::Plant;

/// The plant's side of the loop: the [`Plant`] and the torque it holds.
///
/// Tick k (k ≥ 1) is released at epoch + k·period. With the `poll`
/// schedule it first catches up to run time k·period ([`PlantLoop::catch_up`]),
/// publishes that state ([`PlantLoop::next_state`]), takes the answers
/// ([`PlantLoop::receive`]) and integrates one step with the freshest
/// ([`PlantLoop::step`]); with the `legacy` schedule it integrates with the
/// command it holds, once per tick released and skipped
/// ([`PlantLoop::step_ticks`]), then publishes.
pub struct PlantLoop {
    /// The simulated arm.
    pub plant: Plant,
    n: usize,
    dt: f64,
    timeout_ns: u64,
    epoch_ns: u64,
    period_ns: u64,
    latest: Option<TorqueCommand>,
    applied_seq: u64,
    steps_done: u64,
    seq: u64,
    /// Torque commands received (every sample drained, not only the newest).
    pub torque_received: u64,
    /// Torque commands never received: gaps in the commands' sequence
    /// numbers (overwritten unread, or lost), beyond those a drain took
    /// and superseded.
    pub torque_lost: u64,
    /// The sequence number of the newest command received (0: none yet).
    last_torque_seq: u64,
    /// Commands refused on receipt: for another joint count.
    pub rejected_wrong_joints: u64,
    /// Commands refused on receipt: published more than
    /// [`PlantLoop::FUTURE_TOLERANCE_NS`] after the plant's clock.
    pub rejected_future_stamp: u64,
    /// Commands refused on receipt: a NaN or an infinite torque.
    pub rejected_non_finite: u64,
}

impl PlantLoop {
    /// The loop of `plant` stepping `period_ns` from `epoch_ns`; a command
    /// older than `timeout_ns` is not applied (the drive brakes instead).
    pub fn new(plant: Plant, timeout_ns: u64, epoch_ns: u64, period_ns: u64) -> PlantLoop {
        let n = plant.arm().n();
        let dt = period_ns as f64 * 1e-9;
        PlantLoop {
            plant,
            n,
            dt,
            timeout_ns,
            epoch_ns,
            period_ns,
            latest: None,
            applied_seq: 0,
            steps_done: 0,
            seq: 0,
            torque_received: 0,
            torque_lost: 0,
            last_torque_seq: 0,
            rejected_wrong_joints: 0,
            rejected_future_stamp: 0,
            rejected_non_finite: 0,
        }
    }

    /// How far ahead of the plant's clock a command's publish stamp may be:
    /// the one rule of every receiver (`horizon_messages::FUTURE_TOLERANCE_NS`).
    pub const FUTURE_TOLERANCE_NS: u64 = horizon_messages::FUTURE_TOLERANCE_NS;

    /// Commands refused on receipt, by reason: (`wrong_joints`,
    /// `future_stamp`, `non_finite`) with their counts, for the service's summary.
    pub fn rejected_by_reason(&self) -> [(&'static str, u64); 3] {
        [
            ("wrong_joints", self.rejected_wrong_joints),
            ("future_stamp", self.rejected_future_stamp),
            ("non_finite", self.rejected_non_finite),
        ]
    }

    /// The seq of the last state built by [`PlantLoop::next_state`] (the
    /// number of states published).
    pub fn seq(&self) -> u64 {
        self.seq
    }

    /// The torque to integrate with: the newest command if it is fresh
    /// (published ≤ the timeout before `now_ns`), for this arm and from a
    /// controller that had a fresh state (not marked `mode::NO_STATE`), else
    /// none (the drive brakes); with its seq (0: none).
    #[inline]
    pub fn held_torque(&self, now_ns: u64) -> (Option<Joints>, u64) {
        let n = self.n;
        match self
            .latest
            .as_ref()
            .filter(|t| now_ns.saturating_sub(t.header.publish_ns) <= self.timeout_ns && t.n as usize == n)
            // A controller without a fresh state cannot control; its
            // command says so, and the drive brakes as without one.
            .filter(|t| t.mode & horizon_messages::mode::NO_STATE == 0)
        {
            Some(t) => (Some(Joints::from_fn(|i, _| if i < n { t.tau[i] } else { 0.0 })), t.header.seq),
            None => (None, 0),
        }
    }

    /// The next joint state to publish (its seq is one more than the last):
    /// the plant's state, its time and the torque it applies, stamped with
    /// the seq of the command it integrated last.
    pub fn next_state(&mut self) -> JointState {
        self.seq += 1;
        let (plant, n) = (&self.plant, self.n);
        let s = plant.state();
        let mut m = JointState {
            header: Header::source(self.seq),
            n: n as u32,
            t: plant.time(),
            applied_torque_seq: self.applied_seq,
            ..Default::default()
        };
        for i in 0..n.min(MAX_JOINTS) {
            m.q[i] = s.q[i];
            m.qd[i] = s.qd[i];
            m.tau[i] = plant.applied_torque()[i];
        }
        m
    }

    /// Takes a command received at `now_ns` (the service passes every one
    /// it drains, `count` = 1; `count` > 1 says the command is the newest of
    /// that many); whether it answers the state last built. A command for
    /// another joint count or stamped in the future is refused and counted:
    /// it is not held, nor is the command held before it (the plant brakes
    /// until a sound command comes), and it answers nothing.
    #[inline]
    pub fn receive(&mut self, cmd: &TorqueCommand, count: usize, now_ns: u64) -> bool {
        self.torque_received += count as u64;
        if cmd.n as usize != self.n {
            self.rejected_wrong_joints += 1;
        } else if horizon_messages::from_the_future(cmd.header.publish_ns, now_ns) {
            self.rejected_future_stamp += 1;
        } else if cmd.tau[..self.n].iter().any(|t| !t.is_finite()) {
            // Refused here, where every received command is seen (a NaN one
            // replaced before its step would never reach `Plant::step`).
            self.rejected_non_finite += 1;
        } else {
            // Only sound commands are the controller's sequence (a lie's seq
            // is anyone's). A restarted sender starts again from 1: only
            // forward gaps count.
            let seq = cmd.header.seq;
            if self.last_torque_seq != 0 && seq > self.last_torque_seq {
                self.torque_lost += (seq - self.last_torque_seq - 1).saturating_sub(count.saturating_sub(1) as u64);
            }
            self.last_torque_seq = seq;
            self.latest = Some(*cmd);
            return cmd.state_seq == self.seq;
        }
        self.latest = None;
        false
    }

    /// `poll`: integrates with the held torque up to the run time of the
    /// tick released at `deadline_ns` (the first tick, skipped ticks,
    /// joining late), each step with the held command only if that command
    /// was fresh at the step's own time (published within the timeout of
    /// it), else braking; `now` is read only if there is a step to take.
    pub fn catch_up(&mut self, deadline_ns: u64, now: impl FnOnce() -> u64) {
        let k = (deadline_ns - self.epoch_ns) / self.period_ns;
        if self.steps_done < k {
            let (tau, a) = self.held_torque(now());
            let published = self.latest.as_ref().map(|t| t.header.publish_ns);
            while self.steps_done < k {
                // Each step is judged at its own time: after a stall the
                // held command (even a fresh one, computed from the state
                // of the moment the plant froze) did not exist for most of
                // the steps caught up, and a drive whose watchdog ran out
                // brakes.
                let at = self.epoch_ns + self.steps_done * self.period_ns;
                let fresh_then = published.is_some_and(|p| at.abs_diff(p) <= self.timeout_ns);
                self.plant.step(if fresh_then { tau.as_ref() } else { None }, self.dt);
                self.steps_done += 1;
            }
            self.applied_seq = a;
        }
    }

    /// `poll`: integrates the step k·period → (k+1)·period with the held
    /// torque (the answer to the state, or the newest fresh one).
    pub fn step(&mut self, now_ns: u64) {
        let (tau, a) = self.held_torque(now_ns);
        self.plant.step(tau.as_ref(), self.dt);
        self.steps_done += 1;
        self.applied_seq = a;
    }

    /// `legacy`: integrates `ticks` steps (this tick and the ones skipped
    /// before it) with the same held torque where it was fresh at the
    /// step's time (else braking), so that simulated time stays locked to
    /// the wall clock.
    pub fn step_ticks(&mut self, now_ns: u64, ticks: u64) {
        let (tau, a) = self.held_torque(now_ns);
        self.applied_seq = a;
        let published = self.latest.as_ref().map(|t| t.header.publish_ns);
        for j in (0..ticks).rev() {
            // As in `catch_up`: a step of a tick skipped long ago brakes.
            let at = now_ns.saturating_sub(j * self.period_ns);
            let fresh_then = published.is_some_and(|p| at.abs_diff(p) <= self.timeout_ns);
            self.plant.step(if fresh_then { tau.as_ref() } else { None }, self.dt);
        }
    }
}
