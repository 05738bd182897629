//! [`ObstacleSet`]: where the obstacles are at one run time, published by the
//! obstacle source for the planner.

use iceoryx2::prelude::*;

use crate::{Header, MAX_OBSTACLES};

/// One obstacle: position, velocity (for constant-velocity prediction), radius.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("horizon::ObstacleState")]
pub struct ObstacleState {
    /// Centre, x (m, in the arm's base frame).
    pub x: f64,
    /// Centre, y (m).
    pub y: f64,
    /// Velocity, x (m/s), for predicting the obstacle over a horizon.
    pub vx: f64,
    /// Velocity, y (m/s).
    pub vy: f64,
    /// Radius (m; 0 for a point obstacle).
    pub radius: f64,
}

/// The obstacles as they are at run time `t`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("horizon::ObstacleSet")]
pub struct ObstacleSet {
    /// Sequence number and stamps; an obstacle set is a source message.
    pub header: Header,
    /// Number of obstacles in use.
    pub count: u32,
    /// Explicit padding (always 0), so the layout has no implicit hole.
    pub _pad: u32,
    /// Run time (s since the run's epoch).
    pub t: f64,
    /// The obstacles; entries past `count` are unused.
    pub obstacles: [ObstacleState; MAX_OBSTACLES],
}

impl ObstacleSet {
    /// The obstacles in use.
    pub fn active(&self) -> &[ObstacleState] {
        &self.obstacles[..(self.count as usize).min(MAX_OBSTACLES)]
    }
}
