//! The [`Message`] trait: what makes a type a horizon message, and which
//! service each message type travels on.

use core::fmt::Debug;

use iceoryx2::prelude::*;

use crate::{services, Goal, GoalStatus, Header, Horizon, JointState, ObstacleSet, Qos, TorqueCommand};

/// A message type that travels on a horizon service.
pub trait Message: Debug + ZeroCopySend + Copy + 'static {
    /// The relative service name it travels on.
    const SERVICE: &'static str;
    /// The deepest subscriber queue the service admits (iceoryx2's
    /// `subscriber_max_buffer_size`). horizon's own subscribers ask for
    /// [`Qos::buffer`](crate::Qos::buffer) (1: the newest value only); an
    /// observer outside the loop (the Python client, a recorder) asks for
    /// this many, so that it sees every sample although it is scheduled
    /// far less predictably than the 1 kHz publisher. Costs shared memory
    /// per publisher (≈ max subscribers × this × the message size), so the
    /// 157 kB [`Horizon`] admits no queue.
    const OBSERVER_BUFFER: usize;
    /// The preset horizon's own ports on the type's service use
    /// (`horizon_service::Ports`): [`Qos::LATEST_VALUE`] unless said; the
    /// control path's receivers queue [`Qos::CONTROL_PATH`]'s depth.
    const QOS: Qos = Qos::LATEST_VALUE;
    /// The message's header (sequence number and stamps).
    fn header(&self) -> &Header;
}
impl Message for JointState {
    const SERVICE: &'static str = services::ARM_STATE;
    const OBSERVER_BUFFER: usize = 256;
    const QOS: Qos = Qos::CONTROL_PATH;
    fn header(&self) -> &Header {
        &self.header
    }
}
impl Message for TorqueCommand {
    const SERVICE: &'static str = services::ARM_TORQUE;
    const OBSERVER_BUFFER: usize = 256;
    const QOS: Qos = Qos::CONTROL_PATH;
    fn header(&self) -> &Header {
        &self.header
    }
}
impl Message for ObstacleSet {
    const SERVICE: &'static str = services::WORLD_OBSTACLES;
    const OBSERVER_BUFFER: usize = 64;
    fn header(&self) -> &Header {
        &self.header
    }
}
impl Message for Horizon {
    const SERVICE: &'static str = services::PLAN_HORIZON;
    const OBSERVER_BUFFER: usize = 1;
    fn header(&self) -> &Header {
        &self.header
    }
}
impl Message for Goal {
    const SERVICE: &'static str = services::PLAN_GOAL;
    /// [`Qos::GOAL`](crate::Qos::GOAL)'s buffer: the planner's own queue.
    const OBSERVER_BUFFER: usize = 4;
    fn header(&self) -> &Header {
        &self.header
    }
}
impl Message for GoalStatus {
    const SERVICE: &'static str = services::PLAN_GOAL_STATUS;
    /// [`Qos::GOAL_STATUS`](crate::Qos::GOAL_STATUS)'s buffer: every reader's queue.
    const OBSERVER_BUFFER: usize = 16;
    fn header(&self) -> &Header {
        &self.header
    }
}
