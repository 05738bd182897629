//! The straight-line initial guess.
//!
//! q moves on the straight line in joint space from the start to the goal
//! configuration (the start is held when no goal q is given), q̇ is the line's
//! constant slope, q̈ = 0, and τ is the torque that holds the pose against
//! gravity (zero for a horizontal arm). Entries fixed by their bounds (start
//! and goal) take the bound value; everything is clamped into its bounds.

use horizon_arm::Joints;

use crate::problem::Ocp;
use crate::transcription::Transcription;

/// The straight-line guess for `tr`'s layout.
pub fn straight_line(tr: &Transcription, ocp: &Ocp) -> Vec<f64> {
    let n = ocp.n();
    let q0 = ocp.start.q;
    let q1 = ocp.goal_q().unwrap_or(q0);
    let tf = ocp.duration;
    let slope: Joints = (q1 - q0) / tf;
    let mut x = vec![0.0; tr.layout.num_vars];
    let pts = tr.layout.points.clone();
    for (k, p) in pts.iter().enumerate() {
        let s = (p.t / tf).clamp(0.0, 1.0);
        let q = q0 + (q1 - q0) * s;
        let mut put = |o: usize, v: &Joints| x[o..o + n].copy_from_slice(&v.as_slice()[..n]);
        put(p.q, &q);
        if let Some(o) = p.qd {
            put(o, &slope);
        }
        if let Some(o) = p.a {
            put(o, &Joints::zeros());
        }
        if let Some(o) = p.tau {
            // DMOC: the torque of the interval after the point, at its midpoint.
            let qm = if p.qd.is_none() && k + 1 < pts.len() {
                let s2 = (0.5 * (p.t + pts[k + 1].t) / tf).clamp(0.0, 1.0);
                q0 + (q1 - q0) * s2
            } else {
                q
            };
            put(o, &ocp.arm.gravity_torque(&qm));
        }
    }
    let (lo, hi) = tr.variable_bounds();
    for i in 0..x.len() {
        x[i] = x[i].max(lo[i]).min(hi[i]);
    }
    x
}

/// A guess for `tr`'s layout from the trajectory `x` of another
/// transcription `from` of the same problem (coarse-to-fine warm start):
/// q, q̇ and τ are `from`'s interpolant at each point's time, q̈ the forward
/// dynamics there; DMOC's τ_{k+½} is taken at the interval's midpoint.
/// Everything is clamped into its bounds.
pub fn from_trajectory(tr: &Transcription, ocp: &Ocp, from: &Transcription, x: &[f64]) -> Vec<f64> {
    let n = ocp.n();
    let m = from.num_intervals();
    let tf = ocp.duration;
    let at = |t: f64| {
        let t = t.clamp(0.0, tf);
        let k = (0..m).find(|&k| t <= from.interval_span(k).1).unwrap_or(m - 1);
        let (t0, t1) = from.interval_span(k);
        from.interpolate(x, k, ((t - t0) / (t1 - t0)).clamp(0.0, 1.0))
    };
    let mut out = vec![0.0; tr.layout.num_vars];
    let pts = &tr.layout.points;
    for (k, p) in pts.iter().enumerate() {
        let (q, qd, tau) = at(p.t);
        let mut put = |o: usize, v: &Joints| out[o..o + n].copy_from_slice(&v.as_slice()[..n]);
        put(p.q, &q);
        if let Some(o) = p.qd {
            put(o, &qd);
        }
        if let Some(o) = p.a {
            put(o, &ocp.arm.forward_dynamics(&q, &qd, &tau));
        }
        if let Some(o) = p.tau {
            let tau = if p.qd.is_none() && k + 1 < pts.len() { at(0.5 * (p.t + pts[k + 1].t)).2 } else { tau };
            put(o, &tau);
        }
    }
    let (lo, hi) = tr.variable_bounds();
    for i in 0..out.len() {
        out[i] = out[i].max(lo[i]).min(hi[i]);
    }
    out
}
