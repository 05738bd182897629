//! The trajectory of a solution x: the method's interpolant between the
//! nodes, the node states, the planned torque at a time, and x shifted in
//! time for a receding-horizon warm start.

use horizon_arm::Joints;

use super::Transcription;
use crate::layout::Combo;
use crate::methods::{self, Interpolant};

impl Transcription {
    /// The method's interpolant over this layout.
    pub(crate) fn interpolant(&self) -> Interpolant<'_> {
        Interpolant { scheme: methods::scheme(self.method), layout: &self.layout }
    }
    /// Number of intervals between nodes.
    pub fn num_intervals(&self) -> usize {
        self.interpolant().num_intervals()
    }
    /// Start and end time of interval k.
    pub fn interval_span(&self, k: usize) -> (f64, f64) {
        self.interpolant().interval_span(k)
    }
    /// q at fraction s ∈ [0, 1] of interval k on the method's own
    /// interpolant, as a linear combination of variable blocks.
    pub fn q_combo(&self, k: usize, s: f64) -> Combo {
        self.interpolant().q_combo(k, s)
    }
    /// q alone of [`Transcription::interpolate`] (bitwise the same): the
    /// dense clearance check samples only q, and interpolating q̇ and τ too
    /// would be a large part of its cost.
    pub fn interpolate_q(&self, x: &[f64], k: usize, s: f64) -> Joints {
        self.interpolant().interpolate_q(x, k, s)
    }
    /// (q, q̇, τ) at fraction s of interval k on the method's interpolant.
    /// (DMOC: q linear, q̇ the interval's constant velocity, τ held.)
    pub fn interpolate(&self, x: &[f64], k: usize, s: f64) -> (Joints, Joints, Joints) {
        self.interpolant().interpolate(x, k, s)
    }
    /// The interval containing problem time t and the fraction within it.
    pub fn locate(&self, t: f64) -> (usize, f64) {
        self.interpolant().locate(t)
    }
    /// Planned torque at problem time t (the method's control interpolant).
    pub fn torque_at(&self, x: &[f64], t: f64) -> Joints {
        let (k, s) = self.locate(t);
        self.interpolate(x, k, s).2
    }
    /// Node states (q, q̇, τ) of the solution x. DMOC: q̇ from the discrete
    /// Legendre transforms, τ the torque of the following interval (the last
    /// node repeats the last interval's).
    /// Node states (t, q, q̇, τ) of the solution x. DMOC: q̇ from the discrete
    /// Legendre transforms, τ the torque of the following interval (the last
    /// node repeats the last interval's).
    pub fn node_states(&self, x: &[f64]) -> Vec<(f64, Joints, Joints, Joints)> {
        methods::scheme(self.method).node_states(&self.layout, &self.rows, &self.arm, x)
    }

    /// The solution x shifted forward in time by `dt` (for a receding-horizon
    /// warm start): every point takes the interpolated trajectory at t + dt;
    /// past the end the final state is held. q̈ is interpolated linearly
    /// between the nodes' values.
    pub fn shifted(&self, x: &[f64], dt: f64) -> Vec<f64> {
        let n = self.n();
        let (_, tf) = self.interval_span(self.num_intervals() - 1);
        let mut out = x.to_vec();
        for p in &self.layout.points {
            let t = (p.t + dt).min(tf);
            let (k, s) = self.locate(t);
            let (q, qd, tau) = self.interpolate(x, k, s);
            out[p.q..p.q + n].copy_from_slice(&q.as_slice()[..n]);
            if let Some(o) = p.qd {
                out[o..o + n].copy_from_slice(&qd.as_slice()[..n]);
            }
            if let Some(o) = p.tau {
                out[o..o + n].copy_from_slice(&tau.as_slice()[..n]);
            }
            if let Some(o) = p.a {
                let (a0, a1) = (self.layout.node(k).a.unwrap(), self.layout.node(k + 1).a.unwrap());
                for i in 0..n {
                    out[o + i] = (1.0 - s) * x[a0 + i] + s * x[a1 + i];
                }
            }
        }
        out
    }
}
