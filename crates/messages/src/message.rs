//! The [`Message`] trait: what makes a type a horizon message, and which
//! service each message type travels on.

use core::fmt::Debug;

use iceoryx2::prelude::*;

use crate::{services, Goal, GoalStatus, Header, Horizon, JointState, ObstacleSet, Qos, TorqueCommand};

/// A message type that travels on a horizon service.
pub trait Message: Debug + ZeroCopySend + Copy + 'static {
    /// The relative service name it travels on.
    const SERVICE: &'static str;
    /// The quality of service its service is created with and its own
    /// services' subscribers use ([`Qos::LATEST_VALUE`] unless said).
    const QOS: Qos = Qos::LATEST_VALUE;
    /// The message's header (sequence number and stamps).
    fn header(&self) -> &Header;
}
impl Message for JointState {
    const SERVICE: &'static str = services::ARM_STATE;
    const QOS: Qos = Qos::CONTROL_PATH;
    fn header(&self) -> &Header {
        &self.header
    }
}
impl Message for TorqueCommand {
    const SERVICE: &'static str = services::ARM_TORQUE;
    const QOS: Qos = Qos::CONTROL_PATH;
    fn header(&self) -> &Header {
        &self.header
    }
}
impl Message for ObstacleSet {
    const SERVICE: &'static str = services::WORLD_OBSTACLES;
    fn header(&self) -> &Header {
        &self.header
    }
}
impl Message for Horizon {
    const SERVICE: &'static str = services::PLAN_HORIZON;
    fn header(&self) -> &Header {
        &self.header
    }
}
impl Message for Goal {
    const SERVICE: &'static str = services::PLAN_GOAL;
    const QOS: Qos = Qos::GOAL;
    fn header(&self) -> &Header {
        &self.header
    }
}
impl Message for GoalStatus {
    const SERVICE: &'static str = services::PLAN_GOAL_STATUS;
    const QOS: Qos = Qos::GOAL_STATUS;
    fn header(&self) -> &Header {
        &self.header
    }
}
