//! # horizon-world — the obstacle script of an experiment
//!
//! An [`ObstacleScript`] says where every obstacle is at every run time t
//! (seconds since the run's epoch). It is a pure function of t, so the
//! obstacle service (which publishes it at 100 Hz) and the plant (which
//! computes the *true* clearance of the executed motion) evaluate the very
//! same obstacles at the very same time without talking to each other.
//!
//! * [`motion`]: how one obstacle moves ([`Motion`]):
//!   - [`Motion::Path`]: the experiment file's obstacles — static,
//!     piecewise-linear waypoints (`horizon_scenario::MovingObstacle::position`),
//!     or a CSV replay (`csv = "FILE"`, rows t, x, y[, radius], read and
//!     checked by `horizon_scenario` at load time and turned into the same
//!     waypoints: linear between rows, the last row held);
//!   - [`Motion::Circle`]: uniform motion on a circle (`circle:` spec);
//!   - [`Motion::Cross`]: back and forth on a segment, forever (`cross:` spec);
//!   - [`Motion::Roam`]: a seeded random roam in a disk, forever, in
//!     constant memory: each knot comes from (seed, knot index) alone by a
//!     counter-based hash (`roam:` spec; what a soak of hours uses);
//!   - [`Motion::Walk`]: a seeded random walk. Its knots are drawn once at
//!     setup from the seed (so every process that is given the same seed
//!     gets the same walk) and interpolated linearly (`walk:` spec);
//! * [`script`]: all obstacles of a run, evaluated for the plant and for the
//!   [`ObstacleSet`](horizon_messages::ObstacleSet) message. Velocities are
//!   published with the positions so that the planner can predict each
//!   obstacle with constant velocity over its horizon;
//! * [`spec`]: the command line's obstacle specs.
//!
//! Experiment files are loaded by `horizon_scenario::experiment`.
#![warn(missing_docs)]

pub mod motion;
pub mod script;
pub mod spec;

pub use motion::{random_walk, Motion, Scripted};
pub use script::ObstacleScript;
pub use spec::SpecError;
