//! Elastic (ℓ1-penalised) constraint handling.
//!
//! In elastic mode every inequality row `i` (and every equality row if
//! `Settings::elastic_equalities`) gets two nonnegative elastic variables:
//!
//! ```text
//!   g_i(x) − s_i − p_i + n_i = 0,   p_i, n_i >= 0,   objective f + ρ Σ (p_i + n_i)
//! ```
//!
//! so the problem is feasible whatever the data. The elastic variables are
//! eliminated from the KKT system row by row (they only add
//! `1/Σp + 1/Σn` to the constraint block's diagonal), therefore the KKT
//! pattern — built once in `Solver::new` — is the same in normal, elastic and
//! restoration mode. The same machinery, applied to all rows with the
//! objective replaced by `ρ_R Σ(p+n) + ζ/2 ‖D_R(x − x_R)‖²`, is IPOPT's
//! feasibility restoration problem (`restoration.rs`).
//!
//! For an exact penalty (ρ larger than the multipliers of a feasible
//! solution) the elastic solution coincides with the solution of the
//! original problem; otherwise it minimises `f + ρ·(ℓ1 violation)`, i.e. for
//! large ρ it is the least-violating point. The status then is
//! `Status::SolvedElastic` and `Info::primal_infeasibility` is the true
//! violation of the returned point.

use super::Solver;

/// IPOPT's closed-form minimiser of `ρ(p+n) − μ ln p − μ ln n` subject to
/// `p − n = c`: returns `(p, n)`, both strictly positive.
pub(crate) fn elastic_pair(c: f64, rho: f64, mu: f64) -> (f64, f64) {
    let a = (mu - rho * c) / (2.0 * rho);
    let n = a + (a * a + mu * c / (2.0 * rho)).max(0.0).sqrt();
    let n = n.max(1e-300);
    let p = (c + n).max(1e-300);
    (p, n)
}

impl Solver {
    /// Objective factor σ and ℓ1 penalty ρ of the current phase.
    #[inline]
    pub(crate) fn sigma_rho(&self, resto: bool) -> (f64, f64) {
        if resto {
            (0.0, self.settings.restoration_penalty)
        } else {
            (1.0, self.settings.elastic_penalty)
        }
    }

    /// Initialises `p, n, z_p, z_n` for every row that carries elastic
    /// variables in phase `resto` from the current residual `g − s`; clears
    /// them on the other rows.
    pub(crate) fn init_elastic_rows(&mut self, rho: f64, mu: f64, resto: bool) {
        for i in 0..self.m {
            if self.has_pn_in(i, resto) {
                let c = self.values.g[i] - self.vars.cur.s[i];
                let (p, n) = elastic_pair(c, rho, mu);
                self.vars.cur.p[i] = p;
                self.vars.cur.nn[i] = n;
                self.vars.cur.zp[i] = mu / p;
                self.vars.cur.zn[i] = mu / n;
            } else {
                self.vars.cur.p[i] = 0.0;
                self.vars.cur.nn[i] = 0.0;
                self.vars.cur.zp[i] = 0.0;
                self.vars.cur.zn[i] = 0.0;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::elastic_pair;

    #[test]
    fn pair_satisfies_constraint_and_centrality() {
        for &c in &[-3.0, -1e-3, 0.0, 1e-3, 2.0] {
            let (rho, mu) = (1e3, 0.1);
            let (p, n) = elastic_pair(c, rho, mu);
            assert!(p > 0.0 && n > 0.0);
            assert!((p - n - c).abs() < 1e-9 * (1.0 + c.abs()));
            // Stationarity of ρ(p+n) − μ ln p − μ ln n along p − n = c:
            // (ρ − μ/p) + (ρ − μ/n) = 0.
            let r = (rho - mu / p) + (rho - mu / n);
            assert!(r.abs() < 1e-6 * rho, "c={c}: r={r}");
        }
    }
}
