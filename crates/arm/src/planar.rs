//! Inverse dynamics of the planar chain in absolute link angles, with
//! analytic first and second derivatives (for the optimiser's hot loop).
//!
//! With absolute angles Φ = S q (φ_L = q_1 + … + q_L; S lower-triangular
//! ones), the centre of mass of link k is c_k = Σ_i r_ki u(φ_i) with
//! r_ki = l_i (i < k), com_k (i = k), 0 (i > k), so the kinetic energy is
//! ½ Φ̇ᵀ D(Φ) Φ̇ with
//!
//! ```text
//!   D_ij = K_ij cos(φ_i − φ_j) + δ_ij I_i,     K_ij = Σ_k m_k r_ki r_kj  (constant)
//! ```
//!
//! and the potential is V = g Σ_i G_i sin φ_i, G_i = Σ_k m_k r_ki. Lagrange's
//! equations in Φ give the generalised forces
//!
//! ```text
//!   F_i = Σ_j K_ij (cos(φ_i − φ_j) A_j + sin(φ_i − φ_j) Ω_j²) + I_i A_i + g G_i cos φ_i
//! ```
//!
//! (Ω = S q̇, A = S q̈), and the joint torques are τ = Sᵀ F (τ_a = Σ_{i≥a} F_i).
//! This is the same model as the recursive Newton-Euler pass of
//! [`crate::dynamics`] (tested to rounding), derived once for any n — not a
//! per-n formula — but every derivative is a short closed form: the
//! Jacobian blocks are Sᵀ (∂F/∂·) S, and the Hessian of λᵀτ is the Hessian
//! of μᵀF with μ = S λ, mapped by Sᵀ · S (two-dimensional suffix sums). Cost
//! O(n²) per point with n `sin_cos`, against O(n) RNEA passes per entry on
//! dual numbers.

use crate::{Arm, MAX_LINKS};

type Vec8 = [f64; MAX_LINKS];
type Mat8 = [[f64; MAX_LINKS]; MAX_LINKS];

/// Constants of the absolute-angle form of one arm.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanarDynamics {
    n: usize,
    gravity: f64,
    /// K_ij = Σ_k m_k r_ki r_kj.
    k: Mat8,
    /// Rotational inertias I_i.
    inertia: Vec8,
    /// G_i = Σ_k m_k r_ki.
    g: Vec8,
}

/// Trigonometry of one configuration: sin/cos of φ_i and of φ_i − φ_j
/// ([`PlanarDynamics::trig`]). The `*_trig` methods take it precomputed, so a
/// caller evaluating τ, its Jacobian and its Hessian at the same q computes
/// the `sin_cos` once (the same values: bitwise the same results).
#[derive(Clone, Copy, Debug)]
pub struct Trig {
    s: Vec8,
    c: Vec8,
}

impl Trig {
    #[inline(always)]
    fn new(n: usize, q: &[f64]) -> Trig {
        let mut t = Trig { s: [0.0; MAX_LINKS], c: [0.0; MAX_LINKS] };
        let mut phi = 0.0;
        for i in 0..n {
            phi += q[i];
            let (s, c) = phi.sin_cos();
            t.s[i] = s;
            t.c[i] = c;
        }
        t
    }
    /// cos(φ_i − φ_j).
    #[inline]
    fn cd(&self, i: usize, j: usize) -> f64 {
        self.c[i] * self.c[j] + self.s[i] * self.s[j]
    }
    /// sin(φ_i − φ_j).
    #[inline]
    fn sd(&self, i: usize, j: usize) -> f64 {
        self.s[i] * self.c[j] - self.c[i] * self.s[j]
    }
}

#[inline(always)]
fn prefix(n: usize, x: &[f64]) -> Vec8 {
    let mut out = [0.0; MAX_LINKS];
    let mut acc = 0.0;
    for i in 0..n {
        acc += x[i];
        out[i] = acc;
    }
    out
}

/// In place: `m[a][b] ← Σ_{i≥a, j≥b} m[i][j]` (the map Sᵀ m S).
#[inline(always)]
fn suffix2(n: usize, m: &mut Mat8) {
    for row in m.iter_mut().take(n) {
        for j in (0..n.saturating_sub(1)).rev() {
            row[j] += row[j + 1];
        }
    }
    for i in (0..n.saturating_sub(1)).rev() {
        for j in 0..n {
            m[i][j] += m[i + 1][j];
        }
    }
}

/// Calls `$body` with the const `N` equal to `$n` (1..=MAX_LINKS), so that
/// the loops over links have compile-time bounds (unrolled for small arms).
const _: () = assert!(MAX_LINKS == 8, "dispatch! lists n = 1..=8");
macro_rules! dispatch {
    ($n:expr, $N:ident => $body:expr) => {
        match $n {
            1 => {
                const $N: usize = 1;
                $body
            }
            2 => {
                const $N: usize = 2;
                $body
            }
            3 => {
                const $N: usize = 3;
                $body
            }
            4 => {
                const $N: usize = 4;
                $body
            }
            5 => {
                const $N: usize = 5;
                $body
            }
            6 => {
                const $N: usize = 6;
                $body
            }
            7 => {
                const $N: usize = 7;
                $body
            }
            _ => {
                const $N: usize = MAX_LINKS;
                $body
            }
        }
    };
}

impl PlanarDynamics {
    /// The constants of `arm` (O(n³), once per arm).
    pub fn new(arm: &Arm) -> PlanarDynamics {
        let n = arm.n();
        let r = |k: usize, i: usize| -> f64 {
            if i < k {
                arm.link(i).length
            } else if i == k {
                arm.link(k).com
            } else {
                0.0
            }
        };
        let mut k = [[0.0; MAX_LINKS]; MAX_LINKS];
        let mut g = [0.0; MAX_LINKS];
        let mut inertia = [0.0; MAX_LINKS];
        for i in 0..n {
            inertia[i] = arm.link(i).inertia;
            for j in 0..n {
                k[i][j] = (0..n).map(|l| arm.link(l).mass * r(l, i) * r(l, j)).sum();
            }
            g[i] = (0..n).map(|l| arm.link(l).mass * r(l, i)).sum();
        }
        PlanarDynamics { n, gravity: arm.gravity(), k, inertia, g }
    }

    /// Number of links.
    pub fn n(&self) -> usize {
        self.n
    }

    /// F(Φ) in absolute coordinates.
    #[inline(always)]
    fn forces<const N: usize>(&self, t: &Trig, om: &Vec8, acc: &Vec8) -> Vec8 {
        let n = N;
        let mut f = [0.0; MAX_LINKS];
        for i in 0..n {
            let mut s = self.inertia[i] * acc[i] + self.gravity * self.g[i] * t.c[i];
            for j in 0..n {
                s += self.k[i][j] * (t.cd(i, j) * acc[j] + t.sd(i, j) * om[j] * om[j]);
            }
            f[i] = s;
        }
        f
    }

    /// τ = ID(q, q̇, q̈) (slices of length n; entries past n are zero).
    pub fn inverse_dynamics(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> [f64; MAX_LINKS] {
        self.inverse_dynamics_trig(&self.trig(q), qd, qdd)
    }

    /// The link angles' sin/cos at q (slice of length n).
    pub fn trig(&self, q: &[f64]) -> Trig {
        Trig::new(self.n, q)
    }

    /// [`PlanarDynamics::inverse_dynamics`] with `t = self.trig(q)`.
    pub fn inverse_dynamics_trig(&self, t: &Trig, qd: &[f64], qdd: &[f64]) -> [f64; MAX_LINKS] {
        dispatch!(self.n, N => self.inverse_dynamics_n::<N>(t, qd, qdd))
    }

    #[inline(always)]
    fn inverse_dynamics_n<const N: usize>(&self, t: &Trig, qd: &[f64], qdd: &[f64]) -> [f64; MAX_LINKS] {
        let n = N;
        let mut f = self.forces::<N>(t, &prefix(n, qd), &prefix(n, qdd));
        for i in (0..n.saturating_sub(1)).rev() {
            f[i] += f[i + 1];
        }
        f
    }

    /// τ and its Jacobian blocks: `dq[a][b] = ∂τ_a/∂q_b`, `dqd[a][b] = ∂τ_a/∂q̇_b`,
    /// `dqdd[a][b] = ∂τ_a/∂q̈_b = M_ab` (n×n blocks; the rest is left as is).
    pub fn jacobian(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        dq: &mut Mat8,
        dqd: &mut Mat8,
        dqdd: &mut Mat8,
    ) -> [f64; MAX_LINKS] {
        self.jacobian_trig(&self.trig(q), qd, qdd, dq, dqd, dqdd)
    }

    /// [`PlanarDynamics::jacobian`] with `t = self.trig(q)`.
    pub fn jacobian_trig(
        &self,
        t: &Trig,
        qd: &[f64],
        qdd: &[f64],
        dq: &mut Mat8,
        dqd: &mut Mat8,
        dqdd: &mut Mat8,
    ) -> [f64; MAX_LINKS] {
        dispatch!(self.n, N => self.jacobian_n::<N>(t, qd, qdd, dq, dqd, dqdd))
    }

    #[inline(always)]
    fn jacobian_n<const N: usize>(
        &self,
        t: &Trig,
        qd: &[f64],
        qdd: &[f64],
        dq: &mut Mat8,
        dqd: &mut Mat8,
        dqdd: &mut Mat8,
    ) -> [f64; MAX_LINKS] {
        let n = N;
        let om = prefix(n, qd);
        let acc = prefix(n, qdd);
        let mut f = [0.0; MAX_LINKS];
        for i in 0..n {
            let mut fi = self.inertia[i] * acc[i] + self.gravity * self.g[i] * t.c[i];
            let mut diag = -self.gravity * self.g[i] * t.s[i];
            for j in 0..n {
                let kij = self.k[i][j];
                let (cd, sd) = (t.cd(i, j), t.sd(i, j));
                let w2 = om[j] * om[j];
                fi += kij * (cd * acc[j] + sd * w2);
                dqdd[i][j] = kij * cd;
                dqd[i][j] = 2.0 * kij * sd * om[j];
                if j != i {
                    let tij = kij * (sd * acc[j] - cd * w2);
                    dq[i][j] = tij;
                    diag -= tij;
                }
            }
            dq[i][i] = diag;
            dqdd[i][i] += self.inertia[i];
            f[i] = fi;
        }
        for i in (0..n.saturating_sub(1)).rev() {
            f[i] += f[i + 1];
        }
        suffix2(n, dq);
        suffix2(n, dqd);
        suffix2(n, dqdd);
        f
    }

    /// Blocks of the Hessian of φ = λᵀID(q, q̇, q̈) (n×n; the rest is left as is):
    /// `hqq[a][b] = ∂²φ/∂q_a∂q_b`, `hvq[a][b] = ∂²φ/∂q̇_a∂q_b`,
    /// `hvv[a][b] = ∂²φ/∂q̇_a∂q̇_b`, `haq[a][b] = ∂²φ/∂q̈_a∂q_b`.
    /// (The q̈–q̈ and q̈–q̇ blocks vanish.)
    #[allow(clippy::too_many_arguments)]
    pub fn hessian(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        lambda: &[f64],
        hqq: &mut Mat8,
        hvq: &mut Mat8,
        hvv: &mut Mat8,
        haq: &mut Mat8,
    ) {
        self.hessian_trig(&self.trig(q), qd, qdd, lambda, hqq, hvq, hvv, haq)
    }

    /// [`PlanarDynamics::hessian`] with `t = self.trig(q)`.
    #[allow(clippy::too_many_arguments)]
    pub fn hessian_trig(
        &self,
        t: &Trig,
        qd: &[f64],
        qdd: &[f64],
        lambda: &[f64],
        hqq: &mut Mat8,
        hvq: &mut Mat8,
        hvv: &mut Mat8,
        haq: &mut Mat8,
    ) {
        dispatch!(self.n, N => self.hessian_n::<N>(t, qd, qdd, lambda, hqq, hvq, hvv, haq))
    }

    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn hessian_n<const N: usize>(
        &self,
        t: &Trig,
        qd: &[f64],
        qdd: &[f64],
        lambda: &[f64],
        hqq: &mut Mat8,
        hvq: &mut Mat8,
        hvv: &mut Mat8,
        haq: &mut Mat8,
    ) {
        let n = N;
        let om = prefix(n, qd);
        let acc = prefix(n, qdd);
        let mu = prefix(n, lambda);
        // Φ–Φ block from the pair terms E_ij = μ_i K_ij (cos d A_j + sin d Ω_j²),
        // d = φ_i − φ_j, E'' = −E; Ω–Φ, Ω–Ω and A–Φ from ∂ψ/∂Ω_k, ∂ψ/∂A_k.
        let mut dvv = [0.0; MAX_LINKS];
        for i in 0..n {
            hqq[i][i] = -self.gravity * mu[i] * self.g[i] * t.c[i];
            haq[i][i] = 0.0;
            hvq[i][i] = 0.0;
        }
        for i in 0..n {
            for j in 0..n {
                if i == j {
                    continue;
                }
                let (cd, sd) = (t.cd(i, j), t.sd(i, j));
                // ψ-terms with K_ij, index pair (i, j): μ_i K_ij cos(φ_i − φ_j) A_j etc.
                let mk = mu[i] * self.k[i][j];
                let e = mk * (cd * acc[j] + sd * om[j] * om[j]);
                if j > i {
                    // Symmetric off-diagonal: set from (i, j) and (j, i) below.
                    hqq[i][j] = e;
                } else {
                    hqq[j][i] += e;
                    hqq[i][j] = hqq[j][i];
                }
                hqq[i][i] -= e;
                hqq[j][j] -= e;
                // A_j–Φ: ∂/∂A_j of μ_i K_ij cos(φ_i − φ_j) A_j.
                haq[j][i] = -mk * sd;
                haq[j][j] += mk * sd;
                // Ω_j: ∂/∂Ω_j of μ_i K_ij sin(φ_i − φ_j) Ω_j² = 2 Ω_j μ_i K_ij sin d.
                dvv[j] += 2.0 * mk * sd;
                hvq[j][i] = 2.0 * om[j] * mk * cd;
                hvq[j][j] -= 2.0 * om[j] * mk * cd;
            }
        }
        for a in 0..n {
            for b in 0..n {
                hvv[a][b] = 0.0;
            }
        }
        // Sᵀ diag(dvv) S: entry (a, b) = Σ_{k ≥ max(a, b)} dvv_k.
        let mut acc_v = 0.0;
        for k in (0..n).rev() {
            acc_v += dvv[k];
            for b in 0..=k {
                hvv[k][b] = acc_v;
                hvv[b][k] = acc_v;
            }
        }
        suffix2(n, hqq);
        suffix2(n, hvq);
        suffix2(n, haq);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::inverse_dynamics_generic;
    use crate::{Ellipse, Limits, Link};
    use num_dual::{Dual64, HyperDual64};

    fn arm(n: usize, gravity: f64) -> Arm {
        let links: Vec<Link> = (0..n)
            .map(|i| Link {
                length: 0.5 - 0.04 * i as f64,
                mass: 2.0 + 0.7 * i as f64,
                inertia: 0.3 + 0.05 * i as f64,
                com: 0.2 - 0.013 * i as f64,
                ellipse: Ellipse { center: 0.2, a: 0.16, b: 0.01 },
                q: Limits::new(-3.0, 3.0),
                qd: Limits::new(-10.0, 10.0),
                tau: Limits::new(-50.0, 50.0),
            })
            .collect();
        Arm::new(&links, gravity).unwrap()
    }

    fn point(n: usize, seed: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
        let v = |o: f64, s: f64| (0..n).map(|i| s * ((i as f64 + 1.0) * seed + o).sin()).collect::<Vec<f64>>();
        (v(0.1, 2.5), v(0.7, 3.0), v(1.9, 5.0), v(2.3, 1.5))
    }

    fn close(a: f64, b: f64, what: &str) {
        assert!((a - b).abs() <= 1e-11 * (1.0 + b.abs()), "{what}: {a} vs {b}");
    }

    #[test]
    fn value_and_jacobian_match_rnea_on_duals() {
        for n in 1..=MAX_LINKS {
            for g in [0.0, 9.81] {
                let a = arm(n, g);
                let p = PlanarDynamics::new(&a);
                for seed in [0.3, 1.7, -2.2] {
                    let (q, qd, qdd, _) = point(n, seed);
                    let rnea = inverse_dynamics_generic(&a, &q, &qd, &qdd, g);
                    let v = p.inverse_dynamics(&q, &qd, &qdd);
                    let (mut dq, mut dqd, mut dqdd) = ([[0.0; 8]; 8], [[0.0; 8]; 8], [[0.0; 8]; 8]);
                    let v2 = p.jacobian(&q, &qd, &qdd, &mut dq, &mut dqd, &mut dqdd);
                    for i in 0..n {
                        close(v[i], rnea[i], "tau");
                        close(v2[i], rnea[i], "tau (jacobian)");
                    }
                    let lift = |x: &[f64]| x.iter().map(|&v| Dual64::from(v)).collect::<Vec<_>>();
                    for b in 0..n {
                        for (blk, which) in [(&dq, 0), (&dqd, 1), (&dqdd, 2)] {
                            let (mut x0, mut x1, mut x2) = (lift(&q), lift(&qd), lift(&qdd));
                            [&mut x0, &mut x1, &mut x2][which][b].eps = 1.0;
                            let t = inverse_dynamics_generic(&a, &x0, &x1, &x2, g);
                            for i in 0..n {
                                close(blk[i][b], t[i].eps, &format!("n {n} g {g} block {which} ({i},{b})"));
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn hessian_matches_rnea_on_hyperduals() {
        for n in 1..=MAX_LINKS {
            for g in [0.0, 9.81] {
                let a = arm(n, g);
                let p = PlanarDynamics::new(&a);
                for seed in [0.3, 1.7, -2.2] {
                    let (q, qd, qdd, lam) = point(n, seed);
                    let mut h = [[[f64::NAN; 8]; 8]; 4];
                    let [hqq, hvq, hvv, haq] = &mut h;
                    p.hessian(&q, &qd, &qdd, &lam, hqq, hvq, hvv, haq);
                    let z: Vec<f64> = q.iter().chain(&qd).chain(&qdd).copied().collect();
                    let second = |r: usize, c: usize| {
                        let mut x: Vec<HyperDual64> = z.iter().map(|&v| HyperDual64::from(v)).collect();
                        x[r].eps1 = 1.0;
                        x[c].eps2 = 1.0;
                        let t = inverse_dynamics_generic(&a, &x[..n], &x[n..2 * n], &x[2 * n..], g);
                        (0..n).map(|i| lam[i] * t[i].eps1eps2).sum::<f64>()
                    };
                    for r in 0..n {
                        for c in 0..n {
                            close(h[0][r][c], second(r, c), &format!("n {n} g {g} qq ({r},{c})"));
                            close(h[1][r][c], second(n + r, c), &format!("n {n} g {g} vq ({r},{c})"));
                            close(h[2][r][c], second(n + r, n + c), &format!("n {n} g {g} vv ({r},{c})"));
                            close(h[3][r][c], second(2 * n + r, c), &format!("n {n} g {g} aq ({r},{c})"));
                        }
                    }
                }
            }
        }
    }
}
