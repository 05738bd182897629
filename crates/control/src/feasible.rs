//! The torque within the arm's limits whose acceleration is nearest to a
//! wanted one, in the kinetic-energy metric (`horizon_arm::Arm::feasible_torque`):
//! what both the tracking laws and the brake apply when their torque is
//! beyond the limits.

use horizon_arm::{JointMatrix, Joints};

use crate::Controller;

impl Controller {
    /// `Arm::feasible_torque` of the controller's arm.
    pub(crate) fn feasible_torque(&self, m: &JointMatrix, b: &Joints, qdd: &Joints) -> (Joints, bool) {
        self.arm.feasible_torque(m, b, qdd)
    }
}
