//! Clearance constraints at the nodes and between them.
//!
//! A row h_L(q(t), o_j(t)) >= 0 is imposed at every node and at check points
//! inside every interval, with q(t) the method's own interpolant (so each row
//! is a fixed linear combination of variable blocks, see
//! [`crate::Transcription::q_combo`]): trapezoidal a quadratic q,
//! Hermite-Simpson the cubic Hermite, LGL the global polynomial, DMOC
//! linear. By default the first solve is nodes-only (a homotopy step, see
//! [`ClearanceOptions::nodes_first`]), then the check points are placed from
//! its solution and refined.
//!
//! The files: `options` (the settings), `plan` (which check points: the
//! [`CheckPlan`] and the adaptive counts), `rows` (the clearance rows of a
//! transcription) and `dense` (the dense check of a solution).
//!
//! **How many check points** ([`ClearanceMode::Adaptive`], the default). For
//! interval k and link L, the distance any point of L's ellipse can move is
//! bounded by the sweep
//!
//! ```text
//!   S_{k,L} = Σ_{i<=L} R_{i,L} · TV_k(q_i) + TV_k(o_j)
//! ```
//!
//! where TV_k is the total variation over the interval (of the interpolant of
//! the current trajectory estimate, sampled finely) and R_{i,L} bounds the
//! distance from joint i to any point of the ellipse. Check points are placed
//! so that between two of them the ellipse moves at most `sweep_fraction · b_L`
//! (b_L the inflated semi-minor axis): m = ⌈S / (κ b_L)⌉ − 1 extra points,
//! clamped to [`min_points`, `max_points`]. Between two clear checks the
//! penetration is then bounded by ~κ/2·b_L; the **refinement loop** of
//! [`crate::solve`] removes what is left: after each solve it recomputes the
//! counts from the solution, samples the interpolant densely, adds check
//! points around every local minimum below −`tolerance` (the minimum and a
//! cluster sized from its depth), and re-solves warm from the previous
//! round (its central point, see [`crate::solve`]), until the dense check
//! is clean or the round limit is reached; a round
//! whose new rows all hold at the current solution needs no re-solve. In
//! adaptive mode the rows at check points between nodes require
//! h ≥ [`ClearanceOptions::check_margin`] (1e-5) rather than h ≥ 0: the dips
//! left between touching checks after a cluster are a few 1e-6 (S1, S2),
//! which the margin absorbs instead of a further round (the objective
//! moves by about Σλ·margin). Node rows keep h ≥ 0; `Fixed` and `NodesOnly` use no margin.
//!
//! **Passive links** (the thesis's inactive ellipses): a link gets no row in
//! an interval if it cannot reach the obstacle anywhere in the interval's time
//! window — the obstacle's path over the window is a polyline, and each of its
//! segments is tested with [`horizon_arm::Arm::link_can_reach_segment`]
//! (conservative: joint limits ignored). Rows whose variables are all fixed
//! (the start node) are dropped; the start is checked up front instead.
//! [`crate::TranscribeOptions::all_links`] keeps the rows of passive links
//! too, so that the structure does not depend on where the obstacles are
//! (for receding-horizon re-solves).
//!
//! [`ClearanceMode::NodesOnly`] reproduces the thesis (rows at nodes only);
//! [`ClearanceMode::Fixed`] puts a fixed number of evenly spaced points in
//! every interval (the CasADi comparison runs used 3).

mod dense;
mod options;
mod plan;
mod rows;

pub(crate) use dense::dense_violations;
pub use dense::min_clearance;
pub use options::{ClearanceMode, ClearanceOptions};
pub(crate) use plan::adaptive_counts;
pub use plan::CheckPlan;
pub(crate) use rows::add_rows;
