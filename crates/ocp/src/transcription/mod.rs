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
//! The parts, one file each: `cache` (kinematics shared between the
//! evaluations at one x), `cost` (the cost terms' values and gradients),
//! `visit` (every element's Jacobian and Hessian pushes), `nlp` (the
//! [`NlpProblem`] implementation), `trajectory` (interpolation, node states,
//! the warm-start shift) and `update` ([`Transcription::update`] for
//! receding-horizon re-solves).

mod cache;
mod cost;
mod nlp;
mod trajectory;
mod update;
mod visit;

use horizon_arm::kinematics::frames;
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
use cache::Cache;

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
        cache: Cache::default(),
        structure: Structure::default(),
        built: BuiltFor {
            active,
            goal_shape: (ocp.goal.q.is_some(), ocp.goal.qd.is_some()),
            all_links: opts.all_links,
            num_obstacles: ocp.obstacles.len(),
        },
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
    /// Kinematics at the last evaluated x.
    cache: Cache,
    /// The merged Jacobian and Hessian structures.
    structure: Structure,
    /// What the structure was built for (checked by `update`).
    built: BuiltFor,
}

/// The merged sparsity structures and what the Hessian visitor needs to
/// push into them. Built in `finalize`.
#[derive(Clone, Debug, Default)]
struct Structure {
    /// Distinct Jacobian entries (row, col), in first-pushed order.
    jac: Vec<(usize, usize)>,
    /// Slot of every pushed entry and whether it is the slot's first
    /// ([`crate::assembly::sink::StoreSink`]).
    jac_map: Vec<usize>,
    /// Distinct entries of the Hessian's lower triangle.
    hess: Vec<(usize, usize)>,
    /// Slot of every pushed Hessian entry.
    hess_map: Vec<usize>,
    /// The clearance rows grouped for the Hessian, and the dense block the
    /// largest group needs (scratch of `visit_hessian`).
    clear_groups: Vec<ClearGroup>,
    clear_block: Vec<f64>,
    /// Whether `finalize` has run.
    finalized: bool,
}

/// The structure-determining parts of the problem at build time.
#[derive(Clone, Debug)]
struct BuiltFor {
    /// (link, obstacle, interval) triples that have clearance rows between nodes
    /// or at the interval's nodes.
    active: Vec<(usize, usize, usize)>,
    /// Whether the goal parts were given (q, q̇).
    goal_shape: (bool, bool),
    /// Clearance rows for every link (passive ones included): see
    /// [`crate::TranscribeOptions::all_links`].
    all_links: bool,
    /// Number of obstacles.
    num_obstacles: usize,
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
        self.cache.id_trig = vec![self.id_kernel.trig(&[0.0; MAX_LINKS]); self.rows.id.len()];
        self.cache.clear_frames = vec![frames(&self.arm, &[0.0; MAX_LINKS][..self.n()]); self.rows.clear_points.len()];
        self.cache.clear_frames_x.clear();
        self.refresh_frames(&x);
        self.cache.cost_frames = vec![frames(&self.arm, &[0.0; MAX_LINKS][..self.n()]); self.rows.cost.len()];
        self.cache.cost_frames_x.clear();
        self.cache.cost_tracking = self.rows.cost.iter().any(|p| p.r.is_some());
        // Reserve the key's room even without tracking (`update` may add it).
        self.cache.cost_frames_x.reserve(x.len());
        self.refresh_cost_frames(&x);
        let mut index: FxMap<Vec<usize>, usize> = FxMap::default();
        self.structure.clear_groups.clear();
        for (i, c) in self.rows.clearance.iter().enumerate() {
            let offsets: Vec<usize> = c.q.terms.iter().map(|t| t.0).collect();
            let g = *index.entry(offsets.clone()).or_insert_with(|| {
                self.structure.clear_groups.push(ClearGroup { offsets, m: 0, rows: Vec::new() });
                self.structure.clear_groups.len() - 1
            });
            let group = &mut self.structure.clear_groups[g];
            group.m = group.m.max(c.link + 1);
            group.rows.push(i);
        }
        let block = self.structure.clear_groups.iter().map(|g| (g.offsets.len() * g.m).pow(2)).max().unwrap_or(0);
        self.structure.clear_block = vec![0.0; block];
        let lambda = vec![1.0; self.rows.g_lo.len()];
        let mut raw = Vec::new();
        self.visit_jacobian(&x, &mut StructureSink { entries: &mut raw, lower: false });
        let (s, m) = merge(&raw);
        self.structure.jac = s;
        self.structure.jac_map = m;
        let mut raw = Vec::new();
        let mut block = std::mem::take(&mut self.structure.clear_block);
        self.visit_hessian(&x, 1.0, &lambda, &mut block, &mut StructureSink { entries: &mut raw, lower: true });
        self.structure.clear_block = block;
        let (s, m) = merge(&raw);
        self.structure.hess = s;
        self.structure.hess_map = m;
        self.structure.finalized = true;
    }

    /// Nonzeros of the Jacobian.
    pub fn jacobian_nnz(&self) -> usize {
        self.structure.jac.len()
    }
    /// Nonzeros of the lower triangle of the Hessian.
    pub fn hessian_nnz(&self) -> usize {
        self.structure.hess.len()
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
        self.built.all_links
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
