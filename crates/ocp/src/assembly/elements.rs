//! The element types a transcription is made of: running-cost points, the
//! terminal penalty, inverse-dynamics rows and clearance rows (the linear
//! rows are plain coefficient lists in [`super::Rows`], DMOC's discrete
//! Euler-Lagrange rows are [`super::DmocRows`]).

use horizon_arm::Obstacle;

use crate::layout::Combo;

/// A running-cost quadrature point: `w · ℓ(t, q, τ)`.
#[derive(Clone, Debug)]
pub(crate) struct CostPoint {
    /// Problem time of the point.
    pub t: f64,
    /// Quadrature weight.
    pub w: f64,
    /// q at the point (DMOC: the midpoint of two configurations).
    pub q: Combo,
    /// Offset of the τ block charged at the point (none: no effort term).
    pub tau: Option<usize>,
    /// Reference tip position at the point's time (None: no tracking term).
    pub r: Option<[f64; 2]>,
}

/// Terminal penalty: q and q̇ at the end as combinations of blocks.
#[derive(Clone, Debug)]
pub(crate) struct Terminal {
    /// q(T).
    pub q: Combo,
    /// q̇(T) (DMOC: the last interval's velocity).
    pub qd: Combo,
}

/// n rows ID(q, q̇, q̈) − τ = 0 at one point.
#[derive(Clone, Copy, Debug)]
pub(crate) struct IdRows {
    /// First of the n rows.
    pub row: usize,
    /// Offsets of the point's q, q̇, q̈ and τ blocks.
    pub q: usize,
    pub qd: usize,
    pub a: usize,
    pub tau: usize,
}

/// One clearance row h_L(q, o) >= 0 with q a combination of blocks.
#[derive(Clone, Debug)]
pub(crate) struct ClearanceRow {
    /// The row's index.
    pub row: usize,
    /// q at the check's time on the method's interpolant.
    pub q: Combo,
    /// Index of `q` in [`super::Rows::clear_points`] (rows of different
    /// links or obstacles at the same time share the kinematics).
    pub point: usize,
    /// The link whose ellipse is checked.
    pub link: usize,
    /// The obstacle at the check's time (refreshed by `update`).
    pub obstacle: Obstacle,
    /// Index of the obstacle in the problem.
    pub obstacle_index: usize,
    /// Problem time of the check.
    pub t: f64,
    /// Whether it sits at a node (else at a check point between nodes).
    pub at_node: bool,
}
