//! Pointwise model functions and their exact derivatives.
//!
//! The ID rows ([`IdKernel`]) use the closed-form derivatives of
//! [`horizon_arm::PlanarDynamics`]; the clearance rows and the tracking cost
//! use closed forms from `horizon-arm` too (called from the transcription).
//! The dual-number paths here are kept as their test references. Everything
//! else (DMOC) runs the generic arm functions of `horizon-arm` on
//! forward-mode dual numbers: first derivatives with `Dual64` (one pass per
//! direction), second derivatives with `HyperDual64` (one pass per pair of
//! directions), and — for DMOC only, whose constraints already contain first
//! derivatives of the Lagrangian — directional third derivatives with
//! `HyperHyperDual64` (one pass per pair, the third direction being the
//! multiplier vector). Nothing here allocates: inputs are lifted into stack
//! arrays of length at most [`ZMAX`].

#[cfg(test)]
use horizon_arm::clearance::link_clearance_generic;
use horizon_arm::dynamics::{inverse_dynamics_generic, kinetic_energy_generic};
use horizon_arm::kinematics::{frames, Scalar};
use horizon_arm::planar::Trig;
#[cfg(test)]
use horizon_arm::Obstacle;
use horizon_arm::{Arm, PlanarDynamics, MAX_LINKS};
use num_dual::{Dual64, HyperDual64, HyperHyperDual64};
#[cfg(test)]
use num_dual::{DualSVec64, HyperDualSVec64};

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

/// f(y) (the tests' reference: the objective evaluates the tracking term on
/// cached frames).
#[cfg(test)]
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
#[cfg(test)]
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
#[cfg(test)]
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
#[cfg(test)]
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
#[cfg(test)]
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

/// ½‖p_tip(q) − r‖² (the tests' dual-number reference for the tracking
/// term's closed-form derivatives).
#[cfg(test)]
pub(crate) struct TipError<'a> {
    pub arm: &'a Arm,
    pub r: [f64; 2],
}

#[cfg(test)]
impl ScalarFn for TipError<'_> {
    fn eval<D: Scalar>(&self, q: &[D]) -> D {
        let f = frames(self.arm, q);
        let p = f.joint[self.arm.n()];
        let dx = p[0] - self.r[0];
        let dy = p[1] - self.r[1];
        (dx * dx + dy * dy) * 0.5
    }
}

/// Normalised clearance h_L(q, o) of one link, as a [`ScalarFn`] (the
/// dual-number reference for the closed-form derivatives of
/// [`horizon_arm::clearance::link_clearance_derivatives`] used by the rows).
#[cfg(test)]
pub(crate) struct LinkClearance<'a> {
    pub arm: &'a Arm,
    pub link: usize,
    pub obstacle: Obstacle,
}

#[cfg(test)]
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
///
/// Values and derivatives come from the absolute-angle form of the same
/// dynamics ([`horizon_arm::PlanarDynamics`]: closed-form Jacobian and
/// Hessian of λᵀID, O(n²) per point, no dual numbers); the RNEA on
/// dual numbers is kept as the reference ([`Self::jacobian_passes`],
/// [`Self::hessian_passes`], compared in the tests).
#[derive(Clone, Debug)]
pub(crate) struct IdKernel {
    pub n: usize,
    /// Local columns (indices into z) the torque depends on.
    pub cols: Vec<usize>,
    /// Pairs (r, c), r >= c, of local columns with nonzero ∂²τ/∂z_r∂z_c.
    pub pairs: Vec<(usize, usize)>,
    dynamics: PlanarDynamics,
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
        IdKernel { n, cols, pairs, dynamics: PlanarDynamics::new(arm) }
    }

    fn eval<D: Scalar>(arm: &Arm, z: &[D]) -> [D; MAX_LINKS] {
        let n = arm.n();
        inverse_dynamics_generic(arm, &z[..n], &z[n..2 * n], &z[2 * n..3 * n], arm.gravity())
    }

    /// The link angles' sin/cos at z's q part (for the `*_trig` methods:
    /// the transcription keeps them per row for the x it last evaluated).
    #[inline]
    pub fn trig(&self, q: &[f64]) -> Trig {
        self.dynamics.trig(&q[..self.n])
    }

    /// τ = ID(z).
    #[cfg(test)]
    #[inline]
    pub fn value(&self, z: &[f64]) -> [f64; MAX_LINKS] {
        let n = self.n;
        self.value_trig(&self.trig(z), &z[n..2 * n], &z[2 * n..3 * n])
    }

    /// τ = ID(q, q̇, q̈) with `t = self.trig(q)` (the `*_trig` methods take
    /// q̇ and q̈ as slices of length n, straight from x: no gathered z).
    #[inline]
    pub fn value_trig(&self, t: &Trig, qd: &[f64], qdd: &[f64]) -> [f64; MAX_LINKS] {
        self.dynamics.inverse_dynamics_trig(t, qd, qdd)
    }

    /// `jac[k][i] = ∂τ_i/∂z_{cols[k]}` (closed form).
    #[cfg(test)]
    pub fn jacobian(&self, z: &[f64], jac: &mut [[f64; MAX_LINKS]; ZMAX]) {
        let n = self.n;
        self.jacobian_trig(&self.trig(z), &z[n..2 * n], &z[2 * n..3 * n], jac)
    }

    /// `Self::jacobian` with `t = self.trig(q)`.
    pub fn jacobian_trig(&self, t: &Trig, qd: &[f64], qdd: &[f64], jac: &mut [[f64; MAX_LINKS]; ZMAX]) {
        let n = self.n;
        let mut b = [[[0.0; MAX_LINKS]; MAX_LINKS]; 3];
        let [dq, dqd, dqdd] = &mut b;
        self.dynamics.jacobian_trig(t, qd, qdd, dq, dqd, dqdd);
        for (k, &c) in self.cols.iter().enumerate() {
            let (blk, col) = (c / n, c % n);
            for i in 0..n {
                jac[k][i] = b[blk][i][col];
            }
        }
    }

    /// Gravity torque g(q) = ID(q, 0, 0) and, with `dg`, its Jacobian
    /// `dg[i][k] = ∂g_i/∂q_k`, with `t = self.trig(q)`.
    pub fn gravity_trig(&self, t: &Trig, dg: Option<&mut [[f64; MAX_LINKS]; MAX_LINKS]>) -> [f64; MAX_LINKS] {
        let z = [0.0; MAX_LINKS];
        let n = self.n;
        match dg {
            None => self.dynamics.inverse_dynamics_trig(t, &z[..n], &z[..n]),
            Some(dq) => {
                let (mut dqd, mut dqdd) = ([[0.0; MAX_LINKS]; MAX_LINKS], [[0.0; MAX_LINKS]; MAX_LINKS]);
                self.dynamics.jacobian_trig(t, &z[..n], &z[..n], dq, &mut dqd, &mut dqdd)
            }
        }
    }

    /// `h[j][k] = Σ_i λ_i ∂²g_i/∂q_j∂q_k` (the q–q block of λᵀID at rest).
    pub fn gravity_hessian_trig(&self, t: &Trig, lambda: &[f64], h: &mut [[f64; MAX_LINKS]; MAX_LINKS]) {
        let z = [0.0; MAX_LINKS];
        let n = self.n;
        let mut rest = [[[0.0; MAX_LINKS]; MAX_LINKS]; 3];
        let [hvq, hvv, haq] = &mut rest;
        self.dynamics.hessian_trig(t, &z[..n], &z[..n], &lambda[..n], h, hvq, hvv, haq);
    }

    /// The Jacobian by one `Dual64` RNEA pass per column (reference implementation).
    #[allow(dead_code)] // only the tests call the reference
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

    /// `out[p] = Σ_i λ_i ∂²τ_i/∂z_r∂z_c` for `(r, c) = pairs[p]` (closed form,
    /// [`PlanarDynamics::hessian`]).
    #[cfg(test)]
    pub fn hessian(&self, z: &[f64], lambda: &[f64], out: &mut [f64]) {
        let n = self.n;
        self.hessian_trig(&self.trig(z), &z[n..2 * n], &z[2 * n..3 * n], lambda, out)
    }

    /// `Self::hessian` with `t = self.trig(q)`.
    pub fn hessian_trig(&self, t: &Trig, qd: &[f64], qdd: &[f64], lambda: &[f64], out: &mut [f64]) {
        let n = self.n;
        let mut h = [[[0.0; MAX_LINKS]; MAX_LINKS]; 4];
        let [hqq, hvq, hvv, haq] = &mut h;
        self.dynamics.hessian_trig(t, qd, qdd, &lambda[..n], hqq, hvq, hvv, haq);
        for (p, &(r, c)) in self.pairs.iter().enumerate() {
            out[p] = match (r / n, c / n) {
                (0, 0) => h[0][r][c],
                (1, 0) => h[1][r - n][c],
                (1, 1) => h[2][r - n][c - n],
                _ => h[3][r - 2 * n][c],
            };
        }
    }

    /// `out[p] = Σ_i λ_i ∂²τ_i/∂z_r∂z_c` for `(r, c) = pairs[p]`: one
    /// `HyperDual64` pass per pair (reference implementation). (A single
    /// `HyperDualSVec64<3n, 2n>` pass was measured 2x slower for n = 2:
    /// nalgebra's small-matrix products in every operation cost more than the
    /// repeated scalar passes.)
    #[allow(dead_code)] // only the tests call the reference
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
                length: 0.5 - 0.04 * i as f64,
                mass: 2.0 + i as f64,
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

    #[test]
    fn closed_form_id_derivatives_match_rnea_dual_passes() {
        for n in 1..=MAX_LINKS {
            for g in [0.0, 9.81] {
                let a = arm(n, g);
                let k = IdKernel::new(&a);
                let z: Vec<f64> = (0..3 * n).map(|i| 0.3 + 0.7 * (i as f64 * 1.3).sin()).collect();
                let lambda: Vec<f64> = (0..n).map(|i| 1.5 - 0.8 * i as f64).collect();
                // Value against the RNEA.
                let v = k.value(&z);
                let r = IdKernel::eval::<f64>(&a, &z);
                for i in 0..n {
                    assert!(
                        (v[i] - r[i]).abs() <= 1e-12 * (1.0 + r[i].abs()),
                        "n {n} g {g} tau {i}: {} vs {}",
                        v[i],
                        r[i]
                    );
                }
                // Jacobian.
                let mut fast = [[0.0; MAX_LINKS]; ZMAX];
                let mut refr = [[0.0; MAX_LINKS]; ZMAX];
                k.jacobian(&z, &mut fast);
                k.jacobian_passes(&a, &z, &mut refr);
                for c in 0..k.cols.len() {
                    for i in 0..n {
                        let (f, r) = (fast[c][i], refr[c][i]);
                        assert!(
                            (f - r).abs() <= 1e-11 * (1.0 + r.abs()),
                            "n {n} g {g} col {} row {i}: {f} vs {r}",
                            k.cols[c]
                        );
                    }
                }
                // Hessian of λᵀID.
                let mut fast = vec![0.0; k.pairs.len()];
                let mut refr = vec![0.0; k.pairs.len()];
                k.hessian(&z, &lambda, &mut fast);
                k.hessian_passes(&a, &z, &lambda, &mut refr);
                for (p, (f, r)) in fast.iter().zip(&refr).enumerate() {
                    assert!((f - r).abs() <= 1e-11 * (1.0 + r.abs()), "n {n} g {g} pair {:?}: {f} vs {r}", k.pairs[p]);
                }
            }
        }
    }

    #[test]
    fn closed_form_clearance_derivatives_match_hyperdual_vectors() {
        use horizon_arm::clearance::link_clearance_derivatives;
        for n in 1..=MAX_LINKS {
            let a = arm(n, 0.0);
            for (seed, o) in [
                (0.4, Obstacle::point(0.3, 0.2)),
                (1.1, Obstacle::round(-0.2, 0.5, 0.03)),
                (-2.0, Obstacle::point(0.9, -0.4)),
            ] {
                let y: Vec<f64> = (0..n).map(|i| (seed * (i as f64 + 1.0)).sin() * 2.0).collect();
                for link in 0..n {
                    let f = LinkClearance { arm: &a, link, obstacle: o };
                    let m = link + 1;
                    let (mut g_ref, mut h_ref) = ([0.0; MAX_LINKS], [[0.0; MAX_LINKS]; MAX_LINKS]);
                    gradient(&f, &y, m, &mut g_ref);
                    hessian(&f, &y, m, &mut h_ref);
                    let (mut g, mut h) = ([0.0; MAX_LINKS], [[0.0; MAX_LINKS]; MAX_LINKS]);
                    let v = link_clearance_derivatives(&a, &frames(&a, &y), link, &o, &mut g, Some(&mut h));
                    assert!((v - value(&f, &y)).abs() < 1e-12);
                    for j in 0..m {
                        assert!(
                            (g[j] - g_ref[j]).abs() <= 1e-11 * (1.0 + g_ref[j].abs()),
                            "n {n} link {link} g{j}: {} vs {}",
                            g[j],
                            g_ref[j]
                        );
                        for k in 0..m {
                            let (x, r) = (h[j][k], h_ref[j][k]);
                            assert!(
                                (x - r).abs() <= 1e-10 * (1.0 + r.abs()),
                                "n {n} link {link} h({j},{k}): {x} vs {r}"
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn closed_form_tip_error_derivatives_match_hyperdual_vectors() {
        use horizon_arm::kinematics::tip_error_derivatives;
        for n in 1..=MAX_LINKS {
            let a = arm(n, 0.0);
            for (seed, r) in [(0.4, [0.3, 0.2]), (1.1, [-0.2, 0.5]), (-2.0, [0.9, -0.4])] {
                let y: Vec<f64> = (0..n).map(|i| (seed * (i as f64 + 1.0)).sin() * 2.0).collect();
                let f = TipError { arm: &a, r };
                let (mut g_ref, mut h_ref) = ([0.0; MAX_LINKS], [[0.0; MAX_LINKS]; MAX_LINKS]);
                gradient(&f, &y, n, &mut g_ref);
                hessian(&f, &y, n, &mut h_ref);
                let (mut g, mut h) = ([0.0; MAX_LINKS], [[0.0; MAX_LINKS]; MAX_LINKS]);
                let v = tip_error_derivatives(&a, &frames(&a, &y), r, &mut g, Some(&mut h));
                assert!((v - value(&f, &y)).abs() < 1e-12);
                for j in 0..n {
                    assert!(
                        (g[j] - g_ref[j]).abs() <= 1e-11 * (1.0 + g_ref[j].abs()),
                        "n {n} g{j}: {} vs {}",
                        g[j],
                        g_ref[j]
                    );
                    for k in 0..n {
                        let (x, r) = (h[j][k], h_ref[j][k]);
                        assert!((x - r).abs() <= 1e-11 * (1.0 + r.abs()), "n {n} h({j},{k}): {x} vs {r}");
                    }
                }
            }
        }
    }
}
