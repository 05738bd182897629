//! Clearance between a link's ellipse and an obstacle.
//!
//! Link L is enclosed by an ellipse centred at p = joint_L + c_L u on the link
//! axis, with semi-axes a (along) and b (across), rotated by φ_L. With
//! d = o − p, u = (cos φ, sin φ), v = (−sin φ, cos φ):
//!
//! ```text
//!   h = (d·u)² / a² + (d·v)² / b² − 1      (≥ 0: clear)
//! ```
//!
//! d·u = d_x cos φ + d_y sin φ — the thesis (eq. 3.14 / 4.11) writes a minus
//! here, which is wrong. A round obstacle of radius r inflates both semi-axes
//! by r (conservative: the inflated ellipse contains the Minkowski sum).
//! `h` is "normalised clearance": −1 at the ellipse centre, 0 on its boundary.

use crate::kinematics::{frames, Frames, Scalar};
use crate::model::annulus;
use crate::{Arm, Joints, Point, MAX_LINKS};

/// A point obstacle with an optional radius.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Obstacle {
    /// Position in the base frame (m).
    pub at: Point,
    /// Radius (m); 0 for a point.
    pub radius: f64,
}

impl Obstacle {
    /// A point obstacle at (x, y) in the base frame (m).
    pub fn point(x: f64, y: f64) -> Self {
        Obstacle { at: Point::new(x, y), radius: 0.0 }
    }
    /// A round obstacle of `radius` centred at (x, y) in the base frame (m).
    pub fn round(x: f64, y: f64, radius: f64) -> Self {
        Obstacle { at: Point::new(x, y), radius }
    }
}

/// The smallest normalised clearance and where it occurs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clearance {
    /// min over links (and obstacles) of h; negative means inside an ellipse.
    pub value: f64,
    /// 0-based link index of the minimum.
    pub link: usize,
    /// Index of the obstacle of the minimum.
    pub obstacle: usize,
}

impl Clearance {
    /// No obstacle at all: clearance is +∞.
    pub const CLEAR: Clearance = Clearance { value: f64::INFINITY, link: 0, obstacle: 0 };
    /// Whether no link is inside an obstacle's inflated ellipse (h ≥ 0).
    pub fn is_clear(&self) -> bool {
        self.value >= 0.0
    }
}

/// h for link `link` (0-based) in any scalar, given the frames of q.
pub fn link_clearance_generic<D: Scalar>(arm: &Arm, f: &Frames<D>, link: usize, obstacle: &Obstacle) -> D {
    let l = arm.link(link);
    let e = l.ellipse;
    let p = f.joint[link];
    let u = f.u[link];
    let cx = p[0] + u[0] * e.center;
    let cy = p[1] + u[1] * e.center;
    let dx = -cx + obstacle.at.x;
    let dy = -cy + obstacle.at.y;
    let along = dx * u[0] + dy * u[1];
    let across = -dx * u[1] + dy * u[0];
    let a = e.a + obstacle.radius;
    let b = e.b + obstacle.radius;
    along * along * (1.0 / (a * a)) + across * across * (1.0 / (b * b)) - 1.0
}

/// h of link `link` (0-based) and its exact derivatives with respect to
/// q_0..=q_link, from the frames of q (f64): `grad[k] = ∂h/∂q_k` and, if
/// given, `hess[k][m] = ∂²h/∂q_k∂q_m` for k, m <= link (other entries are
/// not touched). Closed form: with c the ellipse centre, r_k = c − p_k
/// (p_k joint point k), d = o − c, α = d·u, β = d·v,
///
/// ```text
///   ∂α/∂q_k = r_k·v + β              ∂β/∂q_k = −r_k·u − α
///   ∂²α/∂q_k∂q_m = −r_min(k,m)·u − α   ∂²β/∂q_k∂q_m = −r_min(k,m)·v − β
/// ```
///
/// (joint k turns c about p_k, ∂c/∂q_k = ⊥r_k, and the axes, ∂u/∂q_k = v,
/// ∂v/∂q_k = −u), and h = α²/a² + β²/b² − 1.
pub fn link_clearance_derivatives(
    arm: &Arm,
    f: &Frames<f64>,
    link: usize,
    obstacle: &Obstacle,
    grad: &mut [f64],
    hess: Option<&mut [[f64; MAX_LINKS]; MAX_LINKS]>,
) -> f64 {
    let e = arm.link(link).ellipse;
    let u = f.u[link];
    let v = [-u[1], u[0]];
    let c = [f.joint[link][0] + u[0] * e.center, f.joint[link][1] + u[1] * e.center];
    let d = [obstacle.at.x - c[0], obstacle.at.y - c[1]];
    let al = d[0] * u[0] + d[1] * u[1];
    let be = d[0] * v[0] + d[1] * v[1];
    let a = e.a + obstacle.radius;
    let b = e.b + obstacle.radius;
    let (ia, ib) = (1.0 / (a * a), 1.0 / (b * b));
    let m = link + 1;
    let mut ru = [0.0; MAX_LINKS];
    let mut rv = [0.0; MAX_LINKS];
    let mut da = [0.0; MAX_LINKS];
    let mut db = [0.0; MAX_LINKS];
    for k in 0..m {
        let r = [c[0] - f.joint[k][0], c[1] - f.joint[k][1]];
        ru[k] = r[0] * u[0] + r[1] * u[1];
        rv[k] = r[0] * v[0] + r[1] * v[1];
        da[k] = rv[k] + be;
        db[k] = -ru[k] - al;
        grad[k] = 2.0 * (al * da[k] * ia + be * db[k] * ib);
    }
    if let Some(h) = hess {
        for k in 0..m {
            for j in 0..=k {
                // min(k, j) = j.
                let daa = -ru[j] - al;
                let dbb = -rv[j] - be;
                let x = 2.0 * ia * (da[k] * da[j] + al * daa) + 2.0 * ib * (db[k] * db[j] + be * dbb);
                h[k][j] = x;
                h[j][k] = x;
            }
        }
    }
    al * al * ia + be * be * ib - 1.0
}

impl Arm {
    fn frames_of(&self, q: &Joints) -> Frames<f64> {
        frames(self, &q.as_slice()[..self.n()])
    }
    /// Normalised clearance h of link `link` (0-based) from `obstacle`.
    pub fn link_clearance(&self, q: &Joints, link: usize, obstacle: &Obstacle) -> f64 {
        link_clearance_generic(self, &self.frames_of(q), link, obstacle)
    }
    /// h and its exact gradient ∂h/∂q (zero past `link`: later joints do not move it).
    pub fn link_clearance_gradient(&self, q: &Joints, link: usize, obstacle: &Obstacle) -> (f64, Joints) {
        let f = self.frames_of(q);
        let mut grad = Joints::zeros();
        let h = link_clearance_derivatives(self, &f, link, obstacle, grad.as_mut_slice(), None);
        (h, grad)
    }
    /// h, its gradient and its Hessian ∂²h/∂q² (zero past `link`).
    pub fn link_clearance_hessian(
        &self,
        q: &Joints,
        link: usize,
        obstacle: &Obstacle,
    ) -> (f64, Joints, crate::JointMatrix) {
        let f = self.frames_of(q);
        let mut grad = Joints::zeros();
        let mut h = [[0.0; MAX_LINKS]; MAX_LINKS];
        let v = link_clearance_derivatives(self, &f, link, obstacle, grad.as_mut_slice(), Some(&mut h));
        (v, grad, crate::JointMatrix::from_fn(|i, j| h[i][j]))
    }
    /// The smallest clearance over all links and obstacles.
    pub fn clearance(&self, q: &Joints, obstacles: &[Obstacle]) -> Clearance {
        let f = self.frames_of(q);
        let mut best = Clearance::CLEAR;
        for (j, o) in obstacles.iter().enumerate() {
            for link in 0..self.n() {
                let h = link_clearance_generic(self, &f, link, o);
                if h < best.value {
                    best = Clearance { value: h, link, obstacle: j };
                }
            }
        }
        best
    }
    /// The annulus (r_min, r_max) of distances from the base that link
    /// `link`'s ellipse centre can reach with unlimited joints.
    pub fn ellipse_center_annulus(&self, link: usize) -> (f64, f64) {
        let segs: [f64; MAX_LINKS] = core::array::from_fn(|i| {
            if i < link {
                self.link(i).length
            } else if i == link {
                self.link(link).ellipse.center
            } else {
                0.0
            }
        });
        annulus(segs[..=link].iter().copied())
    }
    /// Whether link `link`'s ellipse could ever touch an obstacle whose centre
    /// stays on the segment p0 → p1 (a static obstacle: p0 = p1). `false`
    /// means the link is *passive*: its constraint can be dropped. The test is
    /// conservative (joint limits ignored): it never calls a reachable link passive.
    pub fn link_can_reach_segment(&self, link: usize, p0: Point, p1: Point, radius: f64) -> bool {
        let e = self.link(link).ellipse;
        let (r_min, r_max) = self.ellipse_center_annulus(link);
        let slack = e.a.max(e.b) + radius;
        let (d_min, d_max) = segment_distance_range(p0, p1);
        // The obstacle's distance range must overlap the reachable band.
        d_min <= r_max + slack && d_max >= r_min - slack
    }
    /// [`Arm::link_can_reach_segment`] for a static obstacle.
    pub fn link_can_reach(&self, link: usize, obstacle: &Obstacle) -> bool {
        self.link_can_reach_segment(link, obstacle.at, obstacle.at, obstacle.radius)
    }
}

/// Smallest and largest distance from the origin of the points of segment p0 → p1.
fn segment_distance_range(p0: Point, p1: Point) -> (f64, f64) {
    let d = p1 - p0;
    let len2 = d.norm_squared();
    let t = if len2 > 0.0 { (-p0.dot(&d) / len2).clamp(0.0, 1.0) } else { 0.0 };
    let closest = (p0 + d * t).norm();
    (closest, p0.norm().max(p1.norm()))
}
