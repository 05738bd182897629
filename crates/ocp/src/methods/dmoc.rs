//! DMOC: discrete mechanics and optimal control (Ober-Blöbaum, Junge &
//! Marsden 2011).
//!
//! Variables: configurations q₀ … q_{N−1} and one torque τ_{k+½} per interval
//! (piecewise constant), h = T/(N−1). With the midpoint discrete Lagrangian
//! L_d(q_k, q_{k+1}) = h L((q_k+q_{k+1})/2, (q_{k+1}−q_k)/h), L = ½q̇ᵀM(q)q̇ − V(q),
//! and midpoint forcing f⁻_k = f⁺_k = (h/2) τ_{k+½}, the constraints are
//!
//! ```text
//!   start Legendre   M(q₀) q̇_s + D₁L_d(q₀, q₁) + f⁻₀ = 0                 (p₀ = −D₁L_d − f⁻₀)
//!   forced DEL       D₂L_d(q_{k−1}, q_k) + D₁L_d(q_k, q_{k+1}) + f⁺_{k−1} + f⁻_k = 0,  k = 1 … N−2
//!   end Legendre     M(q_{N−1}) q̇_f − D₂L_d(q_{N−2}, q_{N−1}) − f⁺_{N−2} = 0    (only if q̇_f is given)
//!   velocity bounds  q̇_lo <= (q_{k+1} − q_k)/h <= q̇_hi                    (linear rows)
//! ```
//!
//! each DEL equation a separate vector constraint (the thesis summed them into
//! one). The cost is the collocation methods' cost by the midpoint rule:
//! Σ h ℓ(t_{k+½}, (q_k+q_{k+1})/2, τ_{k+½}); a terminal velocity penalty uses
//! (q_{N−1} − q_{N−2})/h.
//!
//! The rows themselves, with their derivatives (dual, hyper-dual and
//! hyper-hyper-dual passes through L_d), are `assembly::DmocRows`.
//!
//! Node velocities for the report come from the discrete Legendre transforms
//! p_k = D₂L_d(q_{k−1}, q_k) + f⁺_{k−1} (p₀ from the start transform), q̇ = M⁻¹p;
//! between nodes q is linear, τ held.

use horizon_arm::{Arm, Joints};

use super::scheme::{joints, Scheme};
use crate::assembly::{CostPoint, DmocInterval, DmocRows, Momentum, Rows, Terminal};
use crate::layout::{Combo, Layout};
use crate::problem::Ocp;

/// DMOC.
pub(crate) struct Dmoc;

impl Scheme for Dmoc {
    fn min_nodes(&self) -> usize {
        3
    }
    fn build(&self, ocp: &Ocp, nodes: usize) -> (Layout, Rows) {
        build(ocp, nodes)
    }
    fn set_bounds(&self, rows: &mut Rows, layout: &Layout, ocp: &Ocp) {
        set_bounds(rows, layout, ocp);
    }
    fn q_combo(&self, layout: &Layout, k: usize, s: f64) -> Combo {
        Combo::new([(layout.points[k].q, 1.0 - s), (layout.points[k + 1].q, s)])
    }
    /// q linear, q̇ the interval's constant velocity, τ held.
    fn interpolate(&self, layout: &Layout, x: &[f64], k: usize, s: f64) -> (Joints, Joints, Joints) {
        let n = layout.n;
        let (a, b) = (&layout.points[k], &layout.points[k + 1]);
        let h = b.t - a.t;
        let mut q = Joints::zeros();
        let mut qd = Joints::zeros();
        let mut tau = Joints::zeros();
        for i in 0..n {
            q[i] = (1.0 - s) * x[a.q + i] + s * x[b.q + i];
            qd[i] = (x[b.q + i] - x[a.q + i]) / h;
            tau[i] = x[a.tau.unwrap() + i];
        }
        (q, qd, tau)
    }
    fn interpolate_q(&self, layout: &Layout, x: &[f64], k: usize, s: f64) -> Joints {
        let n = layout.n;
        let mut q = Joints::zeros();
        let (a, b) = (&layout.points[k], &layout.points[k + 1]);
        for i in 0..n {
            q[i] = (1.0 - s) * x[a.q + i] + s * x[b.q + i];
        }
        q
    }
    /// q̇ from the discrete Legendre transforms, τ the torque of the
    /// following interval (the last node repeats the last interval's).
    fn node_states(&self, layout: &Layout, rows: &Rows, arm: &Arm, x: &[f64]) -> Vec<(f64, Joints, Joints, Joints)> {
        let qd = rows.dmoc.as_ref().expect("dmoc rows").node_velocities(arm, layout, x);
        (0..layout.num_nodes())
            .map(|k| {
                let p = layout.node(k);
                let tau = p.tau.unwrap_or_else(|| layout.node(k - 1).tau.unwrap());
                (p.t, joints(layout, x, p.q), qd[k], joints(layout, x, tau))
            })
            .collect()
    }
}

/// Builds the DMOC rows (without clearance rows) with `nodes` configurations.
fn build(ocp: &Ocp, nodes: usize) -> (Layout, Rows) {
    let n = ocp.n();
    let intervals = nodes - 1;
    let h = ocp.duration / intervals as f64;
    let times: Vec<f64> = (0..nodes).map(|k| k as f64 * h).collect();
    let layout = Layout::dmoc(n, &times);
    let mut tr = Rows::new(&layout);
    set_bounds(&mut tr, &layout, ocp);
    let (vl, vh) = ocp.arm.velocity_limits();
    let last = layout.points[nodes - 1].q;
    // Rows: start Legendre, DEL k = 1 … N−2, end Legendre.
    let has_end = ocp.goal.qd.is_some();
    let count = n * (nodes - 1) + if has_end { n } else { 0 };
    let first_row = tr.add_rows(count, 0.0, 0.0);
    let row_of_node = |k: usize| first_row + n * k; // start row is "node 0"
    let end_row = first_row + n * (nodes - 1);
    let mut ivs = Vec::with_capacity(intervals);
    for k in 0..intervals {
        let (d2_row, d2_sign) = if k < nodes - 2 {
            (Some(row_of_node(k + 1)), 1.0)
        } else if has_end {
            (Some(end_row), -1.0)
        } else {
            (None, 0.0)
        };
        ivs.push(DmocInterval {
            q0: layout.points[k].q,
            q1: layout.points[k + 1].q,
            tau: layout.points[k].tau.expect("torque block"),
            d1_row: row_of_node(k),
            d2_row,
            d2_sign,
        });
    }
    let mut momenta = vec![Momentum { row: first_row, q: layout.points[0].q, v: ocp.start.qd }];
    if let Some(qd) = ocp.goal.qd {
        momenta.push(Momentum { row: end_row, q: last, v: qd });
    }
    tr.dmoc = Some(DmocRows { h, n, first_row, rows: count, intervals: ivs, momenta });
    // Velocity bounds on the interval velocities.
    for k in 0..intervals {
        let (a, b) = (layout.points[k].q, layout.points[k + 1].q);
        for i in 0..n {
            if vl[i].is_finite() || vh[i].is_finite() {
                tr.add_linear(&[(b + i, 1.0 / h), (a + i, -1.0 / h)], vl[i], vh[i]);
            }
        }
    }
    // Cost by the midpoint rule.
    for k in 0..intervals {
        let tm = times[k] + 0.5 * h;
        tr.cost.push(CostPoint {
            t: tm,
            w: h,
            q: Combo::new([(layout.points[k].q, 0.5), (layout.points[k + 1].q, 0.5)]),
            tau: layout.points[k].tau,
            r: ocp.reference_at(tm).map(|p| [p.x, p.y]),
        });
    }
    if ocp.penalty.is_some() {
        tr.terminal = Some(Terminal {
            q: Combo::block(last),
            qd: Combo::new([(last, 1.0 / h), (layout.points[nodes - 2].q, -1.0 / h)]),
        });
    }
    (layout, tr)
}

/// Variable bounds: q and τ within limits, q₀ fixed, the goal q fixed if given.
fn set_bounds(tr: &mut Rows, layout: &Layout, ocp: &Ocp) {
    let (ql, qh) = ocp.arm.position_limits();
    let (tl, th) = ocp.arm.torque_limits();
    let pts = &layout.points;
    for (k, p) in pts.iter().enumerate() {
        tr.bound_block(p.q, &ql, &qh);
        if let Some(t) = p.tau {
            tr.bound_block(t, &tl, &th);
        }
        if k == 0 {
            tr.fix_block(p.q, &ocp.start.q);
        }
    }
    if let Some(q) = ocp.goal.q {
        tr.fix_block(pts[pts.len() - 1].q, &q);
    }
}
