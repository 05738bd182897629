//! Hermite-Simpson collocation, *separated* form, implicit dynamics.
//!
//! Points: nodes t_k and interval midpoints t_{k+½}, interleaved (even
//! points are nodes), each with blocks (q, q̇, q̈, τ); the midpoint state and
//! control are variables of their own (separated HS). Rows per interval, with
//! x = (q, q̇) and f = (q̇, q̈):
//!
//! ```text
//!   ID(q, q̇, q̈) − τ = 0                               at every point
//!   x_{k+1} − x_k − (h/6)(f_k + 4 f_{k+½} + f_{k+1}) = 0     Simpson
//!   x_{k+½} − (x_k + x_{k+1})/2 − (h/8)(f_k − f_{k+1}) = 0   Hermite
//! ```
//!
//! all linear in the variables — the nonlinearity is again only pointwise
//! inverse dynamics. The cost is Simpson's rule (weights h/6, 4h/6, h/6).
//!
//! Interpolant: q is the cubic Hermite polynomial of (q_k, q̇_k, q_{k+1},
//! q̇_{k+1}) (whose midpoint value and slope are q_{k+½}, q̇_{k+½} by the rows
//! above); q̇ the cubic Hermite of (q̇, q̈); τ the quadratic through the
//! three points.

use horizon_arm::Joints;

use super::scheme::Scheme;
use crate::assembly::{CostPoint, Rows};
use crate::layout::{Combo, Layout};
use crate::problem::Ocp;

/// Hermite-Simpson collocation (separated).
pub(crate) struct HermiteSimpson;

impl Scheme for HermiteSimpson {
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

/// Builds the Hermite-Simpson rows (without clearance rows).
fn build(ocp: &Ocp, nodes: usize) -> (Layout, Rows) {
    let n = ocp.n();
    let intervals = nodes - 1;
    let h = ocp.duration / intervals as f64;
    let count = 2 * intervals + 1;
    let times: Vec<f64> = (0..count).map(|p| p as f64 * 0.5 * h).collect();
    let layout = Layout::collocation(n, &times, (0..nodes).map(|k| 2 * k).collect());
    let mut tr = Rows::new(&layout);
    tr.set_collocation_bounds(&layout, ocp);
    let p = &layout.points;
    for pt in p {
        tr.add_id(pt.q, pt.qd.unwrap(), pt.a.unwrap(), pt.tau.unwrap());
    }
    for k in 0..intervals {
        let (a, m, b) = (&p[2 * k], &p[2 * k + 1], &p[2 * k + 2]);
        // (state block, its derivative block) pairs: (q, q̇) and (q̇, q̈).
        for (xa, xm, xb, fa, fm, fb) in [
            (a.q, m.q, b.q, a.qd.unwrap(), m.qd.unwrap(), b.qd.unwrap()),
            (a.qd.unwrap(), m.qd.unwrap(), b.qd.unwrap(), a.a.unwrap(), m.a.unwrap(), b.a.unwrap()),
        ] {
            for i in 0..n {
                tr.add_linear(
                    &[(xb + i, 1.0), (xa + i, -1.0), (fa + i, -h / 6.0), (fm + i, -4.0 * h / 6.0), (fb + i, -h / 6.0)],
                    0.0,
                    0.0,
                );
                tr.add_linear(
                    &[(xm + i, 1.0), (xa + i, -0.5), (xb + i, -0.5), (fa + i, -h / 8.0), (fb + i, h / 8.0)],
                    0.0,
                    0.0,
                );
            }
        }
    }
    for (j, pt) in p.iter().enumerate() {
        let w = if j % 2 == 1 {
            4.0 * h / 6.0
        } else if j == 0 || j == count - 1 {
            h / 6.0
        } else {
            2.0 * h / 6.0
        };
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

use horizon_arm::hermite::basis as hermite;

/// q at fraction s of interval k (cubic Hermite).
fn q_combo(layout: &Layout, k: usize, s: f64) -> Combo {
    let (a, b) = (&layout.points[2 * k], &layout.points[2 * k + 2]);
    let h = b.t - a.t;
    let c = hermite(s);
    Combo::new([(a.q, c[0]), (a.qd.unwrap(), c[1] * h), (b.q, c[2]), (b.qd.unwrap(), c[3] * h)])
}

/// (q, q̇, τ) at fraction s of interval k.
fn interpolate(layout: &Layout, x: &[f64], k: usize, s: f64) -> (Joints, Joints, Joints) {
    let n = layout.n;
    let (a, m, b) = (&layout.points[2 * k], &layout.points[2 * k + 1], &layout.points[2 * k + 2]);
    let h = b.t - a.t;
    let c = hermite(s);
    let l = [2.0 * (s - 0.5) * (s - 1.0), -4.0 * s * (s - 1.0), 2.0 * s * (s - 0.5)];
    let mut q = Joints::zeros();
    let mut qd = Joints::zeros();
    let mut tau = Joints::zeros();
    for i in 0..n {
        let (qa, qb) = (x[a.q + i], x[b.q + i]);
        let (va, vb) = (x[a.qd.unwrap() + i], x[b.qd.unwrap() + i]);
        let (aa, ab) = (x[a.a.unwrap() + i], x[b.a.unwrap() + i]);
        q[i] = c[0] * qa + c[1] * h * va + c[2] * qb + c[3] * h * vb;
        qd[i] = c[0] * va + c[1] * h * aa + c[2] * vb + c[3] * h * ab;
        tau[i] = l[0] * x[a.tau.unwrap() + i] + l[1] * x[m.tau.unwrap() + i] + l[2] * x[b.tau.unwrap() + i];
    }
    (q, qd, tau)
}

/// q alone of [`interpolate`] (the same operations).
fn interpolate_q(layout: &Layout, x: &[f64], k: usize, s: f64) -> Joints {
    let n = layout.n;
    let mut q = Joints::zeros();
    let (a, b) = (&layout.points[2 * k], &layout.points[2 * k + 2]);
    let h = b.t - a.t;
    let c = hermite(s);
    for i in 0..n {
        let (qa, qb) = (x[a.q + i], x[b.q + i]);
        let (va, vb) = (x[a.qd.unwrap() + i], x[b.qd.unwrap() + i]);
        q[i] = c[0] * qa + c[1] * h * va + c[2] * qb + c[3] * h * vb;
    }
    q
}
