//! Pointwise model functions and their exact derivatives.
//!
//! Everything here runs the generic arm functions of `horizon-arm` on
//! forward-mode dual numbers: first derivatives with `Dual64` (one pass per
//! direction), second derivatives with `HyperDual64` (one pass per pair of
//! directions), and — for DMOC only, whose constraints already contain first
//! derivatives of the Lagrangian — directional third derivatives with
//! `HyperHyperDual64` (one pass per pair, the third direction being the
//! multiplier vector). Nothing here allocates: inputs are lifted into stack
//! arrays of length at most [`ZMAX`].

use horizon_arm::clearance::link_clearance_generic;
use horizon_arm::dynamics::{inverse_dynamics_generic, kinetic_energy_generic};
use horizon_arm::kinematics::{frames, Scalar};
use horizon_arm::{Arm, Obstacle, MAX_LINKS};
use num_dual::{Dual64, DualSVec64, HyperDual64, HyperDualSVec64, HyperHyperDual64};

/// Longest local argument vector: (q, q̇, q̈) of the largest arm.
pub(crate) const ZMAX: usize = 3 * MAX_LINKS;

/// A scalar function of a short vector, evaluable in any scalar type.
pub(crate) trait ScalarFn {
    fn eval<D: Scalar>(&self, y: &[D]) -> D;
}

fn lift<D: Scalar>(y: &[f64]) -> [D; ZMAX] {
    let mut a = [D::from(0.0); ZMAX];
    for (o, v) in a.iter_mut().zip(y) {
        *o = D::from(*v);
    }
    a
}

/// f(y).
#[inline]
pub(crate) fn value<F: ScalarFn>(f: &F, y: &[f64]) -> f64 {
    f.eval::<f64>(y)
}

/// ∂f/∂y_i.
#[inline]
pub(crate) fn first<F: ScalarFn>(f: &F, y: &[f64], i: usize) -> f64 {
    let mut a: [Dual64; ZMAX] = lift(y);
    a[i].eps = 1.0;
    f.eval(&a[..y.len()]).eps
}

/// ∂²f/∂y_i∂y_j.
#[inline]
pub(crate) fn second<F: ScalarFn>(f: &F, y: &[f64], i: usize, j: usize) -> f64 {
    let mut a: [HyperDual64; ZMAX] = lift(y);
    a[i].eps1 = 1.0;
    a[j].eps2 = 1.0;
    f.eval(&a[..y.len()]).eps1eps2
}

/// Σ_m w_m ∂³f/∂y_m∂y_i∂y_j.
#[inline]
pub(crate) fn third<F: ScalarFn>(f: &F, y: &[f64], w: &[f64], i: usize, j: usize) -> f64 {
    let mut a: [HyperHyperDual64; ZMAX] = lift(y);
    for (o, wm) in a.iter_mut().zip(w) {
        o.eps1 = *wm;
    }
    a[i].eps2 = 1.0;
    a[j].eps3 = 1.0;
    f.eval(&a[..y.len()]).eps1eps2eps3
}

/// Gradient of f over its first K arguments in one pass (`DualSVec64<K>`);
/// the remaining `y.len() − K` arguments are held constant.
#[inline]
fn gradient_k<F: ScalarFn, const K: usize>(f: &F, y: &[f64], out: &mut [f64]) {
    let mut a = [DualSVec64::<K>::from_re(0.0); ZMAX];
    for (i, (o, v)) in a.iter_mut().zip(y).enumerate() {
        *o = DualSVec64::<K>::from_re(*v);
        if i < K {
            *o = o.derivative(i);
        }
    }
    let r = f.eval(&a[..y.len()]);
    match r.eps.0 {
        Some(m) => out[..K].copy_from_slice(m.as_slice()),
        None => out[..K].iter_mut().for_each(|v| *v = 0.0),
    }
}

/// Hessian of f over its first K arguments in one pass (`HyperDualSVec64<K, K>`).
#[inline]
fn hessian_k<F: ScalarFn, const K: usize>(f: &F, y: &[f64], h: &mut [[f64; MAX_LINKS]; MAX_LINKS]) {
    let mut a = [HyperDualSVec64::<K, K>::from_re(0.0); MAX_LINKS];
    for (i, (o, v)) in a.iter_mut().zip(y).enumerate() {
        *o = HyperDualSVec64::<K, K>::from_re(*v);
        if i < K {
            *o = o.derivative1(i).derivative2(i);
        }
    }
    let r = f.eval(&a[..y.len()]);
    for j in 0..K {
        for k in 0..K {
            h[j][k] = r.eps1eps2.0.as_ref().map_or(0.0, |m| m[(j, k)]);
        }
    }
}

/// ∂f/∂y_j for j < m into `out[..m]`, in one vector-dual pass (m <= 8;
/// `y.len() <= MAX_LINKS` for m > 0).
pub(crate) fn gradient<F: ScalarFn>(f: &F, y: &[f64], m: usize, out: &mut [f64]) {
    match m {
        0 => {}
        1 => gradient_k::<F, 1>(f, y, out),
        2 => gradient_k::<F, 2>(f, y, out),
        3 => gradient_k::<F, 3>(f, y, out),
        4 => gradient_k::<F, 4>(f, y, out),
        5 => gradient_k::<F, 5>(f, y, out),
        6 => gradient_k::<F, 6>(f, y, out),
        7 => gradient_k::<F, 7>(f, y, out),
        8 => gradient_k::<F, 8>(f, y, out),
        _ => {
            for (j, o) in out.iter_mut().enumerate().take(m) {
                *o = first(f, y, j);
            }
        }
    }
}

/// ∂²f/∂y_j∂y_k for j, k < m into `h` (full square), in one hyper-dual-vector
/// pass (m <= MAX_LINKS; y of length <= MAX_LINKS).
pub(crate) fn hessian<F: ScalarFn>(f: &F, y: &[f64], m: usize, h: &mut [[f64; MAX_LINKS]; MAX_LINKS]) {
    match m {
        0 => {}
        1 => hessian_k::<F, 1>(f, y, h),
        2 => hessian_k::<F, 2>(f, y, h),
        3 => hessian_k::<F, 3>(f, y, h),
        4 => hessian_k::<F, 4>(f, y, h),
        5 => hessian_k::<F, 5>(f, y, h),
        6 => hessian_k::<F, 6>(f, y, h),
        7 => hessian_k::<F, 7>(f, y, h),
        8 => hessian_k::<F, 8>(f, y, h),
        _ => {
            for j in 0..m {
                for k in 0..=j {
                    let v = second(f, y, j, k);
                    h[j][k] = v;
                    h[k][j] = v;
                }
            }
        }
    }
}

/// ½‖p_tip(q) − r‖².
pub(crate) struct TipError<'a> {
    pub arm: &'a Arm,
    pub r: [f64; 2],
}

impl ScalarFn for TipError<'_> {
    fn eval<D: Scalar>(&self, q: &[D]) -> D {
        let f = frames(self.arm, q);
        let p = f.joint[self.arm.n()];
        let dx = p[0] - self.r[0];
        let dy = p[1] - self.r[1];
        (dx * dx + dy * dy) * 0.5
    }
}

/// Normalised clearance h_L(q, o) of one link.
pub(crate) struct LinkClearance<'a> {
    pub arm: &'a Arm,
    pub link: usize,
    pub obstacle: Obstacle,
}

impl ScalarFn for LinkClearance<'_> {
    fn eval<D: Scalar>(&self, q: &[D]) -> D {
        link_clearance_generic(self.arm, &frames(self.arm, q), self.link, &self.obstacle)
    }
}

/// Potential energy Σ m g y_com in any scalar.
pub(crate) fn potential_generic<D: Scalar>(arm: &Arm, q: &[D]) -> D {
    let g = arm.gravity();
    let mut v = D::from(0.0);
    if g == 0.0 {
        return v;
    }
    let f = frames(arm, q);
    for (i, l) in arm.links().iter().enumerate() {
        v += (f.joint[i][1] + f.u[i][1] * l.com) * (l.mass * g);
    }
    v
}

/// The midpoint discrete Lagrangian L_d(q0, q1) = h L((q0+q1)/2, (q1−q0)/h)
/// over y = (q0, q1).
pub(crate) struct DiscreteLagrangian<'a> {
    pub arm: &'a Arm,
    pub h: f64,
}

impl ScalarFn for DiscreteLagrangian<'_> {
    fn eval<D: Scalar>(&self, y: &[D]) -> D {
        let n = self.arm.n();
        let zero = D::from(0.0);
        let mut qm = [zero; MAX_LINKS];
        let mut v = [zero; MAX_LINKS];
        for i in 0..n {
            qm[i] = (y[i] + y[n + i]) * 0.5;
            v[i] = (y[n + i] - y[i]) * (1.0 / self.h);
        }
        (kinetic_energy_generic(self.arm, &qm[..n], &v[..n]) - potential_generic(self.arm, &qm[..n])) * self.h
    }
}

/// Kinetic energy T(q, v) over y = (q, v); ∂T/∂v = M(q)v is the momentum.
pub(crate) struct Kinetic<'a> {
    pub arm: &'a Arm,
}

impl ScalarFn for Kinetic<'_> {
    fn eval<D: Scalar>(&self, y: &[D]) -> D {
        let n = self.arm.n();
        kinetic_energy_generic(self.arm, &y[..n], &y[n..2 * n])
    }
}

/// Inverse dynamics τ = ID(q, q̇, q̈) over z = (q, q̇, q̈), with the set of
/// columns it depends on and the pairs of columns with a nonzero second
/// derivative (ID is linear in q̈ and, without gravity, independent of q₁).
#[derive(Clone, Debug)]
pub(crate) struct IdKernel {
    pub n: usize,
    /// Local columns (indices into z) the torque depends on.
    pub cols: Vec<usize>,
    /// Pairs (r, c), r >= c, of local columns with nonzero ∂²τ/∂z_r∂z_c.
    pub pairs: Vec<(usize, usize)>,
}

impl IdKernel {
    pub fn new(arm: &Arm) -> Self {
        let n = arm.n();
        let q0 = if arm.gravity() == 0.0 { 1 } else { 0 };
        let cols: Vec<usize> = (q0..3 * n).collect();
        let mut pairs = Vec::new();
        for &r in &cols {
            for &c in &cols {
                if r < c {
                    continue;
                }
                let kind = |i: usize| i / n; // 0 q, 1 q̇, 2 q̈
                let (kr, kc) = (kind(r), kind(c));
                // q̈–q̈ and q̈–q̇ second derivatives vanish (ID = M(q)q̈ + b(q, q̇)).
                if kr == 2 && kc >= 1 {
                    continue;
                }
                pairs.push((r, c));
            }
        }
        IdKernel { n, cols, pairs }
    }

    fn eval<D: Scalar>(arm: &Arm, z: &[D]) -> [D; MAX_LINKS] {
        let n = arm.n();
        inverse_dynamics_generic(arm, &z[..n], &z[n..2 * n], &z[2 * n..3 * n], arm.gravity())
    }

    /// τ = ID(z).
    pub fn value(&self, arm: &Arm, z: &[f64]) -> [f64; MAX_LINKS] {
        Self::eval::<f64>(arm, &z[..3 * self.n])
    }

    /// `jac[k][i] = ∂τ_i/∂z_{cols[k]}`: one `DualSVec64<3n>` pass for n <= 4,
    /// one `Dual64` pass per column otherwise.
    pub fn jacobian(&self, arm: &Arm, z: &[f64], jac: &mut [[f64; MAX_LINKS]; ZMAX]) {
        match self.n {
            1 => return self.jacobian_vec::<3>(arm, z, jac),
            2 => return self.jacobian_vec::<6>(arm, z, jac),
            3 => return self.jacobian_vec::<9>(arm, z, jac),
            4 => return self.jacobian_vec::<12>(arm, z, jac),
            _ => {}
        }
        self.jacobian_passes(arm, z, jac)
    }

    fn jacobian_vec<const M: usize>(&self, arm: &Arm, z: &[f64], jac: &mut [[f64; MAX_LINKS]; ZMAX]) {
        debug_assert_eq!(M, 3 * self.n);
        let mut a = [DualSVec64::<M>::from_re(0.0); M];
        for i in 0..M {
            a[i] = DualSVec64::<M>::from_re(z[i]).derivative(i);
        }
        let t = Self::eval(arm, &a);
        for i in 0..self.n {
            match &t[i].eps.0 {
                Some(m) => {
                    for (k, &c) in self.cols.iter().enumerate() {
                        jac[k][i] = m[c];
                    }
                }
                None => {
                    for k in 0..self.cols.len() {
                        jac[k][i] = 0.0;
                    }
                }
            }
        }
    }

    /// The Jacobian by one `Dual64` pass per column (reference implementation).
    pub fn jacobian_passes(&self, arm: &Arm, z: &[f64], jac: &mut [[f64; MAX_LINKS]; ZMAX]) {
        let base: [Dual64; ZMAX] = lift(&z[..3 * self.n]);
        for (k, &c) in self.cols.iter().enumerate() {
            let mut a = base;
            a[c].eps = 1.0;
            let t = Self::eval(arm, &a[..3 * self.n]);
            for i in 0..self.n {
                jac[k][i] = t[i].eps;
            }
        }
    }

    /// `out[p] = Σ_i λ_i ∂²τ_i/∂z_r∂z_c` for `(r, c) = pairs[p]`, exploiting
    /// ID = M(q)q̈ + c(q, q̇) + g(q) with c homogeneous quadratic in q̇ (no
    /// friction terms): with φ = λᵀID,
    /// * q̈–q: ∂²φ/∂q̈∂q_j = ∂(M(q)λ)/∂q_j (M symmetric), i.e. one `Dual64`
    ///   pass of ID(q, 0, λ; g = 0) seeded in q_j;
    /// * q̇–q̇: H_v(q) = ∂²(λᵀc)/∂q̇² is constant in q̇ and is recovered exactly
    ///   by polarisation, H_v,ik = Q(e_i + e_k) − Q(e_i) − Q(e_k), H_v,ii = 2Q(e_i),
    ///   with Q(v) = λᵀID(q, v, 0; g = 0);
    /// * q̇–q: ∂²φ/∂q̇∂q_j = (∂H_v/∂q_j) q̇, from the same polarisation passes
    ///   run in `Dual64` seeded in q_j;
    /// * q–q: one `HyperDual64` pass per pair (as in [`Self::hessian_passes`]).
    ///
    /// For n = 2 without gravity: 4 `Dual64` + 1 `HyperDual64` passes instead
    /// of 8 `HyperDual64` passes.
    pub fn hessian(&self, arm: &Arm, z: &[f64], lambda: &[f64], out: &mut [f64]) {
        let n = self.n;
        // Blocks [row][col] (local indices within q, q̇, q̈); every entry read
        // below is written first.
        let mut h_aq = [[0.0f64; MAX_LINKS]; MAX_LINKS]; // q̈–q
        let mut h_vq = [[0.0f64; MAX_LINKS]; MAX_LINKS]; // q̇–q
        let mut h_vv = [[0.0f64; MAX_LINKS]; MAX_LINKS]; // q̇–q̇
        // Columns of q the torque depends on.
        let q0 = self.cols.first().copied().unwrap_or(0).min(n);
        let zero = Dual64::from(0.0);
        let mut hv_done = false;
        for j in q0..n {
            let mut q = [zero; MAX_LINKS];
            for i in 0..n {
                q[i] = Dual64::from(z[i]);
            }
            q[j].eps = 1.0;
            let v0 = [zero; MAX_LINKS];
            // q̈–q block.
            let mut lam = [zero; MAX_LINKS];
            for i in 0..n {
                lam[i] = Dual64::from(lambda[i]);
            }
            let ml = inverse_dynamics_generic(arm, &q[..n], &v0[..n], &lam[..n], 0.0);
            for k in 0..n {
                h_aq[k][j] = ml[k].eps;
            }
            // Polarisation of Q(v) = λᵀ c(q, v).
            let quad = |v: &[Dual64; MAX_LINKS]| -> Dual64 {
                let t = inverse_dynamics_generic(arm, &q[..n], &v[..n], &v0[..n], 0.0);
                let mut s = zero;
                for i in 0..n {
                    s += t[i] * lambda[i];
                }
                s
            };
            let mut p1 = [zero; MAX_LINKS];
            for i in 0..n {
                let mut v = v0;
                v[i] = Dual64::from(1.0);
                p1[i] = quad(&v);
            }
            let mut hv = [[zero; MAX_LINKS]; MAX_LINKS];
            for i in 0..n {
                hv[i][i] = p1[i] * 2.0;
                for k in 0..i {
                    let mut v = v0;
                    v[i] = Dual64::from(1.0);
                    v[k] = Dual64::from(1.0);
                    let x = quad(&v) - p1[i] - p1[k];
                    hv[i][k] = x;
                    hv[k][i] = x;
                }
            }
            for i in 0..n {
                let mut s = 0.0;
                for k in 0..n {
                    s += hv[i][k].eps * z[n + k];
                }
                h_vq[i][j] = s;
            }
            if !hv_done {
                for i in 0..n {
                    for k in 0..=i {
                        h_vv[i][k] = hv[i][k].re;
                    }
                }
                hv_done = true;
            }
        }
        if !hv_done {
            // No q column (e.g. one link without gravity): H_v in f64.
            let v0 = [0.0f64; MAX_LINKS];
            let quad = |v: &[f64; MAX_LINKS]| -> f64 {
                let t = inverse_dynamics_generic(arm, &z[..n], &v[..n], &v0[..n], 0.0);
                (0..n).map(|i| t[i] * lambda[i]).sum()
            };
            let mut p1 = [0.0f64; MAX_LINKS];
            for i in 0..n {
                let mut v = v0;
                v[i] = 1.0;
                p1[i] = quad(&v);
            }
            for i in 0..n {
                h_vv[i][i] = 2.0 * p1[i];
                for k in 0..i {
                    let mut v = v0;
                    v[i] = 1.0;
                    v[k] = 1.0;
                    h_vv[i][k] = quad(&v) - p1[i] - p1[k];
                }
            }
        }
        // q–q block.
        for (p, &(r, c)) in self.pairs.iter().enumerate() {
            if r < n {
                let mut a: [HyperDual64; ZMAX] = lift(&z[..3 * n]);
                a[r].eps1 = 1.0;
                a[c].eps2 = 1.0;
                let t = Self::eval(arm, &a[..3 * n]);
                let mut s = 0.0;
                for i in 0..n {
                    s += lambda[i] * t[i].eps1eps2;
                }
                out[p] = s;
            } else if r < 2 * n {
                out[p] = if c < n { h_vq[r - n][c] } else { h_vv[r - n][c - n] };
            } else {
                out[p] = h_aq[r - 2 * n][c];
            }
        }
    }

    /// `out[p] = Σ_i λ_i ∂²τ_i/∂z_r∂z_c` for `(r, c) = pairs[p]`: one
    /// `HyperDual64` pass per pair (reference implementation). (A single
    /// `HyperDualSVec64<3n, 2n>` pass was measured 2x slower for n = 2:
    /// nalgebra's small-matrix products in every operation cost more than the
    /// repeated scalar passes.)
    #[allow(dead_code)]
    pub fn hessian_passes(&self, arm: &Arm, z: &[f64], lambda: &[f64], out: &mut [f64]) {
        let base: [HyperDual64; ZMAX] = lift(&z[..3 * self.n]);
        for (p, &(r, c)) in self.pairs.iter().enumerate() {
            let mut a = base;
            a[r].eps1 = 1.0;
            a[c].eps2 = 1.0;
            let t = Self::eval(arm, &a[..3 * self.n]);
            let mut s = 0.0;
            for i in 0..self.n {
                s += lambda[i] * t[i].eps1eps2;
            }
            out[p] = s;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use horizon_arm::{Ellipse, Limits, Link};

    fn arm(n: usize, gravity: f64) -> Arm {
        let links: Vec<Link> = (0..n)
            .map(|i| Link {
                length: 0.5 - 0.1 * i as f64,
                mass: 2.0 + i as f64,
                inertia: 0.3 + 0.05 * i as f64,
                com: 0.2 - 0.03 * i as f64,
                ellipse: Ellipse { center: 0.2, a: 0.16, b: 0.01 },
                q: Limits::new(-3.0, 3.0),
                qd: Limits::new(-10.0, 10.0),
                tau: Limits::new(-50.0, 50.0),
            })
            .collect();
        Arm::new(&links, gravity).unwrap()
    }

    #[test]
    fn structured_id_hessian_matches_hyperdual_passes() {
        for n in 1..=4 {
            for g in [0.0, 9.81] {
                let a = arm(n, g);
                let k = IdKernel::new(&a);
                let z: Vec<f64> = (0..3 * n).map(|i| 0.3 + 0.7 * (i as f64 * 1.3).sin()).collect();
                let lambda: Vec<f64> = (0..n).map(|i| 1.5 - 0.8 * i as f64).collect();
                let mut fast = vec![0.0; k.pairs.len()];
                let mut refr = vec![0.0; k.pairs.len()];
                k.hessian(&a, &z, &lambda, &mut fast);
                k.hessian_passes(&a, &z, &lambda, &mut refr);
                for (p, (f, r)) in fast.iter().zip(&refr).enumerate() {
                    assert!((f - r).abs() <= 1e-12 * (1.0 + r.abs()), "n {n} g {g} pair {:?}: {f} vs {r}", k.pairs[p]);
                }
            }
        }
    }
}
