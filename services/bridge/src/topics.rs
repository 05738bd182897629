//! Which topic crosses which way. The set is fixed by the split the bridge
//! serves (issue 18): the controller, the plant and the obstacle source on
//! the robot's host, the planner on the other. Goals are sent from the
//! robot's host (where `horizon run` / `horizon goal` run) and their status
//! comes back. Each topic crosses one way only, so no bridge ever takes back
//! what it published itself.

use clap::ValueEnum;
use horizon_messages::services;
use serde::{Deserialize, Serialize};

/// The host a bridge serves.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    /// The robot's host: plant, controller, obstacle source. Sends state,
    /// obstacles and goals; receives horizons and goal statuses.
    Robot,
    /// The planner's host. Sends horizons and goal statuses; receives
    /// state, obstacles and goals.
    Planner,
}

impl Side {
    /// `robot` or `planner`.
    pub fn name(self) -> &'static str {
        match self {
            Side::Robot => "robot",
            Side::Planner => "planner",
        }
    }
    /// The topics this side takes from its domain and sends over zenoh.
    pub fn sends(self) -> &'static [&'static str] {
        match self {
            Side::Robot => &ROBOT_TO_PLANNER,
            Side::Planner => &PLANNER_TO_ROBOT,
        }
    }
    /// The topics this side receives over zenoh and publishes into its domain.
    pub fn receives(self) -> &'static [&'static str] {
        match self {
            Side::Robot => &PLANNER_TO_ROBOT,
            Side::Planner => &ROBOT_TO_PLANNER,
        }
    }
}

/// What the robot's host sends to the planner's.
pub const ROBOT_TO_PLANNER: [&str; 3] = [services::ARM_STATE, services::WORLD_OBSTACLES, services::PLAN_GOAL];
/// What the planner's host sends back.
pub const PLANNER_TO_ROBOT: [&str; 2] = [services::PLAN_HORIZON, services::PLAN_GOAL_STATUS];

/// Which way a topic goes through a bridge.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    /// Taken from the domain, sent over zenoh.
    Out,
    /// Received over zenoh, published into the domain.
    In,
}
