//! The reference a plan gives at a time: cubic Hermite interpolation of the
//! horizon's q with q̇ as slopes (so q̇_ref and q̈_ref are its first and second
//! derivatives, [`horizon_arm::hermite`]), linear on τ and on per-node data.

use horizon_arm::{hermite, Joints};
use horizon_messages::Horizon;

/// One reference point of a plan.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct RefPoint {
    /// Reference joint angles q_ref (rad).
    pub q: Joints,
    /// Reference joint velocities q̇_ref (rad/s), the first derivative of q_ref.
    pub qd: Joints,
    /// Reference joint accelerations q̈_ref (rad/s²), the second derivative of q_ref.
    pub qdd: Joints,
    /// Feed-forward torques τ_plan (N m), linear between the nodes.
    pub tau: Joints,
    /// Segment k (t\[k\] ≤ s ≤ t\[k+1\]) the reference lies in, for
    /// interpolating per-node data (gains) like τ.
    pub seg: usize,
    /// The fraction of segment `seg` at s, in [0, 1].
    pub frac: f64,
}

/// Finds the segment k with t[k] ≤ s ≤ t[k+1] starting from `cursor`
/// (monotone in time, so amortised O(1)), and clamps s into the plan.
fn segment(h: &Horizon, s: f64, cursor: &mut usize) -> (usize, f64) {
    let m = h.nodes as usize;
    let s = s.clamp(h.t[0], h.t[m - 1]);
    let mut k = (*cursor).min(m - 2);
    while k > 0 && s < h.t[k] {
        k -= 1;
    }
    while k + 2 < m && s > h.t[k + 1] {
        k += 1;
    }
    *cursor = k;
    (k, s)
}

/// Interpolates a (validated) plan at `s` seconds after its `t0_ns`: cubic
/// Hermite on q with q̇ as slopes, linear on τ. Outside the node range the
/// end nodes are held.
pub fn interpolate(h: &Horizon, n: usize, s: f64, cursor: &mut usize) -> RefPoint {
    let (k, s) = segment(h, s, cursor);
    let (t0, t1) = (h.t[k], h.t[k + 1]);
    let dt = t1 - t0;
    let x = ((s - t0) / dt).clamp(0.0, 1.0);
    let [h00, h10, h01, h11] = hermite::basis(x);
    let [d00, d10, d01, d11] = hermite::basis_d1(x);
    let [s00, s10, s01, s11] = hermite::basis_d2(x);
    let mut r = RefPoint { seg: k, frac: x, ..RefPoint::default() };
    for i in 0..n {
        let (p0, p1) = (h.q[k][i], h.q[k + 1][i]);
        let (m0, m1) = (h.qd[k][i] * dt, h.qd[k + 1][i] * dt);
        r.q[i] = h00 * p0 + h10 * m0 + h01 * p1 + h11 * m1;
        r.qd[i] = (d00 * p0 + d10 * m0 + d01 * p1 + d11 * m1) / dt;
        r.qdd[i] = (s00 * p0 + s10 * m0 + s01 * p1 + s11 * m1) / (dt * dt);
        r.tau[i] = h.tau[k][i] + (h.tau[k + 1][i] - h.tau[k][i]) * x;
    }
    r
}
