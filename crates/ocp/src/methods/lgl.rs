//! Legendre-Gauss-Lobatto pseudospectral collocation (global).
//!
//! N LGL nodes ξ_i on [−1, 1] (the ends and the roots of P'_{N−1}), mapped to
//! t_i = T(ξ_i + 1)/2, each with blocks (q, q̇, q̈, τ). The state is the degree
//! N−1 Lagrange polynomial through the nodes, differentiated by the LGL
//! differentiation matrix D:
//!
//! ```text
//!   ID(q_i, q̇_i, q̈_i) − τ_i = 0                      every node
//!   Σ_l D_il q_l − (T/2) q̇_i = 0,  Σ_l D_il q̇_l − (T/2) q̈_i = 0     every node
//! ```
//!
//! (the collocation rows are linear but dense over the nodes). The cost is the
//! LGL quadrature (T/2) Σ w_i ℓ(t_i), exact for polynomials of degree 2N−3.
//! Clearance check points evaluate the same global polynomial at interior
//! times, so each such row touches the q of every node.

use horizon_arm::Joints;

use super::scheme::Scheme;
use crate::assembly::{CostPoint, Rows};
use crate::layout::{Combo, Layout, PointVars};
use crate::problem::Ocp;

/// LGL pseudospectral collocation.
pub(crate) struct Lgl;

impl Scheme for Lgl {
    fn min_nodes(&self) -> usize {
        3
    }
    fn build(&self, ocp: &Ocp, nodes: usize) -> (Layout, Rows) {
        build(ocp, nodes)
    }
    fn q_combo(&self, layout: &Layout, k: usize, s: f64) -> Combo {
        q_combo(layout, k, s)
    }
    fn interpolate(&self, layout: &Layout, x: &[f64], k: usize, s: f64) -> (Joints, Joints, Joints) {
        interpolate(layout, x, k, s)
    }
}

/// LGL nodes (ascending) and quadrature weights on [−1, 1] for `count` >= 2 points.
pub fn lgl_nodes(count: usize) -> (Vec<f64>, Vec<f64>) {
    let nd = count - 1; // polynomial degree
    let mut x: Vec<f64> = (0..count).map(|i| (std::f64::consts::PI * i as f64 / nd as f64).cos()).collect();
    let mut pn = vec![0.0; count];
    for _ in 0..100 {
        let mut delta: f64 = 0.0;
        for i in 0..count {
            let xi = x[i];
            let (mut p0, mut p1) = (1.0, xi);
            for k in 2..=nd {
                let p2 = ((2 * k - 1) as f64 * xi * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            // p1 = P_nd(x), p0 = P_{nd−1}(x)
            let pnm1 = if nd == 1 { 1.0 } else { p0 };
            let step = (xi * p1 - pnm1) / (count as f64 * p1);
            x[i] = xi - step;
            pn[i] = p1;
            delta = delta.max(step.abs());
        }
        if delta < 1e-15 {
            break;
        }
    }
    // Recompute P_nd at the final nodes for the weights.
    for i in 0..count {
        pn[i] = legendre(nd, x[i]);
    }
    let w: Vec<f64> = pn.iter().map(|p| 2.0 / (nd as f64 * count as f64 * p * p)).collect();
    let mut idx: Vec<usize> = (0..count).collect();
    idx.sort_by(|&a, &b| x[a].partial_cmp(&x[b]).unwrap());
    let xs: Vec<f64> = idx.iter().map(|&i| x[i]).collect();
    let ws: Vec<f64> = idx.iter().map(|&i| w[i]).collect();
    let mut xs = xs;
    xs[0] = -1.0;
    xs[count - 1] = 1.0;
    (xs, ws)
}

/// P_k(x) by the three-term recurrence.
pub fn legendre(k: usize, x: f64) -> f64 {
    if k == 0 {
        return 1.0;
    }
    let (mut p0, mut p1) = (1.0, x);
    for j in 2..=k {
        let p2 = ((2 * j - 1) as f64 * x * p1 - (j - 1) as f64 * p0) / j as f64;
        p0 = p1;
        p1 = p2;
    }
    p1
}

/// The LGL differentiation matrix (row-major, count × count).
pub fn lgl_differentiation(xs: &[f64]) -> Vec<Vec<f64>> {
    let count = xs.len();
    let nd = count - 1;
    let p: Vec<f64> = xs.iter().map(|&x| legendre(nd, x)).collect();
    let mut d = vec![vec![0.0; count]; count];
    for i in 0..count {
        for j in 0..count {
            d[i][j] = if i != j {
                p[i] / (p[j] * (xs[i] - xs[j]))
            } else if i == 0 {
                -((nd * (nd + 1)) as f64) / 4.0
            } else if i == nd {
                ((nd * (nd + 1)) as f64) / 4.0
            } else {
                0.0
            };
        }
    }
    d
}

/// Lagrange basis values ℓ_l(t) of the nodes `ts` at t (barycentric form).
pub fn lagrange_basis(ts: &[f64], t: f64) -> Vec<f64> {
    let m = ts.len();
    for (l, &tl) in ts.iter().enumerate() {
        if t == tl {
            let mut e = vec![0.0; m];
            e[l] = 1.0;
            return e;
        }
    }
    let bw: Vec<f64> =
        (0..m).map(|l| 1.0 / (0..m).filter(|&j| j != l).map(|j| ts[l] - ts[j]).product::<f64>()).collect();
    let terms: Vec<f64> = (0..m).map(|l| bw[l] / (t - ts[l])).collect();
    let s: f64 = terms.iter().sum();
    terms.iter().map(|v| v / s).collect()
}

/// Builds the LGL rows (without clearance rows).
fn build(ocp: &Ocp, nodes: usize) -> (Layout, Rows) {
    let n = ocp.n();
    let tf = ocp.duration;
    let (xs, ws) = lgl_nodes(nodes);
    let times: Vec<f64> = xs.iter().map(|x| 0.5 * tf * (x + 1.0)).collect();
    let d = lgl_differentiation(&xs);
    let layout = Layout::collocation(n, &times, (0..nodes).collect());
    let mut tr = Rows::new(&layout);
    tr.set_collocation_bounds(&layout, ocp);
    let p = &layout.points;
    for pt in p {
        tr.add_id(pt.q, pt.qd.unwrap(), pt.a.unwrap(), pt.tau.unwrap());
    }
    let mut terms = Vec::with_capacity(nodes + 1);
    for i in 0..nodes {
        for (state, deriv) in [(0usize, 1usize), (1, 2)] {
            let off = |pt: &PointVars, which: usize| match which {
                0 => pt.q,
                1 => pt.qd.unwrap(),
                _ => pt.a.unwrap(),
            };
            for j in 0..n {
                terms.clear();
                for l in 0..nodes {
                    terms.push((off(&p[l], state) + j, d[i][l]));
                }
                terms.push((off(&p[i], deriv) + j, -0.5 * tf));
                tr.add_linear(&terms, 0.0, 0.0);
            }
        }
    }
    for (i, pt) in p.iter().enumerate() {
        tr.cost.push(CostPoint {
            t: pt.t,
            w: 0.5 * tf * ws[i],
            q: Combo::block(pt.q),
            tau: pt.tau,
            r: ocp.reference_at(pt.t).map(|r| [r.x, r.y]),
        });
    }
    tr.set_collocation_terminal(&layout, ocp);
    (layout, tr)
}

fn node_times(layout: &Layout) -> Vec<f64> {
    layout.points.iter().map(|p| p.t).collect()
}

/// q at fraction s of interval k (the global polynomial).
fn q_combo(layout: &Layout, k: usize, s: f64) -> Combo {
    let ts = node_times(layout);
    let t = ts[k] + s * (ts[k + 1] - ts[k]);
    let l = lagrange_basis(&ts, t);
    Combo::new(layout.points.iter().zip(l).map(|(p, c)| (p.q, c)))
}

/// (q, q̇, τ) at fraction s of interval k.
fn interpolate(layout: &Layout, x: &[f64], k: usize, s: f64) -> (Joints, Joints, Joints) {
    let n = layout.n;
    let ts = node_times(layout);
    let t = ts[k] + s * (ts[k + 1] - ts[k]);
    let l = lagrange_basis(&ts, t);
    let mut q = Joints::zeros();
    let mut qd = Joints::zeros();
    let mut tau = Joints::zeros();
    for (p, c) in layout.points.iter().zip(l) {
        for i in 0..n {
            q[i] += c * x[p.q + i];
            qd[i] += c * x[p.qd.unwrap() + i];
            tau[i] += c * x[p.tau.unwrap() + i];
        }
    }
    (q, qd, tau)
}
