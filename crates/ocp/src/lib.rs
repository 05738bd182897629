//! # horizon-ocp — the optimal control problem and its transcriptions
//!
//! [`Ocp`] is the continuous problem of DESIGN §2 (see [`problem`]): cost
//! ½∫ W_u‖τ‖² + W_e‖p_tip(q) − p_ref(t)‖² dt (+ optional joint-space goal and
//! terminal penalties, [`GoalPenalty`]), dynamics M(q)q̈ + C(q,q̇)q̇ + g(q) = τ,
//! clearance h_L(q, o_j(t)) >= 0, bounds on q, q̇, τ from the arm's limits,
//! a fixed start state, the goal parts that are given, fixed final time. It
//! is built from a [`horizon_scenario::Scenario`] or from parts (start state,
//! goal, weights, reference, obstacles as functions of time with a time
//! offset, duration) for receding-horizon use.
//!
//! [`transcribe`] turns it into one sparse [`horizon_nlp::NlpProblem`]
//! ([`Transcription`]); [`solve_scenario`] / [`solve_ocp`] add the
//! straight-line guess ([`guess`]), the interior-point solve, the clearance
//! refinement loop and the [`Report`] ([`report`]).
//!
//! ## Nodes
//!
//! `nodes` is the number of grid points including both ends (PSOPT's and the
//! thesis's convention): N nodes = N − 1 intervals of h = T/(N−1) (LGL: N
//! Legendre-Gauss-Lobatto points).
//!
//! ## Transcriptions
//!
//! * **Trapezoidal** ([`trapezoidal`](crate#transcriptions)): nodes carry
//!   (q, q̇, q̈, τ); rows ID(q_k, q̇_k, q̈_k) = τ_k and the trapezoidal defects
//!   of (q, q̇) with derivative (q̇, q̈); trapezoidal cost quadrature.
//! * **Hermite-Simpson, separated**: nodes *and* interval midpoints carry
//!   (q, q̇, q̈, τ) (the midpoint control is free); Simpson and Hermite rows
//!   per interval; Simpson cost quadrature.
//! * **LGL pseudospectral, global** ([`lgl`]): one polynomial through N LGL
//!   nodes, the differentiation matrix D in the rows D q = (T/2) q̇,
//!   D q̇ = (T/2) q̈, ID at every node, LGL-weighted cost quadrature.
//! * **DMOC** ([`dmoc`]): configurations and one torque per interval; the
//!   midpoint discrete Lagrangian, the forced discrete Euler-Lagrange
//!   equations as separate vector rows (not summed, as the thesis did),
//!   discrete Legendre transforms at both ends for the boundary velocities,
//!   velocity bounds as linear rows, and the *same* cost as the collocation
//!   methods (midpoint rule).
//!
//! **Implicit dynamics.** The collocation methods use acceleration variables
//! q̈ and inverse-dynamics rows ID(q, q̇, q̈) − τ = 0 instead of
//! q̈ = M⁻¹(τ − Cq̇ − g). Because M is invertible the feasible sets — and so
//! the optima — are exactly those of the explicit schemes; but every
//! collocation row becomes *linear*, the only nonlinear dynamics rows are
//! pointwise RNEA evaluations (no M⁻¹ anywhere), and their exact Hessian
//! needs only second derivatives of RNEA. The price is n extra variables
//! and rows per point, which the sparse solver hardly notices.
//!
//! ## Variable layout
//!
//! See [`layout`]: the decision vector is point-major
//! (`[q₀ q̇₀ q̈₀ τ₀ | q₁ …]`, DMOC `[q₀ τ₀ | q₁ τ₁ | … | q_{N−1}]`), so rows
//! touch neighbouring blocks and the KKT matrix stays banded. Start (and
//! given goal) values are imposed as fixed variables (x_lo = x_hi), which
//! the solver removes from the step; DMOC's start/goal *velocities* are rows
//! (Legendre transforms).
//!
//! ## Derivatives and the Hessian choice
//!
//! All first and second derivatives are exact. The two hot row types use
//! closed forms from `horizon-arm`: **ID rows** the absolute-angle form of
//! the same dynamics ([`horizon_arm::PlanarDynamics`]: value, Jacobian and
//! the Hessian of λᵀID in O(n²) per point, no dual numbers), **clearance
//! rows** [`horizon_arm::clearance::link_clearance_derivatives`] (gradient
//! and Hessian from the joint points, with the kinematics of a check point
//! shared by its rows), and so does the **tracking cost**
//! ([`horizon_arm::kinematics::tip_error_derivatives`]). All three are
//! tested against the generic functions on (hyper-)dual numbers, which
//! remain the reference. The DMOC rows use `Dual64` / `HyperDual64` passes
//! through the generic kinetic energy; and for DMOC, whose rows already
//! contain ∇L_d, hyper-hyper-dual numbers (`HyperHyperDual64`) with the first
//! direction set to the multipliers of the rows an interval feeds, giving
//! ∂³L_d[λ, ·, ·] in one pass per pair. Why exact: the clearance rows are
//! nonconvex (the obstacle pushes the ellipse outwards) and their curvature
//! is what lets the interior-point method slide around an obstacle in few
//! iterations; Gauss-Newton would drop exactly that term (and the ID
//! curvature λᵀ∇²ID), and costs about as much to evaluate here. The
//! tests compare every Jacobian and Hessian entry with central differences.
//! Structures are produced once by the same code that writes the values
//! (a recording "sink"), duplicates merged; evaluation allocates nothing
//! (tested with a counting allocator).
//!
//! ## Clearance between nodes
//!
//! See [`clearance`]. Rows h_L(q(t), o(t)) >= 0 at the nodes and at check
//! points inside each interval, evaluated on the method's own interpolant
//! (trapezoidal: quadratic q; Hermite-Simpson: cubic Hermite; LGL: the global
//! polynomial; DMOC: linear), so each row is a linear combination of
//! variable blocks fed to the clearance function. The number of points per
//! interval is adaptive: it bounds how far any point of link L's ellipse can
//! sweep over the interval (joint total variations × lever arms + obstacle
//! travel) and spaces checks at a quarter of the semi-minor axis. By default
//! the first solve is nodes-only (a homotopy step), then the counts are set
//! from its solution and a refinement loop re-solves warm, adding a check
//! point at every local minimum of a dense sampling that is below zero,
//! until the dense check is clean (≤ 4 rounds); check points require a
//! small margin h ≥ 1e-5 so that sub-tolerance dips between them do not
//! cost another round. [`ClearanceMode::NodesOnly`]
//! reproduces the thesis and [`ClearanceMode::Fixed`] uses a fixed count.
//! The report gives the minimum clearance at the nodes, along the densely
//! sampled interpolant and along the trajectory obtained by integrating the
//! planned torques with the plant's RK4 integrator.
//!
//! ## Passive links
//!
//! A link gets no clearance row in an interval (nor at its nodes) if it
//! cannot reach the obstacle anywhere during the interval's time window:
//! the obstacle's path over the window is a polyline, each segment tested
//! with [`horizon_arm::Arm::link_can_reach_segment`] (conservative). For
//! receding-horizon re-solves [`Transcription::update`] refreshes start,
//! goal, weights, time offset, reference and obstacle positions in place,
//! and refuses (so that the caller rebuilds) if a passive link became active
//! — unless the transcription was built with
//! [`TranscribeOptions::all_links`], which keeps the rows of passive links
//! too (never active, same optimum) so that the structure cannot change.
pub mod clearance;
pub mod dmoc;
pub mod guess;
pub(crate) mod hermite_simpson;
pub(crate) mod kernels;
pub mod layout;
pub mod lgl;
pub mod problem;
pub mod report;
pub mod solve;
pub mod transcription;
pub(crate) mod trapezoidal;

pub use clearance::{CheckPlan, ClearanceMode, ClearanceOptions};
pub use horizon_scenario::Method;
pub use layout::{Combo, Layout, PointVars};
pub use problem::{Effort, GoalPenalty, Ocp, TerminalQuadratic};
pub use report::{Replay, Report, Sample};
pub use solve::{plan_ocp, plan_scenario, solve_ocp, solve_scenario, Plan, SolveOptions};
pub use transcription::Transcription;

/// Errors of this crate.
#[derive(Debug, thiserror::Error)]
pub enum OcpError {
    /// The problem cannot be posed (bad duration, start inside an obstacle, …).
    #[error("invalid problem: {0}")]
    Invalid(String),
    /// The solver could not be set up.
    #[error("solver setup failed: {0}")]
    Setup(String),
    /// [`Transcription::update`] cannot keep the structure: rebuild.
    #[error("problem structure changed: {0}")]
    StructureChanged(String),
}

/// Smallest number of nodes a method accepts.
pub fn min_nodes(method: Method) -> usize {
    match method {
        Method::Dmoc | Method::Lgl => 3,
        _ => 2,
    }
}

/// How [`transcribe_with`] lays out the clearance rows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TranscribeOptions {
    /// Clearance rows at the nodes (besides the check points of the plan).
    pub node_rows: bool,
    /// Keep clearance rows for every link, obstacle and interval, passive or
    /// not (the rows of a link that cannot reach an obstacle are never active,
    /// so the optimum is the same). The structure then does not depend on
    /// where the obstacles are, and [`Transcription::update`] never has to
    /// refuse because an obstacle came into reach: for receding-horizon use,
    /// where a rebuild costs a cold start and a new symbolic analysis.
    pub all_links: bool,
}

impl Default for TranscribeOptions {
    fn default() -> Self {
        TranscribeOptions { node_rows: true, all_links: false }
    }
}

/// Transcribes `ocp` with `method` on `nodes` nodes, with clearance rows at
/// the nodes (unless `node_rows` is false) and at the check points of `plan`,
/// for the links that can reach an obstacle (passive links dropped).
pub fn transcribe(
    ocp: &Ocp,
    method: Method,
    nodes: usize,
    plan: &CheckPlan,
    node_rows: bool,
) -> Result<Transcription, OcpError> {
    transcribe_with(ocp, method, nodes, plan, TranscribeOptions { node_rows, ..Default::default() })
}

/// [`transcribe`] with all options.
pub fn transcribe_with(
    ocp: &Ocp,
    method: Method,
    nodes: usize,
    plan: &CheckPlan,
    opts: TranscribeOptions,
) -> Result<Transcription, OcpError> {
    if nodes < min_nodes(method) {
        return Err(OcpError::Invalid(format!(
            "{} needs at least {} nodes, got {nodes}",
            method.name(),
            min_nodes(method)
        )));
    }
    if !(ocp.duration.is_finite() && ocp.duration > 0.0) {
        return Err(OcpError::Invalid(format!("duration must be a positive number, got {}", ocp.duration)));
    }
    let mut tr = match method {
        Method::Trapezoidal => trapezoidal::build(ocp, nodes),
        Method::HermiteSimpson => hermite_simpson::build(ocp, nodes),
        Method::Lgl => lgl::build(ocp, nodes),
        Method::Dmoc => dmoc::build(ocp, nodes),
    };
    if plan.fractions.len() != tr.num_intervals() {
        return Err(OcpError::Invalid(format!(
            "check plan has {} intervals, the transcription {}",
            plan.fractions.len(),
            tr.num_intervals()
        )));
    }
    tr.all_links = opts.all_links;
    tr.effort_gravity = ocp.effort == problem::Effort::BeyondGravity && ocp.arm.gravity() != 0.0;
    clearance::add_rows(&mut tr, ocp, plan, opts.node_rows);
    tr.finalize();
    Ok(tr)
}
