//! The element visitors: every element's Jacobian and Hessian entries,
//! pushed in a fixed order into a sink (the structure at finalization, the
//! values at every evaluation).

use horizon_arm::clearance::link_clearance_derivatives;
use horizon_arm::MAX_LINKS;

use super::Transcription;
use crate::assembly::sink::Sink;
use crate::assembly::IdRows;
use crate::kernels::ZMAX;
use crate::layout::Combo;

impl Transcription {
    #[inline]
    fn id_var(&self, r: &IdRows, local: usize) -> usize {
        let n = self.n();
        match local / n {
            0 => r.q + local,
            1 => r.qd + local - n,
            _ => r.a + local - 2 * n,
        }
    }

    pub(super) fn visit_jacobian<S: Sink>(&self, x: &[f64], sink: &mut S) {
        let n = self.n();
        // Linear rows.
        for (k, &r) in self.rows.lin_rows.iter().enumerate() {
            for &(c, v) in &self.rows.lin_terms[self.rows.lin_start[k]..self.rows.lin_start[k + 1]] {
                sink.push(r, c, v);
            }
        }
        // Inverse dynamics rows.
        let mut jac = [[0.0; MAX_LINKS]; ZMAX];
        debug_assert_eq!(self.cache.id_trig.len(), self.rows.id.len());
        for (r, t) in self.rows.id.iter().zip(&self.cache.id_trig) {
            self.id_kernel.jacobian_trig(t, &x[r.qd..r.qd + n], &x[r.a..r.a + n], &mut jac);
            for (k, &c) in self.id_kernel.cols.iter().enumerate() {
                let var = self.id_var(r, c);
                for i in 0..n {
                    sink.push(r.row + i, var, jac[k][i]);
                }
            }
            for i in 0..n {
                sink.push(r.row + i, r.tau + i, -1.0);
            }
        }
        // Clearance rows.
        for c in &self.rows.clearance {
            let mut g = [0.0; MAX_LINKS];
            link_clearance_derivatives(&self.arm, &self.cache.clear_frames[c.point], c.link, &c.obstacle, &mut g, None);
            for &(o, coef) in &c.q.terms {
                for (j, gj) in g.iter().enumerate().take(c.link + 1) {
                    sink.push(c.row, o + j, coef * gj);
                }
            }
        }
        if let Some(d) = &self.rows.dmoc {
            d.visit_jacobian(&self.arm, x, sink);
        }
    }

    /// `block`: scratch of at least the largest clearance group's dense block
    /// (`clear_block`, taken out by the caller).
    pub(super) fn visit_hessian<S: Sink>(
        &self,
        x: &[f64],
        sigma: f64,
        lambda: &[f64],
        block: &mut [f64],
        sink: &mut S,
    ) {
        let n = self.n();
        let mut y = [0.0; MAX_LINKS];
        let mut g = [0.0; MAX_LINKS];
        let mut h = [[0.0; MAX_LINKS]; MAX_LINKS];
        // Running cost (the tracking frames: `refresh_cost_frames` at x).
        debug_assert_eq!(self.cache.cost_frames.len(), self.rows.cost.len());
        for (p, fr) in self.rows.cost.iter().zip(&self.cache.cost_frames) {
            if let Some(t) = p.tau {
                for i in 0..n {
                    sink.push(t + i, t + i, sigma * p.w * self.w_u);
                }
            }
            if self.cost_has_q_block(p) {
                p.q.eval(x, n, &mut y);
                self.cost_q_grad_hess(p, &y[..n], fr, &mut g, Some(&mut h));
                if let (true, Some(t)) = (self.effort_gravity, p.tau) {
                    // ½W_u‖τ − g(q)‖²: the τ–q block −W_u ∂g/∂q, and in the
                    // q–q block W_u (GᵀG − Σ_i r_i ∇²g_i).
                    let mut dg = [[0.0; MAX_LINKS]; MAX_LINKS];
                    let (r, trig) = self.gravity_residual(&y[..n], &x[t..t + n], Some(&mut dg));
                    let mut hg = [[0.0; MAX_LINKS]; MAX_LINKS];
                    let minus_r: [f64; MAX_LINKS] = std::array::from_fn(|i| -r[i]);
                    self.id_kernel.gravity_hessian_trig(&trig, &minus_r[..n], &mut hg);
                    for j in 0..n {
                        for k in 0..=j {
                            let gtg: f64 = (0..n).map(|i| dg[i][j] * dg[i][k]).sum();
                            h[j][k] += self.w_u * (gtg + hg[j][k]);
                            h[k][j] = h[j][k];
                        }
                    }
                    for &(o, c) in &p.q.terms {
                        for i in 0..n {
                            for k in 0..n {
                                sink.push(t + i, o + k, -sigma * p.w * c * self.w_u * dg[i][k]);
                            }
                        }
                    }
                }
                push_combo_hessian(sink, &p.q, &p.q, n, n, |j, k| sigma * p.w * h[j][k]);
            }
        }
        // Terminal penalty (constant Hessian).
        if let (Some(tm), Some(pen)) = (&self.rows.terminal, &self.penalty) {
            match &pen.cost_to_go {
                None => {
                    push_combo_hessian(
                        sink,
                        &tm.q,
                        &tm.q,
                        n,
                        n,
                        |j, k| if j == k { sigma * pen.w_terminal } else { 0.0 },
                    );
                    push_combo_hessian(sink, &tm.qd, &tm.qd, n, n, |j, k| {
                        if j == k {
                            sigma * pen.w_terminal_qd
                        } else {
                            0.0
                        }
                    });
                }
                Some(c) => {
                    // Every ordered pair of the q and q̇ combinations: the
                    // lower triangle of Lᵀ P L (L maps x to the end state).
                    let d = |j: usize, k: usize, w: f64| if j == k { w } else { 0.0 };
                    push_combo_hessian(sink, &tm.q, &tm.q, n, n, |j, k| sigma * (c.p[j][k] + d(j, k, pen.w_terminal)));
                    push_combo_hessian(sink, &tm.q, &tm.qd, n, n, |j, k| sigma * c.p[j][n + k]);
                    push_combo_hessian(sink, &tm.qd, &tm.q, n, n, |j, k| sigma * c.p[n + j][k]);
                    push_combo_hessian(sink, &tm.qd, &tm.qd, n, n, |j, k| {
                        sigma * (c.p[n + j][n + k] + d(j, k, pen.w_terminal_qd))
                    });
                }
            }
        }
        // Inverse dynamics.
        let mut out = [0.0; ZMAX * ZMAX];
        debug_assert_eq!(self.cache.id_trig.len(), self.rows.id.len());
        for (r, t) in self.rows.id.iter().zip(&self.cache.id_trig) {
            self.id_kernel.hessian_trig(t, &x[r.qd..r.qd + n], &x[r.a..r.a + n], &lambda[r.row..r.row + n], &mut out);
            for (p, &(a, b)) in self.id_kernel.pairs.iter().enumerate() {
                sink.push(self.id_var(r, a), self.id_var(r, b), out[p]);
            }
        }
        // Clearance, one dense block per group of rows on the same blocks:
        // Σ_rows λ_r Σ_{a,b} c_a c_b H_r at blocks (o_a, o_b). Pushing every
        // row's terms instead would make the clearance most of the Hessian's
        // entries (several pushes per slot) and of its evaluation time.
        for grp in &self.structure.clear_groups {
            let (t, m) = (grp.offsets.len(), grp.m);
            let w = t * m;
            let d = &mut block[..w * w];
            d.iter_mut().for_each(|v| *v = 0.0);
            for &ri in &grp.rows {
                let c = &self.rows.clearance[ri];
                let mr = c.link + 1;
                let l = lambda[c.row];
                link_clearance_derivatives(
                    &self.arm,
                    &self.cache.clear_frames[c.point],
                    c.link,
                    &c.obstacle,
                    &mut g,
                    Some(&mut h),
                );
                for (a, &(_, wa)) in c.q.terms.iter().enumerate() {
                    for (b, &(_, wb)) in c.q.terms.iter().enumerate() {
                        let f = l * wa * wb;
                        for j in 0..mr {
                            let rowp = (a * m + j) * w + b * m;
                            for k in 0..mr {
                                d[rowp + k] += f * h[j][k];
                            }
                        }
                    }
                }
            }
            for (a, &oa) in grp.offsets.iter().enumerate() {
                for (b, &ob) in grp.offsets.iter().enumerate() {
                    for j in 0..m {
                        for k in 0..m {
                            let (r, c) = (oa + j, ob + k);
                            if r >= c {
                                sink.push(r, c, d[(a * m + j) * w + b * m + k]);
                            }
                        }
                    }
                }
            }
        }
        if let Some(d) = &self.rows.dmoc {
            d.visit_hessian(&self.arm, x, lambda, sink);
        }
    }
}

/// Pushes the lower triangle of Σ_{a,b} c_a c_b H placed at blocks (o_a, o_b),
/// for H of size `m1`×`m2` given entry-wise by `hv(j, k)`.
fn push_combo_hessian<S: Sink>(
    sink: &mut S,
    ca: &Combo,
    cb: &Combo,
    m1: usize,
    m2: usize,
    hv: impl Fn(usize, usize) -> f64,
) {
    for &(oa, wa) in &ca.terms {
        for &(ob, wb) in &cb.terms {
            for j in 0..m1 {
                for k in 0..m2 {
                    let (r, c) = (oa + j, ob + k);
                    if r >= c {
                        sink.push(r, c, wa * wb * hv(j, k));
                    }
                }
            }
        }
    }
}
