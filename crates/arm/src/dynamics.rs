//! Rigid-body dynamics of the planar chain by recursive Newton-Euler.
//!
//! M(q) q̈ + C(q, q̇) q̇ + g(q) = τ.
//!
//! Everything is derived from one generic RNEA pass ([`inverse_dynamics_generic`]),
//! never from per-n hand formulas: M(q) column j is RNEA(q, 0, e_j) without
//! gravity, C(q,q̇)q̇ is RNEA(q, q̇, 0) without gravity, g(q) is RNEA(q, 0, 0).
//! Derivatives come from running the same code on num-dual numbers (exact to
//! rounding, not finite differences); forward-dynamics derivatives follow from
//! differentiating M q̈ = τ − b:  ∂q̈/∂x = −M⁻¹ ∂ID/∂x|_{q̈ fixed}, ∂q̈/∂τ = M⁻¹.

use crate::kinematics::{cross, perp, Scalar};
use crate::linalg::{cholesky, cholesky_solve};
use crate::{Arm, JointMatrix, Joints, MAX_LINKS};
use num_dual::Dual64;

/// Inverse dynamics τ = M(q)q̈ + C(q,q̇)q̇ + g(q) for slices of length n, in any
/// scalar. `gravity` is the acceleration along −y (pass 0 to drop it).
pub fn inverse_dynamics_generic<D: Scalar>(arm: &Arm, q: &[D], qd: &[D], qdd: &[D], gravity: f64) -> [D; MAX_LINKS] {
    rnea(arm, q, qd, qdd, gravity, |_, phi| phi.sin_cos())
}

/// The RNEA pass of [`inverse_dynamics_generic`] with (sin φ_i, cos φ_i) of
/// link i's angle φ_i = q_1 + … + q_i from `sin_cos(i, φ_i)`: forward
/// dynamics passes the values its mass matrix's frames already hold (the
/// same `sin_cos` of the same φ, so the result is bitwise the same).
#[inline]
fn rnea<D: Scalar>(
    arm: &Arm,
    q: &[D],
    qd: &[D],
    qdd: &[D],
    gravity: f64,
    sin_cos: impl Fn(usize, D) -> (D, D),
) -> [D; MAX_LINKS] {
    let n = arm.n();
    let zero = D::from(0.0);
    let mut u = [[zero; 2]; MAX_LINKS];
    let mut acc_com = [[zero; 2]; MAX_LINKS];
    let mut alpha = [zero; MAX_LINKS];
    // Gravity enters as an upward acceleration of the base.
    let mut acc_joint = [zero, D::from(gravity)];
    let (mut phi, mut omega, mut alph) = (zero, zero, zero);
    for (i, link) in arm.links().iter().enumerate() {
        phi += q[i];
        omega += qd[i];
        alph += qdd[i];
        let (s, c) = sin_cos(i, phi);
        u[i] = [c, s];
        alpha[i] = alph;
        let w2 = omega * omega;
        let rc = [c * link.com, s * link.com];
        let rl = [c * link.length, s * link.length];
        let pc = perp(rc);
        let pl = perp(rl);
        acc_com[i] = [acc_joint[0] + alph * pc[0] - w2 * rc[0], acc_joint[1] + alph * pc[1] - w2 * rc[1]];
        acc_joint = [acc_joint[0] + alph * pl[0] - w2 * rl[0], acc_joint[1] + alph * pl[1] - w2 * rl[1]];
    }
    let mut tau = [zero; MAX_LINKS];
    // Force and moment exerted on link i+1 by link i, propagated base-ward.
    let mut f_next = [zero; 2];
    let mut n_next = zero;
    for i in (0..n).rev() {
        let link = arm.link(i);
        let force = [acc_com[i][0] * link.mass, acc_com[i][1] * link.mass];
        let rc = [u[i][0] * link.com, u[i][1] * link.com];
        let rl = [u[i][0] * link.length, u[i][1] * link.length];
        let moment = n_next + alpha[i] * link.inertia + cross(rc, force) + cross(rl, f_next);
        tau[i] = moment;
        f_next = [force[0] + f_next[0], force[1] + f_next[1]];
        n_next = moment;
    }
    tau
}

/// M(q) in any scalar (n RNEA passes with unit accelerations).
pub fn mass_matrix_generic<D: Scalar>(arm: &Arm, q: &[D]) -> [[D; MAX_LINKS]; MAX_LINKS] {
    let n = arm.n();
    let zero = D::from(0.0);
    let qd = [zero; MAX_LINKS];
    let mut m = [[zero; MAX_LINKS]; MAX_LINKS];
    for j in 0..n {
        let mut e = [zero; MAX_LINKS];
        e[j] = D::from(1.0);
        let col = inverse_dynamics_generic(arm, q, &qd[..n], &e[..n], 0.0);
        for i in 0..n {
            m[i][j] = col[i];
        }
    }
    m
}

/// Kinetic energy ½ Σ (m |v_c|² + I ω²) in any scalar.
pub fn kinetic_energy_generic<D: Scalar>(arm: &Arm, q: &[D], qd: &[D]) -> D {
    let zero = D::from(0.0);
    let (mut phi, mut omega) = (zero, zero);
    let mut v_joint = [zero; 2];
    let mut t = zero;
    for (i, link) in arm.links().iter().enumerate() {
        phi += q[i];
        omega += qd[i];
        let (s, c) = phi.sin_cos();
        let pc = perp([c * link.com, s * link.com]);
        let pl = perp([c * link.length, s * link.length]);
        let vc = [v_joint[0] + omega * pc[0], v_joint[1] + omega * pc[1]];
        t += (vc[0] * vc[0] + vc[1] * vc[1]) * (0.5 * link.mass) + omega * omega * (0.5 * link.inertia);
        v_joint = [v_joint[0] + omega * pl[0], v_joint[1] + omega * pl[1]];
    }
    t
}

/// Exact first derivatives of forward dynamics at one point.
#[derive(Clone, Copy, Debug)]
pub struct ForwardDynamicsDerivatives {
    /// q̈ = FD(q, q̇, τ).
    pub qdd: Joints,
    /// ∂q̈/∂q.
    pub dq: JointMatrix,
    /// ∂q̈/∂q̇.
    pub dqd: JointMatrix,
    /// ∂q̈/∂τ = M(q)⁻¹.
    pub dtau: JointMatrix,
}

/// Exact first derivatives of inverse dynamics at one point.
#[derive(Clone, Copy, Debug)]
pub struct InverseDynamicsDerivatives {
    /// τ = ID(q, q̇, q̈).
    pub tau: Joints,
    /// ∂τ/∂q.
    pub dq: JointMatrix,
    /// ∂τ/∂q̇.
    pub dqd: JointMatrix,
    /// ∂τ/∂q̈ = M(q).
    pub dqdd: JointMatrix,
}

fn to_joints(a: &[f64; MAX_LINKS]) -> Joints {
    Joints::from_column_slice(a)
}

impl Arm {
    fn q(&self, v: &Joints) -> [f64; MAX_LINKS] {
        let mut a = [0.0; MAX_LINKS];
        a[..self.n()].copy_from_slice(&v.as_slice()[..self.n()]);
        a
    }

    /// τ = M(q)q̈ + C(q,q̇)q̇ + g(q).
    pub fn inverse_dynamics(&self, q: &Joints, qd: &Joints, qdd: &Joints) -> Joints {
        let n = self.n();
        let (q, qd, qdd) = (self.q(q), self.q(qd), self.q(qdd));
        to_joints(&inverse_dynamics_generic(self, &q[..n], &qd[..n], &qdd[..n], self.gravity()))
    }
    /// M(q), symmetric positive definite (n×n block; the rest is zero).
    ///
    /// Computed from one forward-kinematics pass with the composite form
    /// M_ij = Σ_{k ≥ max(i,j)} m_k (c_k − p_i)·(c_k − p_j) + I_k (c_k the centre
    /// of mass of link k, p_i joint i): ∂c_k/∂q_i = ⊥(c_k − p_i). It equals
    /// [`mass_matrix_generic`] (tested) at a fraction of the cost of n RNEA passes.
    pub fn mass_matrix(&self, q: &Joints) -> JointMatrix {
        let n = self.n();
        let f = crate::kinematics::frames(self, &self.q(q)[..n]);
        self.mass_matrix_from_frames(&f)
    }
    /// [`Arm::mass_matrix`] from the frames of q.
    fn mass_matrix_from_frames(&self, f: &crate::kinematics::Frames<f64>) -> JointMatrix {
        let n = self.n();
        let mut com = [[0.0; 2]; MAX_LINKS];
        for (k, l) in self.links().iter().enumerate() {
            com[k] = [f.joint[k][0] + f.u[k][0] * l.com, f.joint[k][1] + f.u[k][1] * l.com];
        }
        let mut m = JointMatrix::zeros();
        for i in 0..n {
            for j in i..n {
                let mut s = 0.0;
                for k in j..n {
                    let l = self.link(k);
                    let a = [com[k][0] - f.joint[i][0], com[k][1] - f.joint[i][1]];
                    let b = [com[k][0] - f.joint[j][0], com[k][1] - f.joint[j][1]];
                    s += l.mass * (a[0] * b[0] + a[1] * b[1]) + l.inertia;
                }
                m[(i, j)] = s;
                m[(j, i)] = s;
            }
        }
        m
    }
    /// ∂M/∂q_k.
    pub fn mass_matrix_partial(&self, q: &Joints, k: usize) -> JointMatrix {
        let n = self.n();
        let mut qq = [Dual64::from(0.0); MAX_LINKS];
        for i in 0..n {
            qq[i] = Dual64::from(q[i]);
        }
        qq[k].eps = 1.0;
        let m = mass_matrix_generic(self, &qq[..n]);
        JointMatrix::from_fn(|i, j| m[i][j].eps)
    }
    /// Ṁ = Σ_k ∂M/∂q_k q̇_k.
    pub fn mass_matrix_dot(&self, q: &Joints, qd: &Joints) -> JointMatrix {
        let mut out = JointMatrix::zeros();
        for k in 0..self.n() {
            out += self.mass_matrix_partial(q, k) * qd[k];
        }
        out
    }
    /// The Coriolis/centrifugal matrix C(q, q̇) from Christoffel symbols, so
    /// that C q̇ is the velocity bias and Ṁ − 2C is skew-symmetric.
    pub fn coriolis_matrix(&self, q: &Joints, qd: &Joints) -> JointMatrix {
        let n = self.n();
        let mut dm = [JointMatrix::zeros(); MAX_LINKS];
        for k in 0..n {
            dm[k] = self.mass_matrix_partial(q, k);
        }
        let mut c = JointMatrix::zeros();
        for i in 0..n {
            for j in 0..n {
                let mut s = 0.0;
                for k in 0..n {
                    s += 0.5 * (dm[k][(i, j)] + dm[j][(i, k)] - dm[i][(j, k)]) * qd[k];
                }
                c[(i, j)] = s;
            }
        }
        c
    }
    /// C(q, q̇) q̇ (no gravity).
    pub fn coriolis(&self, q: &Joints, qd: &Joints) -> Joints {
        let n = self.n();
        let (q, qd) = (self.q(q), self.q(qd));
        to_joints(&inverse_dynamics_generic(self, &q[..n], &qd[..n], &[0.0; MAX_LINKS][..n], 0.0))
    }
    /// g(q): the torque that holds the arm still against gravity.
    pub fn gravity_torque(&self, q: &Joints) -> Joints {
        let n = self.n();
        let q = self.q(q);
        let z = [0.0; MAX_LINKS];
        to_joints(&inverse_dynamics_generic(self, &q[..n], &z[..n], &z[..n], self.gravity()))
    }
    /// C(q,q̇)q̇ + g(q).
    pub fn bias(&self, q: &Joints, qd: &Joints) -> Joints {
        self.inverse_dynamics(q, qd, &Joints::zeros())
    }
    /// q̈ = M(q)⁻¹ (τ − C(q,q̇)q̇ − g(q)). Returns NaNs only if M is singular,
    /// which cannot happen for an arm built by [`Arm::new`].
    pub fn forward_dynamics(&self, q: &Joints, qd: &Joints, tau: &Joints) -> Joints {
        let n = self.n();
        // One kinematics pass for M(q) and the bias C q̇ + g (as `mass_matrix`
        // and `bias`, which each computed the link angles' sin_cos).
        let qa = self.q(q);
        let f = crate::kinematics::frames(self, &qa[..n]);
        let mut l = self.mass_matrix_from_frames(&f);
        let mut rhs = Joints::zeros();
        let z = [0.0; MAX_LINKS];
        let b =
            to_joints(&rnea(self, &qa[..n], &self.q(qd)[..n], &z[..n], self.gravity(), |i, _| (f.u[i][1], f.u[i][0])));
        for i in 0..n {
            rhs[i] = tau[i] - b[i];
        }
        if !cholesky(&mut l, n) {
            return Joints::from_element(f64::NAN);
        }
        cholesky_solve(&l, n, &mut rhs);
        rhs
    }
    /// M(q)⁻¹ (n×n block).
    pub fn mass_matrix_inverse(&self, q: &Joints) -> JointMatrix {
        let n = self.n();
        let mut l = self.mass_matrix(q);
        let ok = cholesky(&mut l, n);
        let mut inv = JointMatrix::zeros();
        for j in 0..n {
            let mut e = Joints::zeros();
            if ok {
                e[j] = 1.0;
                cholesky_solve(&l, n, &mut e);
            } else {
                e.fill(f64::NAN);
            }
            inv.set_column(j, &e);
        }
        inv
    }
    /// Inverse dynamics and its exact partial derivatives.
    pub fn inverse_dynamics_derivatives(&self, q: &Joints, qd: &Joints, qdd: &Joints) -> InverseDynamicsDerivatives {
        let n = self.n();
        let g = self.gravity();
        let lift = |v: &Joints| {
            let mut a = [Dual64::from(0.0); MAX_LINKS];
            for i in 0..n {
                a[i] = Dual64::from(v[i]);
            }
            a
        };
        let (dq0, dqd0, dqdd0) = (lift(q), lift(qd), lift(qdd));
        let mut out = InverseDynamicsDerivatives {
            tau: self.inverse_dynamics(q, qd, qdd),
            dq: JointMatrix::zeros(),
            dqd: JointMatrix::zeros(),
            dqdd: self.mass_matrix(q),
        };
        for k in 0..n {
            let mut a = dq0;
            a[k].eps = 1.0;
            let t = inverse_dynamics_generic(self, &a[..n], &dqd0[..n], &dqdd0[..n], g);
            let mut b = dqd0;
            b[k].eps = 1.0;
            let s = inverse_dynamics_generic(self, &dq0[..n], &b[..n], &dqdd0[..n], g);
            for i in 0..n {
                out.dq[(i, k)] = t[i].eps;
                out.dqd[(i, k)] = s[i].eps;
            }
        }
        out
    }
    /// Forward dynamics and its exact partial derivatives.
    pub fn forward_dynamics_derivatives(&self, q: &Joints, qd: &Joints, tau: &Joints) -> ForwardDynamicsDerivatives {
        let minv = self.mass_matrix_inverse(q);
        let qdd = self.forward_dynamics(q, qd, tau);
        let id = self.inverse_dynamics_derivatives(q, qd, &qdd);
        ForwardDynamicsDerivatives { qdd, dq: -(minv * id.dq), dqd: -(minv * id.dqd), dtau: minv }
    }
    /// Kinetic energy ½ q̇ᵀ M(q) q̇.
    pub fn kinetic_energy(&self, q: &Joints, qd: &Joints) -> f64 {
        let n = self.n();
        kinetic_energy_generic(self, &self.q(q)[..n], &self.q(qd)[..n])
    }
    /// Potential energy Σ m_L g y_com,L (zero at the base height).
    pub fn potential_energy(&self, q: &Joints) -> f64 {
        let f = crate::kinematics::frames(self, &self.q(q)[..self.n()]);
        self.links()
            .iter()
            .enumerate()
            .map(|(i, l)| l.mass * self.gravity() * (f.joint[i][1] + f.u[i][1] * l.com))
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Ellipse, Limits, Link};

    /// `forward_dynamics` shares one kinematics pass between M(q) and the
    /// bias: bitwise the same as solving with `mass_matrix` and `bias`.
    #[test]
    fn forward_dynamics_matches_mass_matrix_and_bias_bitwise() {
        for n in 1..=MAX_LINKS {
            let links: Vec<Link> = (0..n)
                .map(|i| {
                    let l = 0.3 + 0.1 * i as f64;
                    Link {
                        length: l,
                        mass: 1.0 + 0.4 * i as f64,
                        inertia: 0.02 + 0.01 * i as f64,
                        com: 0.4 * l,
                        ellipse: Ellipse { center: l / 2.0, a: 0.6 * l, b: 0.05 },
                        q: Limits::new(-3.0, 3.0),
                        qd: Limits::new(-10.0, 10.0),
                        tau: Limits::new(-50.0, 50.0),
                    }
                })
                .collect();
            let arm = Arm::new(&links, 9.81).unwrap();
            for seed in [0.3, 1.7, -2.9] {
                let v = |k: f64| Joints::from_fn(|i, _| if i < n { (seed * (i as f64 + k)).sin() * 2.0 } else { 0.0 });
                let (q, qd, tau) = (v(1.0), v(2.5), v(4.0) * 10.0);
                let mut l = arm.mass_matrix(&q);
                let b = arm.bias(&q, &qd);
                let mut want = Joints::zeros();
                for i in 0..n {
                    want[i] = tau[i] - b[i];
                }
                assert!(cholesky(&mut l, n));
                cholesky_solve(&l, n, &mut want);
                let got = arm.forward_dynamics(&q, &qd, &tau);
                for i in 0..MAX_LINKS {
                    assert_eq!(got[i].to_bits(), want[i].to_bits(), "n {n} seed {seed} entry {i}");
                }
            }
        }
    }
}
