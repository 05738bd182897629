//! The sparse NLP every transcription produces, on top of the methods and
//! the shared row assembly.
//!
//! [`transcribe`] asks the method ([`crate::methods`]) for its layout and
//! rows, adds the clearance rows ([`crate::clearance`]) and finalizes a
//! [`Transcription`]: a list of elements (the crate's `assembly` module) over a
//! [`Layout`] that implements [`NlpProblem`]. At finalization a structure
//! sink records every element's (row, col) pairs in push order and merges
//! duplicates; later the value sinks put the values into the slots. One code
//! path produces structure and values, so they cannot disagree, and
//! evaluation allocates nothing (tested with a counting allocator).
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
//! remain the reference. The DMOC rows use dual-number passes through the
//! discrete Lagrangian (`assembly::DmocRows`). Why exact: the
//! clearance rows are nonconvex (the obstacle pushes the ellipse outwards)
//! and their curvature is what lets the interior-point method slide around
//! an obstacle in few iterations; Gauss-Newton would drop exactly that term
//! (and the ID curvature λᵀ∇²ID), and costs about as much to evaluate here.
//! The tests compare every Jacobian and Hessian entry with central
//! differences.
//!
//! The parts: [`cache`](self) of kinematics shared between evaluations at the
//! same x, the cost terms, the element visitors (Jacobian and Hessian
//! pushes), the [`NlpProblem`] implementation, the trajectory of a solution
//! (interpolation, warm-start shift) and [`Transcription::update`] for
//! receding-horizon re-solves.

mod cache;
mod cost;
mod nlp;
mod trajectory;
mod update;
mod visit;

use horizon_arm::kinematics::{frames, Frames};
use horizon_arm::planar::Trig;
use horizon_arm::{Arm, MAX_LINKS};
use horizon_nlp::NlpProblem;
use horizon_scenario::Method;

use crate::assembly::sink::{merge, FxMap, StructureSink};
use crate::assembly::Rows;
use crate::clearance::{self, CheckPlan};
use crate::error::OcpError;
use crate::kernels::IdKernel;
use crate::layout::Layout;
use crate::methods::{self, Interpolant};
use crate::problem::{Effort, GoalPenalty, Ocp};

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
    let scheme = methods::scheme(method);
    if nodes < scheme.min_nodes() {
        return Err(OcpError::Invalid(format!(
            "{} needs at least {} nodes, got {nodes}",
            method.name(),
            scheme.min_nodes()
        )));
    }
    if !(ocp.duration.is_finite() && ocp.duration > 0.0) {
        return Err(OcpError::Invalid(format!("duration must be a positive number, got {}", ocp.duration)));
    }
    let (layout, mut rows) = scheme.build(ocp, nodes);
    let path = Interpolant { scheme, layout: &layout };
    if plan.fractions.len() != path.num_intervals() {
        return Err(OcpError::Invalid(format!(
            "check plan has {} intervals, the transcription {}",
            plan.fractions.len(),
            path.num_intervals()
        )));
    }
    let active = clearance::add_rows(&mut rows, path, ocp, plan, opts.node_rows, opts.all_links);
    let mut tr = Transcription {
        method,
        layout,
        arm: ocp.arm.clone(),
        w_u: ocp.w_u,
        w_e: ocp.w_e,
        penalty: ocp.penalty,
        effort_gravity: ocp.effort == Effort::BeyondGravity && ocp.arm.gravity() != 0.0,
        rows,
        id_kernel: IdKernel::new(&ocp.arm),
        clear_groups: Vec::new(),
        clear_block: Vec::new(),
        clear_frames: Vec::new(),
        clear_frames_x: Vec::new(),
        id_trig: Vec::new(),
        cost_frames: Vec::new(),
        cost_frames_x: Vec::new(),
        cost_tracking: false,
        active,
        goal_shape: (ocp.goal.q.is_some(), ocp.goal.qd.is_some()),
        all_links: opts.all_links,
        num_obstacles: ocp.obstacles.len(),
        jac_struct: Vec::new(),
        jac_map: Vec::new(),
        hess_struct: Vec::new(),
        hess_map: Vec::new(),
        finalized: false,
    };
    tr.finalize();
    Ok(tr)
}

/// Clearance rows whose points combine the same blocks (the same offsets in
/// the same order): their Hessian terms add into one dense block, pushed
/// once (see `visit_hessian`).
#[derive(Clone, Debug)]
struct ClearGroup {
    /// The blocks, in the rows' combination order.
    offsets: Vec<usize>,
    /// Joints per block: the largest link + 1 of the rows.
    m: usize,
    /// Indices into the clearance rows.
    rows: Vec<usize>,
}

/// One sparse NLP, ready for `horizon_nlp`.
#[derive(Clone, Debug)]
pub struct Transcription {
    /// The method that built it.
    pub method: Method,
    /// Where every point's blocks sit in the decision vector.
    pub layout: Layout,
    pub(crate) arm: Arm,
    pub(crate) w_u: f64,
    pub(crate) w_e: f64,
    pub(crate) penalty: Option<GoalPenalty>,
    /// The effort term is ½W_u‖τ − g(q)‖² ([`crate::problem::Effort`]; only
    /// for an arm with gravity: without, it is the thesis's ½W_u‖τ‖²).
    pub(crate) effort_gravity: bool,
    /// Bounds and elements, as the method and the clearance rows built them.
    pub(crate) rows: Rows,
    pub(crate) id_kernel: IdKernel,
    // Evaluation caches (see `cache`).
    /// The clearance rows grouped for the Hessian, and the dense block the
    /// largest group needs (scratch of `visit_hessian`). Built in
    /// `finalize`.
    clear_groups: Vec<ClearGroup>,
    clear_block: Vec<f64>,
    /// Frames of every clearance configuration ([`Rows::clear_points`]) at
    /// the last evaluated x (refreshed on entry to every evaluation that
    /// reads them; allocated in `finalize`).
    clear_frames: Vec<Frames<f64>>,
    /// solver asks for the constraints, Jacobian and Hessian at the same x in
    /// turn.
    clear_frames_x: Vec<f64>,
    /// The link angles' sin/cos of every inverse-dynamics row's q at
    /// `clear_frames_x` (the ID value, Jacobian and Hessian each computed
    /// them). Allocated in `finalize`.
    id_trig: Vec<Trig>,
    /// Frames of every running-cost point's q at the x of `cost_frames_x`
    /// (bitwise; empty: none yet), for the tracking term: the solver asks for
    /// f at a trial point and then ∇f and the Hessian at the same point once
    /// it is accepted, and each recomputed the frames (`sin_cos` per link and
    /// point). Allocated in `finalize`.
    cost_frames: Vec<Frames<f64>>,
    cost_frames_x: Vec<f64>,
    /// Whether any cost point has a tracking term (else the cache is idle).
    cost_tracking: bool,
    // What the structure was built for (checked by `update`).
    /// (link, obstacle, interval) triples that have clearance rows between nodes
    /// or at the interval's nodes (for structure checks in `update`).
    pub(crate) active: Vec<(usize, usize, usize)>,
    /// Whether the goal parts were given at build time (q, q̇).
    pub(crate) goal_shape: (bool, bool),
    /// Clearance rows for every link (passive ones included): see
    /// [`crate::TranscribeOptions::all_links`].
    pub(crate) all_links: bool,
    /// Number of obstacles at build time.
    pub(crate) num_obstacles: usize,
    // Structures.
    jac_struct: Vec<(usize, usize)>,
    /// Slot of every pushed entry and whether it is the slot's first
    /// ([`crate::assembly::sink::StoreSink`]).
    jac_map: Vec<usize>,
    hess_struct: Vec<(usize, usize)>,
    hess_map: Vec<usize>,
    finalized: bool,
}

impl Transcription {
    /// Number of links.
    #[inline]
    pub fn n(&self) -> usize {
        self.layout.n
    }

    /// Builds the merged Jacobian and Hessian structures (call once, after
    /// all elements are added).
    fn finalize(&mut self) {
        let x = vec![0.5; self.layout.num_vars];
        self.id_trig = vec![self.id_kernel.trig(&[0.0; MAX_LINKS]); self.rows.id.len()];
        self.clear_frames = vec![frames(&self.arm, &[0.0; MAX_LINKS][..self.n()]); self.rows.clear_points.len()];
        self.clear_frames_x.clear();
        self.refresh_frames(&x);
        self.cost_frames = vec![frames(&self.arm, &[0.0; MAX_LINKS][..self.n()]); self.rows.cost.len()];
        self.cost_frames_x.clear();
        self.cost_tracking = self.rows.cost.iter().any(|p| p.r.is_some());
        // Reserve the key's room even without tracking (`update` may add it).
        self.cost_frames_x.reserve(x.len());
        self.refresh_cost_frames(&x);
        let mut index: FxMap<Vec<usize>, usize> = FxMap::default();
        self.clear_groups.clear();
        for (i, c) in self.rows.clearance.iter().enumerate() {
            let offsets: Vec<usize> = c.q.terms.iter().map(|t| t.0).collect();
            let g = *index.entry(offsets.clone()).or_insert_with(|| {
                self.clear_groups.push(ClearGroup { offsets, m: 0, rows: Vec::new() });
                self.clear_groups.len() - 1
            });
            let group = &mut self.clear_groups[g];
            group.m = group.m.max(c.link + 1);
            group.rows.push(i);
        }
        let block = self.clear_groups.iter().map(|g| (g.offsets.len() * g.m).pow(2)).max().unwrap_or(0);
        self.clear_block = vec![0.0; block];
        let lambda = vec![1.0; self.rows.g_lo.len()];
        let mut raw = Vec::new();
        self.visit_jacobian(&x, &mut StructureSink { entries: &mut raw, lower: false });
        let (s, m) = merge(&raw);
        self.jac_struct = s;
        self.jac_map = m;
        let mut raw = Vec::new();
        let mut block = std::mem::take(&mut self.clear_block);
        self.visit_hessian(&x, 1.0, &lambda, &mut block, &mut StructureSink { entries: &mut raw, lower: true });
        self.clear_block = block;
        let (s, m) = merge(&raw);
        self.hess_struct = s;
        self.hess_map = m;
        self.finalized = true;
    }

    /// Nonzeros of the Jacobian.
    pub fn jacobian_nnz(&self) -> usize {
        self.jac_struct.len()
    }
    /// Nonzeros of the lower triangle of the Hessian.
    pub fn hessian_nnz(&self) -> usize {
        self.hess_struct.len()
    }
    /// Variable bounds.
    pub fn variable_bounds(&self) -> (&[f64], &[f64]) {
        (&self.rows.x_lo, &self.rows.x_hi)
    }
    /// Constraint bounds.
    pub fn constraint_bounds(&self) -> (&[f64], &[f64]) {
        (&self.rows.g_lo, &self.rows.g_hi)
    }
    /// Number of clearance rows (nodes and between nodes).
    pub fn clearance_rows(&self) -> usize {
        self.rows.clearance.len()
    }
    /// Whether every link has clearance rows (see [`crate::TranscribeOptions::all_links`]).
    pub fn all_links(&self) -> bool {
        self.all_links
    }

    /// Largest violation of the equality rows (the dynamics defects) at x.
    pub fn max_defect(&mut self, x: &[f64]) -> f64 {
        let mut g = vec![0.0; self.rows.g_lo.len()];
        self.constraints(x, &mut g);
        let mut worst: f64 = 0.0;
        for i in 0..g.len() {
            if self.rows.g_lo[i] == self.rows.g_hi[i] {
                worst = worst.max((g[i] - self.rows.g_lo[i]).abs());
            }
        }
        worst
    }

    /// Largest violation of any constraint or variable bound at x.
    pub fn max_violation(&mut self, x: &[f64]) -> f64 {
        let mut g = vec![0.0; self.rows.g_lo.len()];
        self.constraints(x, &mut g);
        let mut worst: f64 = 0.0;
        for i in 0..g.len() {
            worst = worst.max(self.rows.g_lo[i] - g[i]).max(g[i] - self.rows.g_hi[i]);
        }
        for i in 0..x.len() {
            worst = worst.max(self.rows.x_lo[i] - x[i]).max(x[i] - self.rows.x_hi[i]);
        }
        worst
    }
}
