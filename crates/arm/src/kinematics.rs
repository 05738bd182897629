//! Forward kinematics, the tip Jacobian and its time derivative.
//!
//! Functions are generic over [`Scalar`] (f64 or a num-dual number), so the
//! same code gives values and exact derivatives.

use crate::{Arm, Jacobian, Joints, Point, MAX_LINKS};
use num_dual::DualNum;

/// A real scalar the model can be evaluated in: `f64`, or a (nested)
/// num-dual number for forward-mode derivatives.
pub trait Scalar: DualNum<Primitive = f64> + Copy {}
impl<T: DualNum<Primitive = f64> + Copy> Scalar for T {}

/// ⊥(x, y) = (−y, x): the derivative of a rotated vector.
#[inline]
pub(crate) fn perp<D: Scalar>(v: [D; 2]) -> [D; 2] {
    [-v[1], v[0]]
}
#[inline]
pub(crate) fn cross<D: Scalar>(a: [D; 2], b: [D; 2]) -> D {
    a[0] * b[1] - a[1] * b[0]
}

/// Link angles and joint points of one configuration.
#[derive(Clone, Copy, Debug)]
pub struct Frames<D> {
    /// φ_L = q_1 + … + q_L.
    pub phi: [D; MAX_LINKS],
    /// (cos φ_L, sin φ_L).
    pub u: [[D; 2]; MAX_LINKS],
    /// `joint[0]` is the base, `joint[L]` the end of link L; `joint[n]` is the tip.
    pub joint: [[D; 2]; MAX_LINKS + 1],
}

/// Link angles, directions and joint points for configuration `q` (length n).
pub fn frames<D: Scalar>(arm: &Arm, q: &[D]) -> Frames<D> {
    let zero = D::from(0.0);
    let mut f = Frames { phi: [zero; MAX_LINKS], u: [[zero; 2]; MAX_LINKS], joint: [[zero; 2]; MAX_LINKS + 1] };
    let mut phi = zero;
    for (i, link) in arm.links().iter().enumerate() {
        phi += q[i];
        let (s, c) = phi.sin_cos();
        f.phi[i] = phi;
        f.u[i] = [c, s];
        f.joint[i + 1] = [f.joint[i][0] + c * link.length, f.joint[i][1] + s * link.length];
    }
    f
}

/// [`frames`] written into `f` (f64): only the entries of the first n links
/// (and joint points 0..=n) are written, the rest is left as is.
#[inline]
pub fn frames_into(arm: &Arm, q: &[f64], f: &mut Frames<f64>) {
    let mut phi = 0.0;
    f.joint[0] = [0.0, 0.0];
    for (i, link) in arm.links().iter().enumerate() {
        phi += q[i];
        let (s, c) = phi.sin_cos();
        f.phi[i] = phi;
        f.u[i] = [c, s];
        f.joint[i + 1] = [f.joint[i][0] + c * link.length, f.joint[i][1] + s * link.length];
    }
}

/// ½‖p_tip − r‖² and its exact derivatives from the frames of q (f64):
/// `grad[k]` for k < n and, if given, the full n×n `hess`. With d_k = p − p_k
/// (p the tip, p_k joint point k) and e = p − r: ∂p/∂q_k = ⊥d_k and
/// ∂²p/∂q_k∂q_m = −d_max(k,m), so ∂/∂q_k = e·⊥d_k and
/// ∂²/∂q_k∂q_m = d_k·d_m − e·d_max(k,m).
pub fn tip_error_derivatives(
    arm: &Arm,
    f: &Frames<f64>,
    r: [f64; 2],
    grad: &mut [f64],
    hess: Option<&mut [[f64; MAX_LINKS]; MAX_LINKS]>,
) -> f64 {
    let n = arm.n();
    let p = f.joint[n];
    let e = [p[0] - r[0], p[1] - r[1]];
    let mut d = [[0.0; 2]; MAX_LINKS];
    for k in 0..n {
        d[k] = [p[0] - f.joint[k][0], p[1] - f.joint[k][1]];
        let w = perp(d[k]);
        grad[k] = e[0] * w[0] + e[1] * w[1];
    }
    if let Some(h) = hess {
        for k in 0..n {
            for m in 0..=k {
                // max(k, m) = k.
                let x = d[k][0] * d[m][0] + d[k][1] * d[m][1] - (e[0] * d[k][0] + e[1] * d[k][1]);
                h[k][m] = x;
                h[m][k] = x;
            }
        }
    }
    0.5 * (e[0] * e[0] + e[1] * e[1])
}

/// Centre of link `link`'s (0-based) ellipse and its angle φ.
pub fn ellipse_pose<D: Scalar>(arm: &Arm, f: &Frames<D>, link: usize) -> ([D; 2], D) {
    let c = arm.link(link).ellipse.center;
    let p = f.joint[link];
    let u = f.u[link];
    ([p[0] + u[0] * c, p[1] + u[1] * c], f.phi[link])
}

fn slice(q: &Joints, n: usize) -> &[f64] {
    &q.as_slice()[..n]
}
fn pt(p: [f64; 2]) -> Point {
    Point::new(p[0], p[1])
}

impl Arm {
    /// Base, joint points and tip: `n + 1` points (entries past that are zero).
    pub fn joint_points(&self, q: &Joints) -> [Point; MAX_LINKS + 1] {
        let f = frames(self, slice(q, self.n()));
        let mut out = [Point::zeros(); MAX_LINKS + 1];
        for (o, p) in out.iter_mut().zip(f.joint.iter()) {
            *o = pt(*p);
        }
        out
    }
    /// The tip position.
    pub fn tip(&self, q: &Joints) -> Point {
        pt(frames(self, slice(q, self.n())).joint[self.n()])
    }
    /// Centre and angle of link `link`'s (0-based) ellipse.
    pub fn ellipse_pose(&self, q: &Joints, link: usize) -> (Point, f64) {
        let f = frames(self, slice(q, self.n()));
        let (c, phi) = ellipse_pose(self, &f, link);
        (pt(c), phi)
    }
    /// Tip Jacobian ∂p_tip/∂q (2×n block).
    pub fn tip_jacobian(&self, q: &Joints) -> Jacobian {
        let n = self.n();
        let f = frames(self, slice(q, n));
        let tip = f.joint[n];
        let mut j = Jacobian::zeros();
        for k in 0..n {
            // Turning joint k rotates everything beyond joint point k about it.
            let d = perp([tip[0] - f.joint[k][0], tip[1] - f.joint[k][1]]);
            j[(0, k)] = d[0];
            j[(1, k)] = d[1];
        }
        j
    }
    /// Velocities of the joint points (index 0 is the base, n the tip).
    fn joint_velocities(&self, f: &Frames<f64>, qd: &Joints) -> [[f64; 2]; MAX_LINKS + 1] {
        let mut v = [[0.0; 2]; MAX_LINKS + 1];
        let mut omega = 0.0;
        for (i, link) in self.links().iter().enumerate() {
            omega += qd[i];
            let w = perp(f.u[i]);
            v[i + 1] = [v[i][0] + omega * link.length * w[0], v[i][1] + omega * link.length * w[1]];
        }
        v
    }
    /// Tip velocity J(q) q̇.
    pub fn tip_velocity(&self, q: &Joints, qd: &Joints) -> Point {
        self.tip_jacobian(q) * qd
    }
    /// Time derivative of the tip Jacobian along (q, q̇).
    pub fn tip_jacobian_dot(&self, q: &Joints, qd: &Joints) -> Jacobian {
        let n = self.n();
        let f = frames(self, slice(q, n));
        let v = self.joint_velocities(&f, qd);
        let mut jd = Jacobian::zeros();
        for k in 0..n {
            let d = perp([v[n][0] - v[k][0], v[n][1] - v[k][1]]);
            jd[(0, k)] = d[0];
            jd[(1, k)] = d[1];
        }
        jd
    }
}
