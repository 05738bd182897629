//! The dense check: the clearance along the densely sampled interpolant,
//! its local minima below the tolerance (where the refinement adds check
//! points) and the overall minimum (for the report).

use horizon_arm::{Arm, Joints, MAX_LINKS};

use crate::methods::Interpolant;
use crate::problem::Ocp;

/// Minimum clearance over all links and obstacles for configuration q at time t.
/// No allocation: the obstacles are taken one at a time (the dense check
/// calls this thousands of times per refinement round).
pub fn min_clearance(arm: &Arm, ocp: &Ocp, q: &Joints, t: f64) -> f64 {
    (0..ocp.obstacles.len())
        .map(|j| arm.clearance(q, std::slice::from_ref(&ocp.obstacle_at(j, t))).value)
        .fold(f64::INFINITY, f64::min)
}

/// [`min_clearance`] of q at problem time t, bitwise: the same link
/// clearances compared the same way (`Arm::clearance`'s strict `<` from +∞
/// per obstacle, then `f64::min` over obstacles), but the frames of q are
/// computed once into `fr` (`frames_into`, the same values as `frames`)
/// instead of once per obstacle into a fresh, zero-filled `Frames`: the
/// dense check evaluates this at (samples + 1) points per interval.
fn sample_clearance(ocp: &Ocp, q: &Joints, t: f64, fr: &mut horizon_arm::kinematics::Frames<f64>) -> f64 {
    let arm = &ocp.arm;
    let n = arm.n();
    horizon_arm::kinematics::frames_into(arm, &q.as_slice()[..n], fr);
    let mut out = f64::INFINITY;
    for j in 0..ocp.obstacles.len() {
        let o = ocp.obstacle_at(j, t);
        let mut best = f64::INFINITY;
        for link in 0..n {
            let h = horizon_arm::clearance::link_clearance_generic(arm, fr, link, &o);
            if h < best {
                best = h;
            }
        }
        out = out.min(best);
    }
    out
}

/// Dense check of the interpolant: per interval, the local minima of the
/// clearance below −`tol` as (interval, fraction, value), refined by golden
/// section; and the overall minimum.
pub(crate) fn dense_violations(
    tr: Interpolant<'_>,
    ocp: &Ocp,
    x: &[f64],
    samples: usize,
    tol: f64,
) -> (Vec<(usize, f64, f64)>, f64) {
    let intervals = tr.num_intervals();
    let mut out = Vec::new();
    let mut overall = f64::INFINITY;
    // One frames buffer for all samples (see `sample_clearance`).
    let mut fr = horizon_arm::kinematics::frames(&ocp.arm, &[0.0; MAX_LINKS][..ocp.arm.n()]);
    let mut h_at = |k: usize, s: f64| {
        let (t0, t1) = tr.interval_span(k);
        let q = tr.interpolate_q(x, k, s);
        sample_clearance(ocp, &q, t0 + s * (t1 - t0), &mut fr)
    };
    // One sample buffer for the whole check (this runs after every
    // refinement round: no allocation per sample).
    let mut vals = Vec::with_capacity(samples + 1);
    for k in 0..intervals {
        vals.clear();
        vals.extend((0..=samples).map(|j| h_at(k, j as f64 / samples as f64)));
        for (j, &v) in vals.iter().enumerate() {
            overall = overall.min(v);
            let left = if j > 0 { vals[j - 1] } else { f64::INFINITY };
            let right = if j < samples { vals[j + 1] } else { f64::INFINITY };
            if v < -tol && v <= left && v <= right && j > 0 && j < samples {
                // Golden-section refine on [s_{j−1}, s_{j+1}].
                let (mut a, mut b) = ((j - 1) as f64 / samples as f64, (j + 1) as f64 / samples as f64);
                let g = 0.5 * (5f64.sqrt() - 1.0);
                let mut c = b - g * (b - a);
                let mut d = a + g * (b - a);
                let (mut fc, mut fd) = (h_at(k, c), h_at(k, d));
                for _ in 0..30 {
                    if fc < fd {
                        b = d;
                        d = c;
                        fd = fc;
                        c = b - g * (b - a);
                        fc = h_at(k, c);
                    } else {
                        a = c;
                        c = d;
                        fc = fd;
                        d = a + g * (b - a);
                        fd = h_at(k, d);
                    }
                }
                let s = 0.5 * (a + b);
                let v = h_at(k, s).min(v);
                overall = overall.min(v);
                out.push((k, s, v));
            }
        }
    }
    (out, overall)
}
