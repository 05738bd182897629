//! The search direction: the reduced KKT system's diagonals and assembly,
//! its factorisation with IPOPT's inertia correction, the right-hand side
//! and the recovery of the full primal-dual Newton step.

use std::time::Instant;

use super::barrier::barrier_grad;
use super::Solver;
use crate::iterate::Iterate;
use crate::kkt::Inertia;

/// Work vectors of the Newton step (the parts of the right-hand side and
/// the diagonals of the eliminated blocks) and the inertia-correction state.
pub(crate) struct Newton {
    /// Right-hand side and solution of the reduced KKT system (`n + m`).
    pub rhs: Vec<f64>,
    /// Right-hand side of the variable rows, `−(∇φ + Jᵀλ)`.
    pub r1: Vec<f64>,
    /// Eliminated terms of the constraint rows' right-hand side.
    pub r2_extra: Vec<f64>,
    /// Constraint residual of the second-order correction.
    pub c_soc: Vec<f64>,
    /// Diagonal of the (1,1) block (Σx) and of the (2,2) block (−D).
    pub diag_x: Vec<f64>,
    pub diag_c: Vec<f64>,
    /// Barrier Hessians of the slacks and of the elastic variables.
    pub sig_s: Vec<f64>,
    pub sig_p: Vec<f64>,
    pub sig_n: Vec<f64>,
    /// Eliminated right-hand side parts of the slack and elastic rows.
    pub q_s: Vec<f64>,
    pub r_p: Vec<f64>,
    pub r_n: Vec<f64>,
    /// Last nonzero δw of the inertia correction (its next first trial).
    pub delta_w_last: f64,
    /// δw of the last factorisation (0 when none was needed), for the report.
    pub last_delta_w: f64,
}

impl Newton {
    /// Zeroed work vectors for `n` variables and `m` rows.
    pub fn new(n: usize, m: usize) -> Self {
        let vn = || vec![0.0; n];
        let vm = || vec![0.0; m];
        Self {
            rhs: vec![0.0; n + m],
            r1: vn(),
            r2_extra: vm(),
            c_soc: vm(),
            diag_x: vn(),
            diag_c: vm(),
            sig_s: vm(),
            sig_p: vm(),
            sig_n: vm(),
            q_s: vm(),
            r_p: vm(),
            r_n: vm(),
            delta_w_last: 0.0,
            last_delta_w: 0.0,
        }
    }
}

impl Solver {
    /// Fills the diagonals (Σx, eliminated slack blocks) and assembles K.
    pub(super) fn assemble_kkt(&mut self) {
        let it = &self.vars.cur;
        let (n, m) = (self.n, self.m);
        // Slices of the loop's length up front (bounds checks out of the
        // loops, as in `solve_direction`).
        let (fixed, has_xl, has_xu, xl, xu) = (
            &self.bounds.fixed[..n],
            &self.bounds.has_xl[..n],
            &self.bounds.has_xu[..n],
            &self.bounds.xl[..n],
            &self.bounds.xu[..n],
        );
        let (x, zl, zu) = (&it.x[..n], &it.zl[..n], &it.zu[..n]);
        let diag_x = &mut self.newton.diag_x[..n];
        for j in 0..n {
            if fixed[j] {
                diag_x[j] = 1.0;
                continue;
            }
            let mut d = 0.0;
            if has_xl[j] {
                d += zl[j] / (x[j] - xl[j]);
            }
            if has_xu[j] {
                d += zu[j] / (xu[j] - x[j]);
            }
            if self.restoration.active {
                d += self.restoration.zeta * self.restoration.dr[j] * self.restoration.dr[j];
            }
            diag_x[j] = d;
        }
        let (row_free, row_eq, row_elastic) =
            (&self.bounds.row_free[..m], &self.bounds.row_eq[..m], &self.bounds.row_elastic[..m]);
        let (has_gl, has_gu, gl, gu) =
            (&self.bounds.has_gl[..m], &self.bounds.has_gu[..m], &self.bounds.gl[..m], &self.bounds.gu[..m]);
        let (s, vl, vu, p, nn, zp, zn) =
            (&it.s[..m], &it.vl[..m], &it.vu[..m], &it.p[..m], &it.nn[..m], &it.zp[..m], &it.zn[..m]);
        let (sig_s, sig_p, sig_n, diag_c) = (
            &mut self.newton.sig_s[..m],
            &mut self.newton.sig_p[..m],
            &mut self.newton.sig_n[..m],
            &mut self.newton.diag_c[..m],
        );
        let resto = self.restoration.active;
        for i in 0..m {
            if row_free[i] {
                diag_c[i] = -1.0;
                continue;
            }
            let mut dd = 0.0;
            // `is_ineq(i)`; the row is not free here.
            if !row_eq[i] {
                let mut sg = 0.0;
                if has_gl[i] {
                    sg += vl[i] / (s[i] - gl[i]);
                }
                if has_gu[i] {
                    sg += vu[i] / (gu[i] - s[i]);
                }
                let sg = sg.max(1e-200);
                sig_s[i] = sg;
                dd += 1.0 / sg;
            } else {
                sig_s[i] = 0.0;
            }
            // `has_pn(i)`; the row is not free here.
            if resto || row_elastic[i] {
                let sp = zp[i] / p[i];
                let sn = zn[i] / nn[i];
                sig_p[i] = sp;
                sig_n[i] = sn;
                dd += 1.0 / sp + 1.0 / sn;
            } else {
                sig_p[i] = 0.0;
                sig_n[i] = 0.0;
            }
            diag_c[i] = -dd;
        }
        let hess = if self.values.hess.is_empty() { None } else { Some(&self.values.hess[..]) };
        self.kkt.assemble(hess, &self.values.jac, &self.newton.diag_x, &self.newton.diag_c);
    }

    /// Factorises K with IPOPT's inertia correction (Algorithm IC).
    pub(super) fn factorize_kkt(&mut self) -> bool {
        let t = Instant::now();
        let ok = self.factorize_inner();
        self.call.time_factor += t.elapsed();
        ok
    }

    pub(super) fn factorize_inner(&mut self) -> bool {
        const DW_MIN: f64 = 1e-20;
        const DW_0: f64 = 1e-4;
        const DW_MAX: f64 = 1e40;
        const KW_MINUS: f64 = 1.0 / 3.0;
        const KW_PLUS: f64 = 8.0;
        const KW_PLUS_BAR: f64 = 100.0;
        let st = self.settings.static_regularization;
        let mut dc = st;
        // An attempt that must stop at a zero pivot is not made: the outcome
        // (`Singular`) and everything after it are the same without it.
        let first = if self.kkt.zero_shift_fails() { Inertia::Singular } else { self.kkt.factorize(0.0, dc, st) };
        if first == Inertia::Correct {
            self.newton.last_delta_w = 0.0;
            return true;
        }
        if first == Inertia::Singular {
            dc = st + 1e-8 * self.barrier.mu.powf(0.25);
        }
        let mut dw =
            if self.newton.delta_w_last == 0.0 { DW_0 } else { (KW_MINUS * self.newton.delta_w_last).max(DW_MIN) };
        loop {
            if self.kkt.factorize(dw, dc, st) == Inertia::Correct {
                self.newton.delta_w_last = dw;
                self.newton.last_delta_w = dw;
                return true;
            }
            dw *= if self.newton.delta_w_last == 0.0 { KW_PLUS_BAR } else { KW_PLUS };
            if dw > DW_MAX {
                return false;
            }
        }
    }

    /// Right-hand side parts that do not depend on the constraint residual.
    pub(super) fn compute_rhs(&mut self) {
        let mu = self.barrier.mu;
        let (sigma, rho) = self.sigma_rho(self.restoration.active);
        let it = &self.vars.cur;
        let (n, m) = (self.n, self.m);
        // Slices of the loop's length up front (bounds checks out of the
        // loops, as in `solve_direction`).
        let (fixed, grad, jtl, has_xl, has_xu, xl, xu) = (
            &self.bounds.fixed[..n],
            &self.values.grad[..n],
            &self.values.jtl[..n],
            &self.bounds.has_xl[..n],
            &self.bounds.has_xu[..n],
            &self.bounds.xl[..n],
            &self.bounds.xu[..n],
        );
        let x = &it.x[..n];
        let r1 = &mut self.newton.r1[..n];
        for j in 0..n {
            if fixed[j] {
                r1[j] = 0.0;
                continue;
            }
            let mut r = sigma * grad[j] + jtl[j];
            if self.restoration.active {
                r += self.restoration.zeta
                    * self.restoration.dr[j]
                    * self.restoration.dr[j]
                    * (x[j] - self.restoration.xr[j]);
            }
            r += barrier_grad(x[j], xl[j], xu[j], has_xl[j], has_xu[j], mu);
            r1[j] = -r;
        }
        let (row_free, row_eq, row_elastic) =
            (&self.bounds.row_free[..m], &self.bounds.row_eq[..m], &self.bounds.row_elastic[..m]);
        let (has_gl, has_gu, gl, gu) =
            (&self.bounds.has_gl[..m], &self.bounds.has_gu[..m], &self.bounds.gl[..m], &self.bounds.gu[..m]);
        let (lam, s, p, nn) = (&it.lam[..m], &it.s[..m], &it.p[..m], &it.nn[..m]);
        let (sig_s, sig_p, sig_n) = (&self.newton.sig_s[..m], &self.newton.sig_p[..m], &self.newton.sig_n[..m]);
        let (q_s, r_p, r_n, r2) = (
            &mut self.newton.q_s[..m],
            &mut self.newton.r_p[..m],
            &mut self.newton.r_n[..m],
            &mut self.newton.r2_extra[..m],
        );
        let resto = self.restoration.active;
        for i in 0..m {
            if row_free[i] {
                r2[i] = 0.0;
                continue;
            }
            let mut e = 0.0;
            // `is_ineq(i)`; the row is not free here.
            if !row_eq[i] {
                let q = lam[i] - barrier_grad(s[i], gl[i], gu[i], has_gl[i], has_gu[i], mu);
                q_s[i] = q;
                e += q / sig_s[i];
            }
            // `has_pn(i)`; the row is not free here.
            if resto || row_elastic[i] {
                let rp = rho - lam[i] - mu / p[i];
                let rn = rho + lam[i] - mu / nn[i];
                r_p[i] = rp;
                r_n[i] = rn;
                e += -rp / sig_p[i] + rn / sig_n[i];
            }
            r2[i] = e;
        }
    }

    /// Solves for the full primal-dual direction into `dir` (or `dir_soc`
    /// with the second-order-correction residual `c_soc`).
    pub(crate) fn solve_direction(&mut self, soc: bool) {
        let t = Instant::now();
        let n = self.n;
        self.newton.rhs[..n].copy_from_slice(&self.newton.r1);
        {
            let c = if soc { &self.newton.c_soc } else { &self.values.c };
            for i in 0..self.m {
                self.newton.rhs[n + i] = if self.bounds.row_free[i] { 0.0 } else { -c[i] + self.newton.r2_extra[i] };
            }
        }
        // The probing oracle's affine direction is only an estimate: no
        // iterative refinement (μ = 0 marks it).
        let refine = if self.barrier.mu == 0.0 { 0 } else { self.settings.refinement_steps };
        self.kkt.solve(&mut self.newton.rhs, refine);
        self.call.time_solve += t.elapsed();

        let mu = self.barrier.mu;
        let mut d = if soc {
            std::mem::replace(&mut self.vars.dir_soc, Iterate::new(0, 0))
        } else {
            std::mem::replace(&mut self.vars.dir, Iterate::new(0, 0))
        };
        let it = &self.vars.cur;
        // Slices of the loop's length up front: the bounds checks leave the
        // loops (one per array instead of one per entry and array).
        let (fixed, has_xl, has_xu, xl, xu) = (
            &self.bounds.fixed[..n],
            &self.bounds.has_xl[..n],
            &self.bounds.has_xu[..n],
            &self.bounds.xl[..n],
            &self.bounds.xu[..n],
        );
        let (x, zl, zu, rx) = (&it.x[..n], &it.zl[..n], &it.zu[..n], &self.newton.rhs[..n]);
        let (dxv, dzl, dzu) = (&mut d.x[..n], &mut d.zl[..n], &mut d.zu[..n]);
        for j in 0..n {
            let dx = if fixed[j] { 0.0 } else { rx[j] };
            dxv[j] = dx;
            dzl[j] = if has_xl[j] {
                let sl = x[j] - xl[j];
                mu / sl - zl[j] - zl[j] / sl * dx
            } else {
                0.0
            };
            dzu[j] = if has_xu[j] {
                let su = xu[j] - x[j];
                mu / su - zu[j] + zu[j] / su * dx
            } else {
                0.0
            };
        }
        let m = self.m;
        let resto = self.restoration.active;
        let (row_free, row_eq, row_elastic) =
            (&self.bounds.row_free[..m], &self.bounds.row_eq[..m], &self.bounds.row_elastic[..m]);
        let (has_gl, has_gu, gl, gu) =
            (&self.bounds.has_gl[..m], &self.bounds.has_gu[..m], &self.bounds.gl[..m], &self.bounds.gu[..m]);
        let (q_s, sig_s, r_p, r_n, sig_p, sig_n) = (
            &self.newton.q_s[..m],
            &self.newton.sig_s[..m],
            &self.newton.r_p[..m],
            &self.newton.r_n[..m],
            &self.newton.sig_p[..m],
            &self.newton.sig_n[..m],
        );
        let (is, ivl, ivu, ip, inn, izp, izn) =
            (&it.s[..m], &it.vl[..m], &it.vu[..m], &it.p[..m], &it.nn[..m], &it.zp[..m], &it.zn[..m]);
        let rl = &self.newton.rhs[n..n + m];
        let Iterate { lam: dlam, s: dsv, vl: dvl, vu: dvu, p: dpv, nn: dnv, zp: dzp, zn: dzn, .. } = &mut d;
        let (dlam, dsv, dvl, dvu) = (&mut dlam[..m], &mut dsv[..m], &mut dvl[..m], &mut dvu[..m]);
        let (dpv, dnv, dzp, dzn) = (&mut dpv[..m], &mut dnv[..m], &mut dzp[..m], &mut dzn[..m]);
        for i in 0..m {
            if row_free[i] {
                dlam[i] = 0.0;
                dsv[i] = 0.0;
                dvl[i] = 0.0;
                dvu[i] = 0.0;
                dpv[i] = 0.0;
                dnv[i] = 0.0;
                dzp[i] = 0.0;
                dzn[i] = 0.0;
                continue;
            }
            let dl = rl[i];
            dlam[i] = dl;
            // `is_ineq(i)`; the row is not free here.
            let ineq = !row_eq[i];
            let ds = if ineq { (dl + q_s[i]) / sig_s[i] } else { 0.0 };
            dsv[i] = ds;
            dvl[i] = if ineq && has_gl[i] {
                let el = is[i] - gl[i];
                mu / el - ivl[i] - ivl[i] / el * ds
            } else {
                0.0
            };
            dvu[i] = if ineq && has_gu[i] {
                let eu = gu[i] - is[i];
                mu / eu - ivu[i] + ivu[i] / eu * ds
            } else {
                0.0
            };
            // `has_pn(i)`; the row is not free here.
            if resto || row_elastic[i] {
                let dp = (dl - r_p[i]) / sig_p[i];
                let dn = (-dl - r_n[i]) / sig_n[i];
                dpv[i] = dp;
                dnv[i] = dn;
                dzp[i] = mu / ip[i] - izp[i] - izp[i] / ip[i] * dp;
                dzn[i] = mu / inn[i] - izn[i] - izn[i] / inn[i] * dn;
            } else {
                dpv[i] = 0.0;
                dnv[i] = 0.0;
                dzp[i] = 0.0;
                dzn[i] = 0.0;
            }
        }
        if soc {
            self.vars.dir_soc = d;
        } else {
            self.vars.dir = d;
        }
    }
}
