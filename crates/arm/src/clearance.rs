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
use crate::{Arm, Joints, Point, MAX_LINKS};
use crate::model::annulus;

/// A point obstacle with an optional radius.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Obstacle {
    /// Position in the base frame (m).
    pub at: Point,
    /// Radius (m); 0 for a point.
    pub radius: f64,
}

impl Obstacle {
    pub fn point(x: f64, y: f64) -> Self {
        Obstacle { at: Point::new(x, y), radius: 0.0 }
    }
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
        let e = self.link(link).ellipse;
        let u = f.u[link];
        let v = [-u[1], u[0]];
        let c = [f.joint[link][0] + u[0] * e.center, f.joint[link][1] + u[1] * e.center];
        let d = [obstacle.at.x - c[0], obstacle.at.y - c[1]];
        let along = d[0] * u[0] + d[1] * u[1];
        let across = d[0] * v[0] + d[1] * v[1];
        let a2 = (e.a + obstacle.radius).powi(2);
        let b2 = (e.b + obstacle.radius).powi(2);
        let h = along * along / a2 + across * across / b2 - 1.0;
        let mut grad = Joints::zeros();
        for k in 0..=link {
            // Joint k turns the centre about joint point k: ∂c/∂q_k = ⊥(c − p_k);
            // and turns the axes: ∂u/∂q_k = v, ∂v/∂q_k = −u.
            let r = [c[0] - f.joint[k][0], c[1] - f.joint[k][1]];
            let dd = [r[1], -r[0]]; // −⊥(r)
            let d_along = dd[0] * u[0] + dd[1] * u[1] + across;
            let d_across = dd[0] * v[0] + dd[1] * v[1] - along;
            grad[k] = 2.0 * along * d_along / a2 + 2.0 * across * d_across / b2;
        }
        (h, grad)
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
