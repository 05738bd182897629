//! DMOC's discrete Euler-Lagrange and Legendre rows (an element type of
//! the transcription; [`crate::methods::dmoc`] builds them, the module doc
//! there gives the equations).
//!
//! Derivatives: the constraint values contain ∇L_d (dual numbers), the
//! Jacobian ∇²L_d (hyper-dual), and the exact Hessian of the Lagrangian the
//! third derivatives of L_d contracted with the multipliers: per interval the
//! multipliers of the rows that receive its D₁ and D₂ terms form a direction
//! w ∈ R^{2n}, and one hyper-hyper-dual pass per pair gives ∂³L_d[w, ·, ·].

use horizon_arm::{Arm, Joints, MAX_LINKS};

use super::sink::Sink;
use crate::kernels::{self, DiscreteLagrangian, Kinetic};
use crate::layout::Layout;

/// One interval's discrete Lagrangian L_d(q₀, q₁) and its torque, and the
/// rows its D₁ and D₂ terms go to.
#[derive(Clone, Copy, Debug)]
pub(crate) struct DmocInterval {
    /// Offsets of the configurations at the interval's start and end.
    pub q0: usize,
    pub q1: usize,
    /// Offset of the interval's torque τ_{k+½}.
    pub tau: usize,
    /// Rows receiving +D₁L_d + (h/2)τ.
    pub d1_row: usize,
    /// Rows receiving sign·(D₂L_d + (h/2)τ), if any.
    pub d2_row: Option<usize>,
    /// +1 for a DEL row, −1 for the end Legendre row.
    pub d2_sign: f64,
}

/// The momentum term M(q)v̂ of a Legendre row.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Momentum {
    /// First of the n rows.
    pub row: usize,
    /// Offset of the configuration.
    pub q: usize,
    /// The given boundary velocity v̂.
    pub v: Joints,
}

/// All discrete Euler-Lagrange and Legendre rows.
#[derive(Clone, Debug)]
pub(crate) struct DmocRows {
    /// The step h = T/(N−1).
    pub h: f64,
    /// Number of links.
    pub n: usize,
    /// First row and number of rows (contiguous).
    pub first_row: usize,
    pub rows: usize,
    /// Per interval, in time order.
    pub intervals: Vec<DmocInterval>,
    /// The start Legendre row's momentum, and the end's if q̇_f is given.
    pub momenta: Vec<Momentum>,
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

impl DmocRows {
    /// New boundary velocities for the Legendre rows.
    pub(crate) fn set_velocities(&mut self, start: Joints, goal: Option<Joints>) {
        self.momenta[0].v = start;
        if let (Some(m), Some(v)) = (self.momenta.get_mut(1), goal) {
            m.v = v;
        }
    }

    /// Node velocities from the discrete Legendre transforms.
    pub(crate) fn node_velocities(&self, arm: &Arm, layout: &Layout, x: &[f64]) -> Vec<Joints> {
        let d = self;
        let n = d.n;
        let ld = lagrangian(arm, d.h);
        let pts = &layout.points;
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
}
