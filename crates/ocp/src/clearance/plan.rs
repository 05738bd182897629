//! The check plan: which fractions of each interval carry a clearance
//! check, and the adaptive count per interval (the sweep bound of the
//! module doc of [`crate::clearance`]).

use horizon_arm::{Arm, MAX_LINKS};

use super::ClearanceOptions;
use crate::methods::Interpolant;
use crate::problem::Ocp;

/// Check-point fractions s ∈ (0, 1) per interval (sorted).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct CheckPlan {
    /// Per interval, the sorted fractions s ∈ (0, 1) of its check points.
    pub fractions: Vec<Vec<f64>>,
}

impl CheckPlan {
    /// No check points between nodes.
    pub fn nodes_only(intervals: usize) -> Self {
        CheckPlan { fractions: vec![Vec::new(); intervals] }
    }
    /// `m` evenly spaced points in every interval.
    pub fn uniform(intervals: usize, m: usize) -> Self {
        CheckPlan { fractions: vec![even(m); intervals] }
    }
    /// Total number of check points.
    pub fn total(&self) -> usize {
        self.fractions.iter().map(Vec::len).sum()
    }
    /// Raises interval k to at least m evenly spaced points (keeping extra
    /// refinement points); returns whether anything changed.
    pub fn ensure(&mut self, k: usize, m: usize) -> bool {
        let cur = &mut self.fractions[k];
        let even_now = cur.len();
        if m <= even_now {
            return false;
        }
        let mut v = even(m);
        // Keep points not close to the new even grid.
        for &s in cur.iter() {
            if v.iter().all(|&e| (e - s).abs() > 0.25 / (m + 1) as f64) {
                v.push(s);
            }
        }
        v.sort_by(|a, b| a.partial_cmp(b).unwrap());
        *cur = v;
        true
    }
    /// Adds the point s to interval k unless one is already within `eps`.
    pub fn add(&mut self, k: usize, s: f64, eps: f64) -> bool {
        let cur = &mut self.fractions[k];
        if cur.iter().any(|&e| (e - s).abs() < eps) || s <= 0.0 || s >= 1.0 {
            return false;
        }
        cur.push(s);
        cur.sort_by(|a, b| a.partial_cmp(b).unwrap());
        true
    }
}

fn even(m: usize) -> Vec<f64> {
    (1..=m).map(|j| j as f64 / (m + 1) as f64).collect()
}

/// R_{i,L}: a bound on the distance from joint i to any point of link L's ellipse.
fn reach_bound(arm: &Arm, i: usize, link: usize, radius: f64) -> f64 {
    let e = arm.link(link).ellipse;
    let mut d = 0.0;
    for m in i..link {
        d += arm.link(m).length;
    }
    d + e.center.abs() + e.a.max(e.b) + radius
}

/// Adaptive check-point counts per interval from the trajectory x (its
/// interpolant on `tr`): the largest over active (link, obstacle) pairs.
pub(crate) fn adaptive_counts(tr: Interpolant<'_>, ocp: &Ocp, x: &[f64], opts: &ClearanceOptions) -> Vec<usize> {
    let n = ocp.n();
    let intervals = tr.num_intervals();
    let sub = 16;
    let mut out = vec![0; intervals];
    for (k, o) in out.iter_mut().enumerate() {
        let (t0, t1) = tr.interval_span(k);
        let mut tv = [0.0; MAX_LINKS];
        let mut prev = tr.interpolate_q(x, k, 0.0);
        for s in 1..=sub {
            let q = tr.interpolate_q(x, k, s as f64 / sub as f64);
            for i in 0..n {
                tv[i] += (q[i] - prev[i]).abs();
            }
            prev = q;
        }
        let mut m_max = 0;
        for j in 0..ocp.obstacles.len() {
            let pts = ocp.obstacle_polyline(j, t0, t1);
            let travel: f64 = pts.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
            let r = ocp.obstacles[j].radius;
            for link in 0..n {
                if !ocp.link_active(link, j, t0, t1) {
                    continue;
                }
                let sweep: f64 = (0..=link).map(|i| reach_bound(&ocp.arm, i, link, r) * tv[i]).sum::<f64>() + travel;
                let b = ocp.arm.link(link).ellipse.b + r;
                let m = (sweep / (opts.sweep_fraction * b)).ceil() as usize;
                let m = m.saturating_sub(1).clamp(opts.min_points, opts.max_points);
                m_max = m_max.max(m);
            }
        }
        *o = m_max;
    }
    out
}
