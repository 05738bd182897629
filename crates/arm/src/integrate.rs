//! The plant integrator: classic RK4 on (q, q̇) with substeps.
//!
//! The plant service and the tests use it to integrate M q̈ + C q̇ + g = τ.
//! Torque is either held over the step (zero-order hold, as a real drive
//! does between commands) or given as a function of time (to replay a plan).

use crate::{Arm, Joints};

/// Joint positions and velocities.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ArmState {
    /// Joint angles q (rad).
    pub q: Joints,
    /// Joint velocities q̇ (rad/s).
    pub qd: Joints,
}

impl ArmState {
    /// The state with angles `q` and velocities `qd`.
    pub fn new(q: Joints, qd: Joints) -> Self {
        Self { q, qd }
    }
    /// Whether every entry is finite.
    pub fn is_finite(&self) -> bool {
        self.q.iter().chain(self.qd.iter()).all(|x| x.is_finite())
    }
}

/// A fixed-step RK4 integrator with `substeps` steps per call.
#[derive(Clone, Copy, Debug)]
pub struct Integrator {
    /// RK4 steps per call (each of dt / substeps), at least 1.
    pub substeps: usize,
}

impl Default for Integrator {
    fn default() -> Self {
        Integrator { substeps: 4 }
    }
}

impl Integrator {
    /// An integrator with `substeps` RK4 steps per call (0 is taken as 1).
    pub fn new(substeps: usize) -> Self {
        Integrator { substeps: substeps.max(1) }
    }

    /// Advances `state` by `dt` with constant torque `tau`.
    pub fn step(&self, arm: &Arm, state: &ArmState, tau: &Joints, dt: f64) -> ArmState {
        self.step_with(arm, state, 0.0, dt, |_| *tau)
    }

    /// Advances `state` from time `t0` by `dt` with torque `tau(t)`.
    pub fn step_with(&self, arm: &Arm, state: &ArmState, t0: f64, dt: f64, tau: impl Fn(f64) -> Joints) -> ArmState {
        let h = dt / self.substeps as f64;
        let mut s = *state;
        for k in 0..self.substeps {
            let t = t0 + k as f64 * h;
            s = rk4(arm, &s, t, h, &tau);
        }
        s
    }
}

fn rk4(arm: &Arm, s: &ArmState, t: f64, h: f64, tau: &impl Fn(f64) -> Joints) -> ArmState {
    let f = |q: &Joints, qd: &Joints, t: f64| arm.forward_dynamics(q, qd, &tau(t));
    let k1q = s.qd;
    let k1v = f(&s.q, &s.qd, t);
    let q2 = s.q + k1q * (h / 2.0);
    let v2 = s.qd + k1v * (h / 2.0);
    let k2v = f(&q2, &v2, t + h / 2.0);
    let q3 = s.q + v2 * (h / 2.0);
    let v3 = s.qd + k2v * (h / 2.0);
    let k3v = f(&q3, &v3, t + h / 2.0);
    let q4 = s.q + v3 * h;
    let v4 = s.qd + k3v * h;
    let k4v = f(&q4, &v4, t + h);
    ArmState {
        q: s.q + (k1q + v2 * 2.0 + v3 * 2.0 + v4) * (h / 6.0),
        qd: s.qd + (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (h / 6.0),
    }
}
