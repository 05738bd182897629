//! Trapezoidal collocation in implicit (inverse-dynamics) form.
//!
//! N nodes t_k = k h, h = T/(N−1), each with blocks (q, q̇, q̈, τ). Rows:
//!
//! ```text
//!   ID(q_k, q̇_k, q̈_k) − τ_k = 0                          every node (n rows)
//!   q_{k+1} − q_k − (h/2)(q̇_k + q̇_{k+1}) = 0              every interval
//!   q̇_{k+1} − q̇_k − (h/2)(q̈_k + q̈_{k+1}) = 0             every interval
//! ```
//!
//! Since M(q) is invertible, ID(q, q̇, q̈) = τ ⇔ q̈ = FD(q, q̇, τ): at a feasible
//! point this is exactly the explicit trapezoidal scheme, but all collocation
//! rows are linear and the only nonlinear dynamics rows are pointwise RNEA
//! evaluations. The cost is the trapezoidal rule over the nodes.
//!
//! Interpolant (Betts): ẋ is linear between nodes, so
//! q(t_k+σ) = q_k + q̇_k σ + (q̇_{k+1} − q̇_k) σ²/(2h) (quadratic, linear in the
//! variables: clearance check points use it), q̇ likewise from q̈, τ linear.

use horizon_arm::Joints;

use super::scheme::Scheme;
use crate::assembly::{CostPoint, Rows};
use crate::layout::{Combo, Layout};
use crate::problem::Ocp;

/// Trapezoidal collocation.
pub(crate) struct Trapezoidal;

impl Scheme for Trapezoidal {
    fn build(&self, ocp: &Ocp, nodes: usize) -> (Layout, Rows) {
        build(ocp, nodes)
    }
    fn q_combo(&self, layout: &Layout, k: usize, s: f64) -> Combo {
        q_combo(layout, k, s)
    }
    fn interpolate(&self, layout: &Layout, x: &[f64], k: usize, s: f64) -> (Joints, Joints, Joints) {
        interpolate(layout, x, k, s)
    }
    fn interpolate_q(&self, layout: &Layout, x: &[f64], k: usize, s: f64) -> Joints {
        interpolate_q(layout, x, k, s)
    }
}

/// Builds the trapezoidal rows (without clearance rows).
fn build(ocp: &Ocp, nodes: usize) -> (Layout, Rows) {
    let n = ocp.n();
    let h = ocp.duration / (nodes - 1) as f64;
    let times: Vec<f64> = (0..nodes).map(|k| k as f64 * h).collect();
    let layout = Layout::collocation(n, &times, (0..nodes).collect());
    let mut tr = Rows::new(&layout);
    tr.set_collocation_bounds(&layout, ocp);
    let p = &layout.points;
    for pt in p {
        tr.add_id(pt.q, pt.qd.unwrap(), pt.a.unwrap(), pt.tau.unwrap());
    }
    for k in 0..nodes - 1 {
        let (a, b) = (&p[k], &p[k + 1]);
        for i in 0..n {
            tr.add_linear(
                &[(b.q + i, 1.0), (a.q + i, -1.0), (a.qd.unwrap() + i, -0.5 * h), (b.qd.unwrap() + i, -0.5 * h)],
                0.0,
                0.0,
            );
            tr.add_linear(
                &[
                    (b.qd.unwrap() + i, 1.0),
                    (a.qd.unwrap() + i, -1.0),
                    (a.a.unwrap() + i, -0.5 * h),
                    (b.a.unwrap() + i, -0.5 * h),
                ],
                0.0,
                0.0,
            );
        }
    }
    for (k, pt) in p.iter().enumerate() {
        let w = if k == 0 || k == nodes - 1 { 0.5 * h } else { h };
        tr.cost.push(CostPoint {
            t: pt.t,
            w,
            q: Combo::block(pt.q),
            tau: pt.tau,
            r: ocp.reference_at(pt.t).map(|r| [r.x, r.y]),
        });
    }
    tr.set_collocation_terminal(&layout, ocp);
    (layout, tr)
}

/// q at fraction s of interval k (the quadratic interpolant).
fn q_combo(layout: &Layout, k: usize, s: f64) -> Combo {
    let (a, b) = (&layout.points[k], &layout.points[k + 1]);
    let h = b.t - a.t;
    let sig = s * h;
    Combo::new([(a.q, 1.0), (a.qd.unwrap(), sig - sig * sig / (2.0 * h)), (b.qd.unwrap(), sig * sig / (2.0 * h))])
}

/// (q, q̇, τ) at fraction s of interval k.
fn interpolate(layout: &Layout, x: &[f64], k: usize, s: f64) -> (Joints, Joints, Joints) {
    let n = layout.n;
    let (a, b) = (&layout.points[k], &layout.points[k + 1]);
    let h = b.t - a.t;
    let sig = s * h;
    let c = sig * sig / (2.0 * h);
    let mut q = Joints::zeros();
    let mut qd = Joints::zeros();
    let mut tau = Joints::zeros();
    for i in 0..n {
        let (va, vb) = (x[a.qd.unwrap() + i], x[b.qd.unwrap() + i]);
        let (aa, ab) = (x[a.a.unwrap() + i], x[b.a.unwrap() + i]);
        q[i] = x[a.q + i] + va * sig + (vb - va) * c;
        qd[i] = va + aa * sig + (ab - aa) * c;
        tau[i] = (1.0 - s) * x[a.tau.unwrap() + i] + s * x[b.tau.unwrap() + i];
    }
    (q, qd, tau)
}

/// q alone of [`interpolate`] (the same operations).
fn interpolate_q(layout: &Layout, x: &[f64], k: usize, s: f64) -> Joints {
    let n = layout.n;
    let mut q = Joints::zeros();
    let (a, b) = (&layout.points[k], &layout.points[k + 1]);
    let h = b.t - a.t;
    let sig = s * h;
    let c = sig * sig / (2.0 * h);
    for i in 0..n {
        let (va, vb) = (x[a.qd.unwrap() + i], x[b.qd.unwrap() + i]);
        q[i] = x[a.q + i] + va * sig + (vb - va) * c;
    }
    q
}
