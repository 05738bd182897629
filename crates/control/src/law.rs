//! The tracking laws: computed-torque PD in joint space or in the workspace,
//! and the planner's time-varying feedback gains.
//!
//! Joint space ([`Law::Joint`]):
//!
//! τ = M(q)(q̈_ref + Kp(q_ref − q) + Kd(q̇_ref − q̇)) + C(q,q̇)q̇ + g(q).
//!
//! Workspace ([`Law::Workspace`]), the thesis's eq. 5.3
//! (§5.3.4) written correctly: with x = p_tip(q), ẋ = J q̇ and x_d, ẋ_d, ẍ_d
//! the tip motion of the plan,
//!
//! a = ẍ_d + Kd_x(ẋ_d − ẋ) + Kp_x(x_d − x),
//! q̈* = J⁺(a − J̇q̇) + (I − J⁺J)(Kp(q_ref − q) + Kd(q̇_ref − q̇)),
//! τ = M(q) q̈* + C(q,q̇)q̇ + g(q),
//!
//! where J⁺ = Jᵀ(JJᵀ + λ²I)⁻¹ is a damped pseudo-inverse (the thesis's J⁻¹
//! exists only for n = 2 away from singularities; its printed eq. 5.3 also
//! mixes up the order of J⁻ᵀ M J⁻¹ and drops the J̇q̇ term, which are fixed
//! here). The joint-space term in the null space keeps redundant arms
//! (n > 2) on the plan.
//!
//! Planned gains ([`Law::PlannedGains`], for a
//! horizon that carries them, `HAS_GAINS` and `HAS_TORQUE`):
//!
//! τ = τ_plan(t) + K(t)·[q_ref − q; q̇_ref − q̇],
//!
//! with K interpolated linearly between the nodes' K_k (n × 2n) like τ; a
//! horizon without gains is tracked by the joint-space law instead.

use horizon_arm::{JointMatrix, Joints, Point};
use horizon_messages::MAX_JOINTS;

use crate::{Controller, Law, RefPoint};

impl Controller {
    pub(crate) fn reference_acceleration(&self, r: &RefPoint) -> Joints {
        if self.cfg.plan_acceleration && self.active.flags & horizon_messages::horizon_flags::HAS_TORQUE != 0 {
            let a = self.arm.forward_dynamics(&r.q, &r.qd, &r.tau);
            if a.iter().all(|x| x.is_finite()) {
                return a;
            }
        }
        r.qdd
    }

    /// Whether the active plan is tracked with its own gains.
    pub(crate) fn uses_gains(&self) -> bool {
        use horizon_messages::horizon_flags::{HAS_GAINS, HAS_TORQUE};
        self.cfg.law == Law::PlannedGains && self.active.flags & HAS_GAINS != 0 && self.active.flags & HAS_TORQUE != 0
    }

    /// τ = τ_plan(s) + K(s)·[q_ref − q; q̇_ref − q̇], K linear between nodes.
    pub(crate) fn track_gains(&self, r: &RefPoint, q: &Joints, qd: &Joints) -> Joints {
        let n = self.arm.n();
        let h = &*self.active;
        let (k, x) = (r.seg, r.frac);
        let k1 = (k + 1).min((h.nodes as usize).saturating_sub(1));
        let mut tau = r.tau;
        for row in 0..n {
            let mut acc = 0.0;
            for c in 0..2 * n {
                let g = h.gain(k, n, row, c) * (1.0 - x) + h.gain(k1, n, row, c) * x;
                let e = if c < n { r.q[c] - q[c] } else { r.qd[c - n] - qd[c - n] };
                acc += g * e;
            }
            tau[row] += acc;
        }
        tau
    }

    /// The computed-torque law's torque, and whether it was beyond the limits.
    pub(crate) fn track(&self, r: &RefPoint, q: &Joints, qd: &Joints) -> (Joints, bool) {
        let n = self.arm.n();
        let mut e = Joints::zeros();
        for i in 0..n {
            e[i] = self.cfg.kp * (r.q[i] - q[i]) + self.cfg.kd * (r.qd[i] - qd[i]);
        }
        let qdd_ref = self.reference_acceleration(r);
        let m = self.arm.mass_matrix(q);
        let b = self.arm.bias(q, qd);
        let qdd_cmd = match self.cfg.law {
            // PlannedGains reaches here only for a horizon without gains.
            Law::Joint | Law::PlannedGains => qdd_ref + e,
            Law::Workspace => {
                let j = self.arm.tip_jacobian(q);
                let jd = self.arm.tip_jacobian_dot(q, qd);
                let jr = self.arm.tip_jacobian(&r.q);
                let jrd = self.arm.tip_jacobian_dot(&r.q, &r.qd);
                let x = self.arm.tip(q);
                let xd: Point = j * qd;
                let x_ref = self.arm.tip(&r.q);
                let xd_ref: Point = jr * r.qd;
                let xdd_ref: Point = jr * qdd_ref + jrd * r.qd;
                let a = xdd_ref + (xd_ref - xd) * self.cfg.kd_x + (x_ref - x) * self.cfg.kp_x;
                // J⁺ = Jᵀ (J Jᵀ + λ² I)⁻¹ with a closed-form 2×2 inverse.
                let jjt = j * j.transpose();
                let l2 = self.cfg.damping * self.cfg.damping;
                let (a11, a12, a22) = (jjt[(0, 0)] + l2, jjt[(0, 1)], jjt[(1, 1)] + l2);
                let det = a11 * a22 - a12 * a12;
                let inv = nalgebra_2x2(a22 / det, -a12 / det, a11 / det);
                let jpinv = j.transpose() * inv; // MAX×2
                let task = jpinv * (a - jd * qd);
                let mut null = JointMatrix::identity() - jpinv * j;
                for i in n..MAX_JOINTS {
                    null[(i, i)] = 0.0;
                }
                task + null * e
            }
        };
        // Beyond the limits, the nearest feasible acceleration in the
        // kinetic-energy metric, not a joint-by-joint clip: the clip drops
        // the coupling torques the unsaturated joints rely on, and a long
        // arm under gravity whipped its light outer links past 100 rad/s
        // (a 6-link random case of crates/sim's suite).
        self.feasible_torque(&m, &b, &qdd_cmd)
    }
}

fn nalgebra_2x2(a11: f64, a12: f64, a22: f64) -> nalgebra::Matrix2<f64> {
    nalgebra::Matrix2::new(a11, a12, a12, a22)
}
