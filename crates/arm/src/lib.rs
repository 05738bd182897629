//! # horizon-arm — the one arm model
//!
//! A planar serial chain of `n` revolute links (1 ≤ n ≤ [`MAX_LINKS`]) built
//! from physical link parameters. Planner, controller and plant all use this
//! crate, so there is exactly one definition of the kinematics, the dynamics
//! and the clearance between a link and an obstacle.
//!
//! * [`Arm`]: link parameters, limits, gravity ([`model`]).
//! * Kinematics: joint points, tip, link angles, ellipse centres, the tip
//!   Jacobian and its time derivative ([`kinematics`]).
//! * Dynamics by recursive Newton-Euler, generic over the scalar so that
//!   forward-mode automatic differentiation (num-dual) gives exact
//!   derivatives: M(q), C(q,q̇)q̇, g(q), inverse and forward dynamics,
//!   energies and the first derivatives of forward dynamics ([`dynamics`]).
//! * Clearance: one ellipse per link against point or round obstacles, its
//!   gradient, and the passive-link test ([`clearance`]).
//! * The same dynamics in absolute link angles with analytic first and
//!   second derivatives, for the optimiser ([`planar`]).
//! * A plant integrator: RK4 with substeps ([`integrate`]).
//!
//! Vectors of joint quantities are [`Joints`] (a stack vector of length
//! `MAX_LINKS`; entries past `n` are zero). Nothing in this crate allocates
//! on the heap after an [`Arm`] is built.

#![warn(missing_docs)]

pub mod clearance;
pub mod dynamics;
mod feasible;
pub mod hermite;
pub mod integrate;
pub mod kinematics;
mod linalg;
pub mod model;
pub mod planar;

pub use clearance::{Clearance, Obstacle};
pub use dynamics::ForwardDynamicsDerivatives;
pub use integrate::{ArmState, Integrator};
pub use model::{Arm, ArmError, Ellipse, Limits, Link};
pub use planar::PlanarDynamics;

/// Compile-time maximum number of links.
pub const MAX_LINKS: usize = 8;

/// A vector of joint quantities (q, q̇, τ, …); entries past `n` are zero.
pub type Joints = nalgebra::SVector<f64, MAX_LINKS>;
/// An n×n joint-space matrix stored in a `MAX_LINKS`² block.
pub type JointMatrix = nalgebra::SMatrix<f64, MAX_LINKS, MAX_LINKS>;
/// A 2×n workspace Jacobian stored in a 2×`MAX_LINKS` block.
pub type Jacobian = nalgebra::SMatrix<f64, 2, MAX_LINKS>;
/// A point or vector in the base frame.
pub type Point = nalgebra::Vector2<f64>;

pub use num_dual;
