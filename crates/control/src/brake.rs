//! Braking and holding, when there is no valid plan: τ = C q̇ + g − M·k_b·q̇,
//! i.e. q̈ = −k_b q̇, within the torque limits (beyond them the nearest
//! feasible acceleration, [`feasible`](crate::feasible)), until every
//! |q̇| < `rest_speed`; then a PD law on top of gravity compensation holds
//! the position the arm came to rest at.

use horizon_arm::Joints;
use horizon_messages::mode;

use crate::Controller;

impl Controller {
    pub(crate) fn brake_or_hold(&mut self, q: &Joints, qd: &Joints) -> (Joints, u32) {
        let n = self.arm.n();
        let m = self.arm.mass_matrix(q);
        let b = self.arm.bias(q, qd);
        if self.hold.is_none() && (0..n).all(|i| qd[i].abs() < self.cfg.rest_speed) {
            self.hold = Some(*q);
        }
        match self.hold {
            Some(q_hold) => {
                self.counters.holding_ticks += 1;
                let mut a = Joints::zeros();
                for i in 0..n {
                    a[i] = self.cfg.hold_kp * (q_hold[i] - q[i]) - self.cfg.hold_kd * qd[i];
                }
                (m * a + b, mode::HOLDING)
            }
            None => {
                self.counters.braking_ticks += 1;
                let (tau, limited) = self.feasible_torque(&m, &b, &(qd * -self.cfg.brake_rate));
                (tau, if limited { mode::BRAKING | mode::SATURATED } else { mode::BRAKING })
            }
        }
    }
}
