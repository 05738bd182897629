//! Multiplier estimates and safeguards: the least-squares constraint
//! multipliers and the κ_σ clipping of the bound multipliers.

use std::time::Instant;

use super::Solver;
use crate::iterate::{norm_inf, Iterate};
use crate::kkt::Inertia;

/// Multiplier safeguard (IPOPT `kappa_sigma`).
pub(crate) const KAPPA_SIGMA: f64 = 1e10;

impl Solver {
    /// Least-squares estimate of the constraint multipliers at the current
    /// point: `[[I, Jᵀ], [J, −E]] [w; λ] = [−(σ∇f − z_L + z_U); v_L − v_U]`
    /// with `E` the identity on inequality rows. Rejected (λ = 0) if
    /// ‖λ‖∞ > 1000 (IPOPT `constr_mult_init_max`).
    pub(crate) fn least_squares_multipliers(&mut self) {
        self.vars.cur.lam.iter_mut().for_each(|l| *l = 0.0);
        if self.m == 0 {
            return;
        }
        let n = self.n;
        let (sigma, _) = self.sigma_rho(self.restoration.active);
        for j in 0..n {
            self.newton.diag_x[j] = 1.0;
        }
        for i in 0..self.m {
            self.newton.diag_c[i] = if self.bounds.row_free[i] || self.is_ineq(i) { -1.0 } else { 0.0 };
        }
        self.kkt.assemble(None, &self.values.jac, &self.newton.diag_x, &self.newton.diag_c);
        let st = self.settings.static_regularization.max(1e-12);
        let t = Instant::now();
        let inertia = self.kkt.factorize(0.0, st, st);
        self.call.time_factor += t.elapsed();
        if inertia != Inertia::Correct {
            return;
        }
        let it = &self.vars.cur;
        for j in 0..n {
            self.newton.rhs[j] =
                if self.bounds.fixed[j] { 0.0 } else { -(sigma * self.values.grad[j] - it.zl[j] + it.zu[j]) };
        }
        for i in 0..self.m {
            self.newton.rhs[n + i] = if self.is_ineq(i) { it.vl[i] - it.vu[i] } else { 0.0 };
        }
        let t = Instant::now();
        self.kkt.solve(&mut self.newton.rhs, self.settings.refinement_steps);
        self.call.time_solve += t.elapsed();
        let lam = &self.newton.rhs[n..];
        if norm_inf(lam) <= 1e3 && lam.iter().all(|v| v.is_finite()) {
            for i in 0..self.m {
                self.vars.cur.lam[i] = if self.bounds.row_free[i] { 0.0 } else { lam[i] };
            }
        }
    }

    /// Safeguard `μ/(κσ d) <= z <= κσ μ/d` on all bound multipliers.
    pub(crate) fn clip_multipliers(&mut self) {
        let mu = self.barrier.mu;
        let clip = |z: &mut f64, d: f64| {
            let d = d.max(1e-300);
            *z = z.clamp(mu / (KAPPA_SIGMA * d), KAPPA_SIGMA * mu / d);
        };
        let it = &mut self.vars.cur;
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
        let Iterate { x, zl, zu, s, vl, vu, p, nn, zp, zn, .. } = it;
        let (x, zl, zu) = (&x[..n], &mut zl[..n], &mut zu[..n]);
        for j in 0..n {
            if fixed[j] {
                continue;
            }
            if has_xl[j] {
                clip(&mut zl[j], x[j] - xl[j]);
            }
            if has_xu[j] {
                clip(&mut zu[j], xu[j] - x[j]);
            }
        }
        let (row_free, row_eq, row_elastic) =
            (&self.bounds.row_free[..m], &self.bounds.row_eq[..m], &self.bounds.row_elastic[..m]);
        let (has_gl, has_gu, gl, gu) =
            (&self.bounds.has_gl[..m], &self.bounds.has_gu[..m], &self.bounds.gl[..m], &self.bounds.gu[..m]);
        let (s, vl, vu) = (&s[..m], &mut vl[..m], &mut vu[..m]);
        let (p, nn, zp, zn) = (&p[..m], &nn[..m], &mut zp[..m], &mut zn[..m]);
        let resto = self.restoration.active;
        for i in 0..m {
            if !row_eq[i] && !row_free[i] {
                if has_gl[i] {
                    clip(&mut vl[i], s[i] - gl[i]);
                }
                if has_gu[i] {
                    clip(&mut vu[i], gu[i] - s[i]);
                }
            }
            if !row_free[i] && (resto || row_elastic[i]) {
                clip(&mut zp[i], p[i]);
                clip(&mut zn[i], nn[i]);
            }
        }
    }
}
