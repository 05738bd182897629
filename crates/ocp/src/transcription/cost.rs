//! The cost terms at a running-cost point and at the end: effort (beyond
//! gravity or not), tip tracking, the goal penalty's path and terminal terms
//! and the cost-to-go quadratic; their values and gradients (the Hessian
//! blocks are pushed in `visit`).

use horizon_arm::kinematics::{tip_error_derivatives, Frames};
use horizon_arm::planar::Trig;
use horizon_arm::MAX_LINKS;

use super::Transcription;
use crate::assembly::CostPoint;
use crate::problem::TerminalQuadratic;

impl Transcription {
    /// W_g at running-cost point p: the penalty's, from its `path_from` time on.
    #[inline]
    pub(super) fn path_weight(&self, p: &CostPoint) -> f64 {
        match &self.penalty {
            Some(pen) if p.t >= pen.path_from => pen.w_path,
            _ => 0.0,
        }
    }

    /// Whether the running cost at p has a q block in the Hessian: tracking,
    /// a goal path weight (at any time: `path_from` may move), or effort
    /// beyond gravity (g depends on q).
    #[inline]
    pub(super) fn cost_has_q_block(&self, p: &CostPoint) -> bool {
        p.r.is_some() || self.penalty.is_some_and(|pen| pen.w_path != 0.0) || (self.effort_gravity && p.tau.is_some())
    }

    /// Effort beyond gravity at a cost point with q = y: (r = τ − g(q), and
    /// with `dg` its Jacobian ∂g/∂q).
    #[inline]
    pub(super) fn gravity_residual(
        &self,
        y: &[f64],
        tau: &[f64],
        dg: Option<&mut [[f64; MAX_LINKS]; MAX_LINKS]>,
    ) -> ([f64; MAX_LINKS], Trig) {
        let n = self.n();
        let t = self.id_kernel.trig(y);
        let g = self.id_kernel.gravity_trig(&t, dg);
        let mut r = [0.0; MAX_LINKS];
        for i in 0..n {
            r[i] = tau[i] - g[i];
        }
        (r, t)
    }

    /// `fr`: the frames of y (used for the tracking term only).
    pub(super) fn cost_q_grad_hess(
        &self,
        p: &CostPoint,
        y: &[f64],
        fr: &Frames<f64>,
        grad: &mut [f64],
        hess: Option<&mut [[f64; MAX_LINKS]; MAX_LINKS]>,
    ) {
        let n = self.n();
        grad[..n].iter_mut().for_each(|g| *g = 0.0);
        // Tracking term by its closed-form derivatives (`TipError` on duals is
        // the test reference).
        let mut ht = [[0.0; MAX_LINKS]; MAX_LINKS];
        if let Some(r) = p.r {
            let mut gt = [0.0; MAX_LINKS];
            tip_error_derivatives(&self.arm, fr, r, &mut gt, if hess.is_some() { Some(&mut ht) } else { None });
            for j in 0..n {
                grad[j] += self.w_e * gt[j];
            }
        }
        let w_path = self.path_weight(p);
        if w_path != 0.0 {
            let pen = self.penalty.as_ref().expect("a path weight comes from a penalty");
            for j in 0..n {
                grad[j] += w_path * (y[j] - pen.q[j]);
            }
        }
        if let Some(h) = hess {
            for j in 0..n {
                for k in 0..=j {
                    let mut v = 0.0;
                    if p.r.is_some() {
                        v += self.w_e * ht[j][k];
                    }
                    if j == k {
                        v += w_path;
                    }
                    h[j][k] = v;
                    h[k][j] = v;
                }
            }
        }
    }

    /// The objective f(x).
    pub(super) fn cost_value(&mut self, x: &[f64]) -> f64 {
        let n = self.n();
        self.refresh_cost_frames(x);
        let mut f = 0.0;
        let mut y = [0.0; MAX_LINKS];
        for (p, fr) in self.rows.cost.iter().zip(&self.cache.cost_frames) {
            let mut l = 0.0;
            if let Some(t) = p.tau {
                let tau = &x[t..t + n];
                if self.effort_gravity {
                    p.q.eval(x, n, &mut y);
                    let (r, _) = self.gravity_residual(&y[..n], tau, None);
                    l += 0.5 * self.w_u * r[..n].iter().map(|v| v * v).sum::<f64>();
                } else {
                    l += 0.5 * self.w_u * tau.iter().map(|v| v * v).sum::<f64>();
                }
            }
            if p.r.is_some() || self.penalty.is_some() {
                p.q.eval(x, n, &mut y);
                if let Some(r) = p.r {
                    // `TipError` (½‖p_tip − r‖², the same operations) on the
                    // cached frames of y.
                    let tip = fr.joint[n];
                    let (dx, dy) = (tip[0] - r[0], tip[1] - r[1]);
                    l += self.w_e * ((dx * dx + dy * dy) * 0.5);
                }
                let w_path = self.path_weight(p);
                if w_path != 0.0 {
                    let pen = self.penalty.as_ref().expect("a path weight comes from a penalty");
                    l += 0.5 * w_path * (0..n).map(|i| (y[i] - pen.q[i]).powi(2)).sum::<f64>();
                }
            }
            f += p.w * l;
        }
        if let (Some(tm), Some(pen)) = (&self.rows.terminal, &self.penalty) {
            tm.q.eval(x, n, &mut y);
            f += 0.5 * pen.w_terminal * (0..n).map(|i| (y[i] - pen.q[i]).powi(2)).sum::<f64>();
            let mut yd = [0.0; MAX_LINKS];
            tm.qd.eval(x, n, &mut yd);
            f += 0.5 * pen.w_terminal_qd * (0..n).map(|i| (yd[i] - pen.qd[i]).powi(2)).sum::<f64>();
            if let Some(c) = &pen.cost_to_go {
                let e = terminal_error(c, &y, &yd, n);
                let pe = quad_apply(c, &e, n);
                f += 0.5 * (0..2 * n).map(|i| e[i] * pe[i]).sum::<f64>();
            }
        }
        f
    }

    /// ∇f(x) into `grad`.
    pub(super) fn cost_gradient(&mut self, x: &[f64], grad: &mut [f64]) {
        let n = self.n();
        self.refresh_cost_frames(x);
        grad.iter_mut().for_each(|g| *g = 0.0);
        let mut y = [0.0; MAX_LINKS];
        let mut g = [0.0; MAX_LINKS];
        for (p, fr) in self.rows.cost.iter().zip(&self.cache.cost_frames) {
            if let Some(t) = p.tau {
                if self.effort_gravity {
                    // ∂/∂τ = W_u r, ∂/∂q = −W_u (∂g/∂q)ᵀ r.
                    p.q.eval(x, n, &mut y);
                    let mut dg = [[0.0; MAX_LINKS]; MAX_LINKS];
                    let (r, _) = self.gravity_residual(&y[..n], &x[t..t + n], Some(&mut dg));
                    for i in 0..n {
                        grad[t + i] += p.w * self.w_u * r[i];
                    }
                    for &(o, c) in &p.q.terms {
                        for k in 0..n {
                            let gk: f64 = (0..n).map(|i| dg[i][k] * r[i]).sum();
                            grad[o + k] -= p.w * c * self.w_u * gk;
                        }
                    }
                } else {
                    for i in 0..n {
                        grad[t + i] += p.w * self.w_u * x[t + i];
                    }
                }
            }
            if p.r.is_some() || self.penalty.is_some() {
                p.q.eval(x, n, &mut y);
                self.cost_q_grad_hess(p, &y[..n], fr, &mut g, None);
                for &(o, c) in &p.q.terms {
                    for i in 0..n {
                        grad[o + i] += p.w * c * g[i];
                    }
                }
            }
        }
        if let (Some(tm), Some(pen)) = (&self.rows.terminal, &self.penalty) {
            tm.q.eval(x, n, &mut y);
            for &(o, c) in &tm.q.terms {
                for i in 0..n {
                    grad[o + i] += c * pen.w_terminal * (y[i] - pen.q[i]);
                }
            }
            let mut yd = [0.0; MAX_LINKS];
            tm.qd.eval(x, n, &mut yd);
            for &(o, c) in &tm.qd.terms {
                for i in 0..n {
                    grad[o + i] += c * pen.w_terminal_qd * (yd[i] - pen.qd[i]);
                }
            }
            if let Some(ctg) = &pen.cost_to_go {
                tm.q.eval(x, n, &mut y);
                let pe = quad_apply(ctg, &terminal_error(ctg, &y, &yd, n), n);
                for &(o, c) in &tm.q.terms {
                    for i in 0..n {
                        grad[o + i] += c * pe[i];
                    }
                }
                for &(o, c) in &tm.qd.terms {
                    for i in 0..n {
                        grad[o + i] += c * pe[n + i];
                    }
                }
            }
        }
    }
}

/// x(T) − x* of a terminal quadratic from the end state's q and q̇.
#[inline]
fn terminal_error(c: &TerminalQuadratic, q: &[f64], qd: &[f64], n: usize) -> [f64; 2 * MAX_LINKS] {
    let mut e = [0.0; 2 * MAX_LINKS];
    for i in 0..n {
        e[i] = q[i] - c.q[i];
        e[n + i] = qd[i] - c.qd[i];
    }
    e
}

/// P e on the leading 2n entries.
#[inline]
fn quad_apply(c: &TerminalQuadratic, e: &[f64; 2 * MAX_LINKS], n: usize) -> [f64; 2 * MAX_LINKS] {
    let mut out = [0.0; 2 * MAX_LINKS];
    for (i, o) in out.iter_mut().enumerate().take(2 * n) {
        *o = (0..2 * n).map(|j| c.p[i][j] * e[j]).sum();
    }
    out
}
