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
//! Derivatives: the constraint values contain ∇L_d (dual numbers), the
//! Jacobian ∇²L_d (hyper-dual), and the exact Hessian of the Lagrangian the
//! third derivatives of L_d contracted with the multipliers: per interval the
//! multipliers of the rows that receive its D₁ and D₂ terms form a direction
//! w ∈ R^{2n}, and one hyper-hyper-dual pass per pair gives ∂³L_d[w, ·, ·].
//!
//! Node velocities for the report come from the discrete Legendre transforms
//! p_k = D₂L_d(q_{k−1}, q_k) + f⁺_{k−1} (p₀ from the start transform), q̇ = M⁻¹p;
//! between nodes q is linear, τ held.

use horizon_arm::{Arm, Joints, MAX_LINKS};

use crate::kernels::{self, DiscreteLagrangian, Kinetic};
use crate::layout::{Combo, Layout};
use crate::problem::Ocp;
use crate::transcription::{CostPoint, Sink, Terminal, Transcription};

#[derive(Clone, Copy, Debug)]
pub(crate) struct DmocInterval {
    q0: usize,
    q1: usize,
    tau: usize,
    /// Rows receiving +D₁L_d + (h/2)τ.
    d1_row: usize,
    /// Rows receiving sign·(D₂L_d + (h/2)τ), if any.
    d2_row: Option<usize>,
    d2_sign: f64,
}

/// The momentum term M(q)v̂ of a Legendre row.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Momentum {
    row: usize,
    q: usize,
    v: Joints,
}

/// All discrete Euler-Lagrange and Legendre rows.
#[derive(Clone, Debug)]
pub(crate) struct DmocRows {
    pub h: f64,
    n: usize,
    first_row: usize,
    rows: usize,
    intervals: Vec<DmocInterval>,
    momenta: Vec<Momentum>,
}

fn lagrangian(arm: &Arm, h: f64) -> DiscreteLagrangian<'_> {
    DiscreteLagrangian { arm, h }
}

impl DmocRows {
    fn y(&self, x: &[f64], iv: &DmocInterval) -> [f64; 2 * MAX_LINKS] {
        let n = self.n;
        let mut y = [0.0; 2 * MAX_LINKS];
        y[..n].copy_from_slice(&x[iv.q0..iv.q0 + n]);
        y[n..2 * n].copy_from_slice(&x[iv.q1..iv.q1 + n]);
        y
    }
    fn ym(&self, x: &[f64], m: &Momentum) -> [f64; 2 * MAX_LINKS] {
        let n = self.n;
        let mut y = [0.0; 2 * MAX_LINKS];
        y[..n].copy_from_slice(&x[m.q..m.q + n]);
        y[n..2 * n].copy_from_slice(&m.v.as_slice()[..n]);
        y
    }
    #[inline]
    fn var(&self, iv: &DmocInterval, j: usize) -> usize {
        if j < self.n {
            iv.q0 + j
        } else {
            iv.q1 + j - self.n
        }
    }

    pub(crate) fn constraints(&self, arm: &Arm, x: &[f64], g: &mut [f64]) {
        let n = self.n;
        g[self.first_row..self.first_row + self.rows].iter_mut().for_each(|v| *v = 0.0);
        let ld = lagrangian(arm, self.h);
        for iv in &self.intervals {
            let y = self.y(x, iv);
            for i in 0..n {
                let f = 0.5 * self.h * x[iv.tau + i];
                g[iv.d1_row + i] += kernels::first(&ld, &y[..2 * n], i) + f;
                if let Some(r2) = iv.d2_row {
                    g[r2 + i] += iv.d2_sign * (kernels::first(&ld, &y[..2 * n], n + i) + f);
                }
            }
        }
        let t = Kinetic { arm };
        for m in &self.momenta {
            let y = self.ym(x, m);
            for i in 0..n {
                g[m.row + i] += kernels::first(&t, &y[..2 * n], n + i);
            }
        }
    }

    pub(crate) fn visit_jacobian<S: Sink>(&self, arm: &Arm, x: &[f64], sink: &mut S) {
        let n = self.n;
        let ld = lagrangian(arm, self.h);
        let mut hm = [[0.0; 2 * MAX_LINKS]; 2 * MAX_LINKS];
        for iv in &self.intervals {
            let y = self.y(x, iv);
            for i in 0..2 * n {
                for j in 0..=i {
                    let v = kernels::second(&ld, &y[..2 * n], i, j);
                    hm[i][j] = v;
                    hm[j][i] = v;
                }
            }
            for i in 0..n {
                for j in 0..2 * n {
                    sink.push(iv.d1_row + i, self.var(iv, j), hm[i][j]);
                }
                sink.push(iv.d1_row + i, iv.tau + i, 0.5 * self.h);
            }
            if let Some(r2) = iv.d2_row {
                for i in 0..n {
                    for j in 0..2 * n {
                        sink.push(r2 + i, self.var(iv, j), iv.d2_sign * hm[n + i][j]);
                    }
                    sink.push(r2 + i, iv.tau + i, iv.d2_sign * 0.5 * self.h);
                }
            }
        }
        let t = Kinetic { arm };
        for m in &self.momenta {
            let y = self.ym(x, m);
            for i in 0..n {
                for j in 0..n {
                    sink.push(m.row + i, m.q + j, kernels::second(&t, &y[..2 * n], n + i, j));
                }
            }
        }
    }

    pub(crate) fn visit_hessian<S: Sink>(&self, arm: &Arm, x: &[f64], lambda: &[f64], sink: &mut S) {
        let n = self.n;
        let ld = lagrangian(arm, self.h);
        let mut w = [0.0; 2 * MAX_LINKS];
        for iv in &self.intervals {
            let y = self.y(x, iv);
            for i in 0..n {
                w[i] = lambda[iv.d1_row + i];
                w[n + i] = match iv.d2_row {
                    Some(r2) => iv.d2_sign * lambda[r2 + i],
                    None => 0.0,
                };
            }
            for i in 0..2 * n {
                for j in 0..=i {
                    sink.push(self.var(iv, i), self.var(iv, j), kernels::third(&ld, &y[..2 * n], &w[..2 * n], i, j));
                }
            }
        }
        let t = Kinetic { arm };
        for m in &self.momenta {
            let y = self.ym(x, m);
            for i in 0..n {
                w[i] = 0.0;
                w[n + i] = lambda[m.row + i];
            }
            for i in 0..n {
                for j in 0..=i {
                    sink.push(m.q + i, m.q + j, kernels::third(&t, &y[..2 * n], &w[..2 * n], i, j));
                }
            }
        }
    }
}

/// Builds the DMOC transcription (without clearance rows) with `nodes` configurations.
pub(crate) fn build(ocp: &Ocp, nodes: usize) -> Transcription {
    let n = ocp.n();
    let intervals = nodes - 1;
    let h = ocp.duration / intervals as f64;
    let times: Vec<f64> = (0..nodes).map(|k| k as f64 * h).collect();
    let layout = Layout::dmoc(n, &times);
    let mut tr =
        Transcription::new(horizon_scenario::Method::Dmoc, layout.clone(), &ocp.arm, ocp.w_u, ocp.w_e, ocp.penalty);
    set_bounds(&mut tr, ocp);
    let (_, _, vl, vh, _, _) = limits(&ocp.arm);
    let last = layout.points[nodes - 1].q;
    // Rows: start Legendre, DEL k = 1 … N−2, end Legendre.
    let has_end = ocp.goal.qd.is_some();
    let count = n * (nodes - 1) + if has_end { n } else { 0 };
    let first_row = tr.add_rows(count, 0.0, 0.0);
    let row_of_node = |k: usize| first_row + n * k; // start row is "node 0"
    let end_row = first_row + n * (nodes - 1);
    let mut ivs = Vec::with_capacity(intervals);
    for k in 0..intervals {
        let (d2_row, d2_sign) = if k + 1 <= nodes - 2 {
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
    tr
}

/// Variable bounds: q and τ within limits, q₀ fixed, the goal q fixed if given.
pub(crate) fn set_bounds(tr: &mut Transcription, ocp: &Ocp) {
    let (ql, qh, _, _, tl, th) = limits(&ocp.arm);
    let pts = tr.layout.points.clone();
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

impl DmocRows {
    /// New boundary velocities for the Legendre rows.
    pub(crate) fn set_velocities(&mut self, start: Joints, goal: Option<Joints>) {
        self.momenta[0].v = start;
        if let (Some(m), Some(v)) = (self.momenta.get_mut(1), goal) {
            m.v = v;
        }
    }
}

/// Joint, velocity and torque limits as vectors.
pub(crate) fn limits(arm: &Arm) -> (Joints, Joints, Joints, Joints, Joints, Joints) {
    let mut v = [Joints::zeros(); 6];
    for (i, l) in arm.links().iter().enumerate() {
        v[0][i] = l.q.lo;
        v[1][i] = l.q.hi;
        v[2][i] = l.qd.lo;
        v[3][i] = l.qd.hi;
        v[4][i] = l.tau.lo;
        v[5][i] = l.tau.hi;
    }
    (v[0], v[1], v[2], v[3], v[4], v[5])
}

/// q at fraction s of interval k: linear between configurations.
pub(crate) fn q_combo(layout: &Layout, k: usize, s: f64) -> Combo {
    Combo::new([(layout.points[k].q, 1.0 - s), (layout.points[k + 1].q, s)])
}

/// Node velocities from the discrete Legendre transforms.
pub(crate) fn node_velocities(tr: &Transcription, x: &[f64]) -> Vec<Joints> {
    let d = tr.dmoc.as_ref().expect("dmoc rows");
    let n = tr.n();
    let arm = &tr.arm;
    let ld = lagrangian(arm, d.h);
    let pts = &tr.layout.points;
    let nodes = pts.len();
    let mut out = Vec::with_capacity(nodes);
    for k in 0..nodes {
        let mut p = Joints::zeros();
        if k == 0 {
            let iv = &d.intervals[0];
            let y = d.y(x, iv);
            for i in 0..n {
                p[i] = -kernels::first(&ld, &y[..2 * n], i) - 0.5 * d.h * x[iv.tau + i];
            }
        } else {
            let iv = &d.intervals[k - 1];
            let y = d.y(x, iv);
            for i in 0..n {
                p[i] = kernels::first(&ld, &y[..2 * n], n + i) + 0.5 * d.h * x[iv.tau + i];
            }
        }
        let mut q = Joints::zeros();
        q.as_mut_slice()[..n].copy_from_slice(&x[pts[k].q..pts[k].q + n]);
        let minv = arm.mass_matrix_inverse(&q);
        out.push(minv * p);
    }
    out
}
