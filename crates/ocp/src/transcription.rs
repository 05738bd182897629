//! The sparse NLP every transcription produces.
//!
//! A [`Transcription`] is a list of *elements* — running-cost points, a
//! terminal penalty, linear rows (collocation defects, DMOC velocity
//! bounds), inverse-dynamics rows, clearance rows and DMOC's discrete
//! Euler-Lagrange rows — over a [`Layout`]. Each element writes its Jacobian
//! and Hessian entries through a *sink*, in a fixed order: at setup a
//! structure sink records the (row, col) pairs, merges duplicates and keeps a
//! map from entry to slot; later value sinks add the values into the slots.
//! One code path produces structure and values, so they cannot disagree, and
//! evaluation allocates nothing.

use horizon_arm::{Arm, Joints, Obstacle, MAX_LINKS};
use horizon_nlp::NlpProblem;
use horizon_scenario::Method;

use crate::dmoc::DmocRows;
use crate::kernels::{IdKernel, ZMAX};
use crate::layout::{Combo, Layout};
use crate::problem::GoalPenalty;
use horizon_arm::clearance::{link_clearance_derivatives, link_clearance_generic};
use horizon_arm::kinematics::{frames, frames_into, tip_error_derivatives, Frames};
use horizon_arm::planar::Trig;

/// Receives Jacobian or Hessian entries.
pub(crate) trait Sink {
    fn push(&mut self, r: usize, c: usize, v: f64);
}

/// Records the structure.
struct StructureSink<'a> {
    entries: &'a mut Vec<(usize, usize)>,
    lower: bool,
}
impl Sink for StructureSink<'_> {
    #[inline]
    fn push(&mut self, r: usize, c: usize, _v: f64) {
        if self.lower && r < c {
            self.entries.push((c, r));
        } else {
            self.entries.push((r, c));
        }
    }
}

/// Adds values into their merged slots (`map[k]` is slot << 1 | first, the
/// flag unused here): the value array must be zeroed first.
struct AddSink<'a> {
    map: &'a [usize],
    vals: &'a mut [f64],
    k: usize,
}
impl Sink for AddSink<'_> {
    #[inline]
    fn push(&mut self, _r: usize, _c: usize, v: f64) {
        self.vals[self.map[self.k] >> 1] += v;
        self.k += 1;
    }
}

/// Writes values into their merged slots without a zero-fill: `map[k]` is
/// slot << 1 | first, and the first entry of every slot (in push order)
/// stores `0.0 + v` (bitwise what adding it to a zeroed slot gives, −0
/// included) instead of adding. Every slot has a first entry: the pushes are
/// the structure's (same sequence at every x). Used for the Jacobian, where
/// most slots get a single entry (the zero-fill was a quarter of
/// `jacobian_values`); the Hessian, with many repeated slots, is cheaper
/// with zero-fill and a plain add ([`AddSink`]).
struct StoreSink<'a> {
    map: &'a [usize],
    vals: &'a mut [f64],
    k: usize,
}
impl Sink for StoreSink<'_> {
    #[inline]
    fn push(&mut self, _r: usize, _c: usize, v: f64) {
        let e = self.map[self.k];
        let slot = &mut self.vals[e >> 1];
        // A select, not a branch.
        let base = if e & 1 != 0 { 0.0 } else { *slot };
        *slot = base + v;
        self.k += 1;
    }
}

/// A running-cost quadrature point: `w · ℓ(t, q, τ)`.
#[derive(Clone, Debug)]
pub(crate) struct CostPoint {
    /// Problem time of the point.
    pub t: f64,
    pub w: f64,
    pub q: Combo,
    pub tau: Option<usize>,
    /// Reference tip position at the point's time (None: no tracking term).
    pub r: Option<[f64; 2]>,
}

/// Terminal penalty: q and q̇ at the end as combinations of blocks.
#[derive(Clone, Debug)]
pub(crate) struct Terminal {
    pub q: Combo,
    pub qd: Combo,
}

/// n rows ID(q, q̇, q̈) − τ = 0 at one point.
#[derive(Clone, Copy, Debug)]
pub(crate) struct IdRows {
    pub row: usize,
    pub q: usize,
    pub qd: usize,
    pub a: usize,
    pub tau: usize,
}

/// One clearance row h_L(q, o) >= 0 with q a combination of blocks.
#[derive(Clone, Debug)]
pub(crate) struct ClearanceRow {
    pub row: usize,
    pub q: Combo,
    /// Index of `q` in [`Transcription::clear_points`] (rows of different
    /// links or obstacles at the same time share the kinematics).
    pub point: usize,
    pub link: usize,
    pub obstacle: Obstacle,
    /// Index of the obstacle in the problem.
    pub obstacle_index: usize,
    /// Problem time of the check.
    pub t: f64,
    /// Interval it belongs to and whether it sits at a node.
    #[allow(dead_code)]
    pub interval: usize,
    #[allow(dead_code)]
    pub at_node: bool,
}

/// Clearance rows whose points combine the same blocks (the same offsets in
/// the same order): their Hessian terms add into one dense block, pushed
/// once (see `visit_hessian`).
#[derive(Clone, Debug)]
pub(crate) struct ClearGroup {
    pub offsets: Vec<usize>,
    /// Joints per block: the largest link + 1 of the rows.
    pub m: usize,
    /// Indices into [`Transcription::clearance`].
    pub rows: Vec<usize>,
}

/// One sparse NLP, ready for `horizon_nlp`.
#[derive(Clone, Debug)]
pub struct Transcription {
    pub method: Method,
    pub layout: Layout,
    pub(crate) arm: Arm,
    pub(crate) w_u: f64,
    pub(crate) w_e: f64,
    pub(crate) penalty: Option<GoalPenalty>,
    pub(crate) x_lo: Vec<f64>,
    pub(crate) x_hi: Vec<f64>,
    pub(crate) g_lo: Vec<f64>,
    pub(crate) g_hi: Vec<f64>,
    // Elements.
    pub(crate) cost: Vec<CostPoint>,
    /// The effort term is ½W_u‖τ − g(q)‖² ([`crate::problem::Effort`]; only
    /// for an arm with gravity: without, it is the thesis's ½W_u‖τ‖²).
    pub(crate) effort_gravity: bool,
    pub(crate) terminal: Option<Terminal>,
    pub(crate) lin_rows: Vec<usize>,
    pub(crate) lin_start: Vec<usize>,
    pub(crate) lin_terms: Vec<(usize, f64)>,
    pub(crate) id: Vec<IdRows>,
    pub(crate) id_kernel: IdKernel,
    pub(crate) clearance: Vec<ClearanceRow>,
    /// The distinct configurations (combinations of blocks) of the clearance
    /// rows, and their frames at the last evaluated x (refreshed on entry to
    /// every evaluation that reads them; allocated at build time).
    pub(crate) clear_points: Vec<Combo>,
    /// The clearance rows grouped for the Hessian, and the dense block the
    /// largest group needs (scratch of `visit_hessian`). Built in
    /// `finalize`.
    clear_groups: Vec<ClearGroup>,
    clear_block: Vec<f64>,
    clear_point_index: FxMap<Vec<(usize, u64)>, usize>,
    clear_frames: Vec<Frames<f64>>,
    /// The x of `clear_frames` and `id_trig` (bitwise; empty: none yet). The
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
    pub(crate) dmoc: Option<DmocRows>,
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
    /// ([`StoreSink`]).
    jac_map: Vec<usize>,
    hess_struct: Vec<(usize, usize)>,
    hess_map: Vec<usize>,
    finalized: bool,
}

impl Transcription {
    pub(crate) fn new(
        method: Method,
        layout: Layout,
        arm: &Arm,
        w_u: f64,
        w_e: f64,
        penalty: Option<GoalPenalty>,
    ) -> Self {
        let nv = layout.num_vars;
        Transcription {
            method,
            layout,
            arm: arm.clone(),
            w_u,
            w_e,
            penalty,
            x_lo: vec![f64::NEG_INFINITY; nv],
            x_hi: vec![f64::INFINITY; nv],
            g_lo: Vec::new(),
            g_hi: Vec::new(),
            cost: Vec::new(),
            effort_gravity: false,
            terminal: None,
            lin_rows: Vec::new(),
            lin_start: vec![0],
            lin_terms: Vec::new(),
            id: Vec::new(),
            id_kernel: IdKernel::new(arm),
            clearance: Vec::new(),
            clear_points: Vec::new(),
            clear_point_index: FxMap::default(),
            clear_groups: Vec::new(),
            clear_block: Vec::new(),
            clear_frames: Vec::new(),
            clear_frames_x: Vec::new(),
            id_trig: Vec::new(),
            cost_frames: Vec::new(),
            cost_frames_x: Vec::new(),
            cost_tracking: false,
            dmoc: None,
            active: Vec::new(),
            goal_shape: (false, false),
            all_links: false,
            num_obstacles: 0,
            jac_struct: Vec::new(),
            jac_map: Vec::new(),
            hess_struct: Vec::new(),
            hess_map: Vec::new(),
            finalized: false,
        }
    }

    /// Number of links.
    #[inline]
    pub fn n(&self) -> usize {
        self.layout.n
    }

    /// Appends `count` rows with bounds [lo, hi]; returns the first row.
    pub(crate) fn add_rows(&mut self, count: usize, lo: f64, hi: f64) -> usize {
        let r = self.g_lo.len();
        self.g_lo.extend(std::iter::repeat_n(lo, count));
        self.g_hi.extend(std::iter::repeat_n(hi, count));
        r
    }

    /// Appends one linear row Σ coef·x[col] in [lo, hi].
    pub(crate) fn add_linear(&mut self, terms: &[(usize, f64)], lo: f64, hi: f64) -> usize {
        let r = self.add_rows(1, lo, hi);
        self.lin_rows.push(r);
        self.lin_terms.extend(terms.iter().copied().filter(|t| t.1 != 0.0));
        self.lin_start.push(self.lin_terms.len());
        r
    }

    /// Appends n ID rows at a collocation point.
    pub(crate) fn add_id(&mut self, q: usize, qd: usize, a: usize, tau: usize) {
        let row = self.add_rows(self.n(), 0.0, 0.0);
        self.id.push(IdRows { row, q, qd, a, tau });
    }

    /// Sets bounds of the block at `offset` from per-joint limits.
    pub(crate) fn bound_block(&mut self, offset: usize, lo: &Joints, hi: &Joints) {
        for i in 0..self.n() {
            self.x_lo[offset + i] = lo[i];
            self.x_hi[offset + i] = hi[i];
        }
    }

    /// Fixes the block at `offset` to `v`.
    pub(crate) fn fix_block(&mut self, offset: usize, v: &Joints) {
        self.bound_block(offset, v, v);
    }

    /// Collocation bounds: q, q̇, τ within the arm's limits at every point
    /// (q̈ free), the start state fixed at the first point and the goal parts
    /// given fixed at the last.
    pub(crate) fn set_collocation_bounds(&mut self, ocp: &crate::problem::Ocp) {
        let (ql, qh, vl, vh, tl, th) = crate::dmoc::limits(&ocp.arm);
        let pts = self.layout.points.clone();
        for p in &pts {
            self.bound_block(p.q, &ql, &qh);
            self.bound_block(p.qd.expect("q̇ block"), &vl, &vh);
            self.bound_block(p.tau.expect("τ block"), &tl, &th);
        }
        let first = pts[0];
        let last = pts[pts.len() - 1];
        self.fix_block(first.q, &ocp.start.q);
        self.fix_block(first.qd.expect("q̇ block"), &ocp.start.qd);
        if let Some(q) = ocp.goal.q {
            self.fix_block(last.q, &q);
        }
        if let Some(qd) = ocp.goal.qd {
            self.fix_block(last.qd.expect("q̇ block"), &qd);
        }
    }

    /// A terminal-penalty element on the last point's q and q̇ (collocation).
    pub(crate) fn set_collocation_terminal(&mut self) {
        if self.penalty.is_some() {
            let last = self.layout.points[self.layout.points.len() - 1];
            self.terminal = Some(Terminal { q: Combo::block(last.q), qd: Combo::block(last.qd.expect("q̇ block")) });
        }
    }

    /// Whether variable `i` is fixed by its bounds.
    pub(crate) fn is_fixed(&self, i: usize) -> bool {
        self.x_lo[i] == self.x_hi[i]
    }

    /// The index of clearance configuration `q` (added if new).
    pub(crate) fn clearance_point(&mut self, q: &Combo) -> usize {
        let key: Vec<(usize, u64)> = q.terms.iter().map(|&(o, c)| (o, c.to_bits())).collect();
        if let Some(&i) = self.clear_point_index.get(&key) {
            return i;
        }
        self.clear_points.push(q.clone());
        self.clear_frames.push(frames(&self.arm, &[0.0; MAX_LINKS][..self.n()]));
        self.clear_frames_x.clear(); // the cached frames no longer cover every point
        self.clear_point_index.insert(key, self.clear_points.len() - 1);
        self.clear_points.len() - 1
    }

    /// Frames of every clearance configuration at x (one `sin_cos` per link
    /// and configuration, shared by the rows at it), and the ID rows' sin/cos.
    /// The key compares bits: a −0 / +0 change recomputes (the cached values
    /// are then exactly what an uncached evaluation gives).
    #[inline]
    fn refresh_frames(&mut self, x: &[f64]) {
        if self.clear_frames_x.len() == x.len()
            && self.clear_frames_x.iter().zip(x).all(|(a, b)| a.to_bits() == b.to_bits())
        {
            return;
        }
        let n = self.n();
        let mut y = [0.0; MAX_LINKS];
        for (p, f) in self.clear_points.iter().zip(self.clear_frames.iter_mut()) {
            p.eval(x, n, &mut y);
            frames_into(&self.arm, &y[..n], f);
        }
        for (r, t) in self.id.iter().zip(self.id_trig.iter_mut()) {
            *t = self.id_kernel.trig(&x[r.q..r.q + n]);
        }
        // Allocates once (the first call, at build time), then copies.
        self.clear_frames_x.clear();
        self.clear_frames_x.extend_from_slice(x);
    }

    /// Frames of every tracking cost point at x (cached on x, bitwise):
    /// `frames_into` computes exactly what `frames` does for these entries.
    #[inline]
    fn refresh_cost_frames(&mut self, x: &[f64]) {
        if !self.cost_tracking {
            return;
        }
        if self.cost_frames_x.len() == x.len()
            && self.cost_frames_x.iter().zip(x).all(|(a, b)| a.to_bits() == b.to_bits())
        {
            return;
        }
        let n = self.n();
        let mut y = [0.0; MAX_LINKS];
        for (p, f) in self.cost.iter().zip(self.cost_frames.iter_mut()) {
            if p.r.is_some() {
                p.q.eval(x, n, &mut y);
                frames_into(&self.arm, &y[..n], f);
            }
        }
        // Allocates once (the first call, in `finalize`), then copies.
        self.cost_frames_x.clear();
        self.cost_frames_x.extend_from_slice(x);
    }

    /// Builds the merged Jacobian and Hessian structures (call once, after
    /// all elements are added).
    pub(crate) fn finalize(&mut self) {
        let x = vec![0.5; self.layout.num_vars];
        self.id_trig = vec![self.id_kernel.trig(&[0.0; MAX_LINKS]); self.id.len()];
        self.clear_frames_x.clear();
        self.refresh_frames(&x);
        self.cost_frames = vec![frames(&self.arm, &[0.0; MAX_LINKS][..self.n()]); self.cost.len()];
        self.cost_frames_x.clear();
        self.cost_tracking = self.cost.iter().any(|p| p.r.is_some());
        // Reserve the key's room even without tracking (`update` may add it).
        self.cost_frames_x.reserve(x.len());
        self.refresh_cost_frames(&x);
        let mut index: FxMap<Vec<usize>, usize> = FxMap::default();
        self.clear_groups.clear();
        for (i, c) in self.clearance.iter().enumerate() {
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
        let lambda = vec![1.0; self.g_lo.len()];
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
        (&self.x_lo, &self.x_hi)
    }
    /// Constraint bounds.
    pub fn constraint_bounds(&self) -> (&[f64], &[f64]) {
        (&self.g_lo, &self.g_hi)
    }
    /// Number of clearance rows (nodes and between nodes).
    pub fn clearance_rows(&self) -> usize {
        self.clearance.len()
    }
    /// Whether every link has clearance rows (see [`crate::TranscribeOptions::all_links`]).
    pub fn all_links(&self) -> bool {
        self.all_links
    }

    /// Largest violation of the equality rows (the dynamics defects) at x.
    pub fn max_defect(&mut self, x: &[f64]) -> f64 {
        let mut g = vec![0.0; self.g_lo.len()];
        self.constraints(x, &mut g);
        let mut worst: f64 = 0.0;
        for i in 0..g.len() {
            if self.g_lo[i] == self.g_hi[i] {
                worst = worst.max((g[i] - self.g_lo[i]).abs());
            }
        }
        worst
    }

    /// Largest violation of any constraint or variable bound at x.
    pub fn max_violation(&mut self, x: &[f64]) -> f64 {
        let mut g = vec![0.0; self.g_lo.len()];
        self.constraints(x, &mut g);
        let mut worst: f64 = 0.0;
        for i in 0..g.len() {
            worst = worst.max(self.g_lo[i] - g[i]).max(g[i] - self.g_hi[i]);
        }
        for i in 0..x.len() {
            worst = worst.max(self.x_lo[i] - x[i]).max(x[i] - self.x_hi[i]);
        }
        worst
    }

    // ------------------------------------------------------------------
    // Element visitors.

    #[inline]
    fn id_var(&self, r: &IdRows, local: usize) -> usize {
        let n = self.n();
        match local / n {
            0 => r.q + local,
            1 => r.qd + local - n,
            _ => r.a + local - 2 * n,
        }
    }

    /// W_g at running-cost point p: the penalty's, from its `path_from` time on.
    #[inline]
    fn path_weight(&self, p: &CostPoint) -> f64 {
        match &self.penalty {
            Some(pen) if p.t >= pen.path_from => pen.w_path,
            _ => 0.0,
        }
    }

    /// Whether the running cost at p has a q block in the Hessian: tracking,
    /// a goal path weight (at any time: `path_from` may move), or effort
    /// beyond gravity (g depends on q).
    #[inline]
    fn cost_has_q_block(&self, p: &CostPoint) -> bool {
        p.r.is_some() || self.penalty.is_some_and(|pen| pen.w_path != 0.0) || (self.effort_gravity && p.tau.is_some())
    }

    /// Effort beyond gravity at a cost point with q = y: (r = τ − g(q), and
    /// with `dg` its Jacobian ∂g/∂q).
    #[inline]
    fn gravity_residual(
        &self,
        y: &[f64],
        tau: &[f64],
        dg: Option<&mut [[f64; MAX_LINKS]; MAX_LINKS]>,
    ) -> ([f64; MAX_LINKS], horizon_arm::planar::Trig) {
        let n = self.n();
        let t = self.id_kernel.trig(y);
        let g = self.id_kernel.gravity_trig(&t, dg);
        let mut r = [0.0; MAX_LINKS];
        for i in 0..n {
            r[i] = tau[i] - g[i];
        }
        (r, t)
    }

    /// `fr`: the frames of y (used for the tracking term only).
    fn cost_q_grad_hess(
        &self,
        p: &CostPoint,
        y: &[f64],
        fr: &Frames<f64>,
        grad: &mut [f64],
        hess: Option<&mut [[f64; MAX_LINKS]; MAX_LINKS]>,
    ) {
        let n = self.n();
        grad[..n].iter_mut().for_each(|g| *g = 0.0);
        // Tracking term by its closed-form derivatives (`TipError` on duals is
        // the test reference).
        let mut ht = [[0.0; MAX_LINKS]; MAX_LINKS];
        if let Some(r) = p.r {
            let mut gt = [0.0; MAX_LINKS];
            tip_error_derivatives(&self.arm, fr, r, &mut gt, if hess.is_some() { Some(&mut ht) } else { None });
            for j in 0..n {
                grad[j] += self.w_e * gt[j];
            }
        }
        let w_path = self.path_weight(p);
        if w_path != 0.0 {
            let pen = self.penalty.as_ref().expect("a path weight comes from a penalty");
            for j in 0..n {
                grad[j] += w_path * (y[j] - pen.q[j]);
            }
        }
        if let Some(h) = hess {
            for j in 0..n {
                for k in 0..=j {
                    let mut v = 0.0;
                    if p.r.is_some() {
                        v += self.w_e * ht[j][k];
                    }
                    if j == k {
                        v += w_path;
                    }
                    h[j][k] = v;
                    h[k][j] = v;
                }
            }
        }
    }

    fn visit_jacobian<S: Sink>(&self, x: &[f64], sink: &mut S) {
        let n = self.n();
        // Linear rows.
        for (k, &r) in self.lin_rows.iter().enumerate() {
            for &(c, v) in &self.lin_terms[self.lin_start[k]..self.lin_start[k + 1]] {
                sink.push(r, c, v);
            }
        }
        // Inverse dynamics rows.
        let mut jac = [[0.0; MAX_LINKS]; ZMAX];
        debug_assert_eq!(self.id_trig.len(), self.id.len());
        for (r, t) in self.id.iter().zip(&self.id_trig) {
            self.id_kernel.jacobian_trig(t, &x[r.qd..r.qd + n], &x[r.a..r.a + n], &mut jac);
            for (k, &c) in self.id_kernel.cols.iter().enumerate() {
                let var = self.id_var(r, c);
                for i in 0..n {
                    sink.push(r.row + i, var, jac[k][i]);
                }
            }
            for i in 0..n {
                sink.push(r.row + i, r.tau + i, -1.0);
            }
        }
        // Clearance rows.
        for c in &self.clearance {
            let mut g = [0.0; MAX_LINKS];
            link_clearance_derivatives(&self.arm, &self.clear_frames[c.point], c.link, &c.obstacle, &mut g, None);
            for &(o, coef) in &c.q.terms {
                for (j, gj) in g.iter().enumerate().take(c.link + 1) {
                    sink.push(c.row, o + j, coef * gj);
                }
            }
        }
        if let Some(d) = &self.dmoc {
            d.visit_jacobian(&self.arm, x, sink);
        }
    }

    /// `block`: scratch of at least the largest clearance group's dense block
    /// (`clear_block`, taken out by the caller).
    fn visit_hessian<S: Sink>(&self, x: &[f64], sigma: f64, lambda: &[f64], block: &mut [f64], sink: &mut S) {
        let n = self.n();
        let mut y = [0.0; MAX_LINKS];
        let mut g = [0.0; MAX_LINKS];
        let mut h = [[0.0; MAX_LINKS]; MAX_LINKS];
        // Running cost (the tracking frames: `refresh_cost_frames` at x).
        debug_assert_eq!(self.cost_frames.len(), self.cost.len());
        for (p, fr) in self.cost.iter().zip(&self.cost_frames) {
            if let Some(t) = p.tau {
                for i in 0..n {
                    sink.push(t + i, t + i, sigma * p.w * self.w_u);
                }
            }
            if self.cost_has_q_block(p) {
                p.q.eval(x, n, &mut y);
                self.cost_q_grad_hess(p, &y[..n], fr, &mut g, Some(&mut h));
                if let (true, Some(t)) = (self.effort_gravity, p.tau) {
                    // ½W_u‖τ − g(q)‖²: the τ–q block −W_u ∂g/∂q, and in the
                    // q–q block W_u (GᵀG − Σ_i r_i ∇²g_i).
                    let mut dg = [[0.0; MAX_LINKS]; MAX_LINKS];
                    let (r, trig) = self.gravity_residual(&y[..n], &x[t..t + n], Some(&mut dg));
                    let mut hg = [[0.0; MAX_LINKS]; MAX_LINKS];
                    let minus_r: [f64; MAX_LINKS] = std::array::from_fn(|i| -r[i]);
                    self.id_kernel.gravity_hessian_trig(&trig, &minus_r[..n], &mut hg);
                    for j in 0..n {
                        for k in 0..=j {
                            let gtg: f64 = (0..n).map(|i| dg[i][j] * dg[i][k]).sum();
                            h[j][k] += self.w_u * (gtg + hg[j][k]);
                            h[k][j] = h[j][k];
                        }
                    }
                    for &(o, c) in &p.q.terms {
                        for i in 0..n {
                            for k in 0..n {
                                sink.push(t + i, o + k, -sigma * p.w * c * self.w_u * dg[i][k]);
                            }
                        }
                    }
                }
                push_combo_hessian(sink, &p.q, &p.q, n, n, |j, k| sigma * p.w * h[j][k]);
            }
        }
        // Terminal penalty (constant Hessian).
        if let (Some(tm), Some(pen)) = (&self.terminal, &self.penalty) {
            match &pen.cost_to_go {
                None => {
                    push_combo_hessian(
                        sink,
                        &tm.q,
                        &tm.q,
                        n,
                        n,
                        |j, k| if j == k { sigma * pen.w_terminal } else { 0.0 },
                    );
                    push_combo_hessian(sink, &tm.qd, &tm.qd, n, n, |j, k| {
                        if j == k {
                            sigma * pen.w_terminal_qd
                        } else {
                            0.0
                        }
                    });
                }
                Some(c) => {
                    // Every ordered pair of the q and q̇ combinations: the
                    // lower triangle of Lᵀ P L (L maps x to the end state).
                    let d = |j: usize, k: usize, w: f64| if j == k { w } else { 0.0 };
                    push_combo_hessian(sink, &tm.q, &tm.q, n, n, |j, k| sigma * (c.p[j][k] + d(j, k, pen.w_terminal)));
                    push_combo_hessian(sink, &tm.q, &tm.qd, n, n, |j, k| sigma * c.p[j][n + k]);
                    push_combo_hessian(sink, &tm.qd, &tm.q, n, n, |j, k| sigma * c.p[n + j][k]);
                    push_combo_hessian(sink, &tm.qd, &tm.qd, n, n, |j, k| {
                        sigma * (c.p[n + j][n + k] + d(j, k, pen.w_terminal_qd))
                    });
                }
            }
        }
        // Inverse dynamics.
        let mut out = [0.0; ZMAX * ZMAX];
        debug_assert_eq!(self.id_trig.len(), self.id.len());
        for (r, t) in self.id.iter().zip(&self.id_trig) {
            self.id_kernel.hessian_trig(t, &x[r.qd..r.qd + n], &x[r.a..r.a + n], &lambda[r.row..r.row + n], &mut out);
            for (p, &(a, b)) in self.id_kernel.pairs.iter().enumerate() {
                sink.push(self.id_var(r, a), self.id_var(r, b), out[p]);
            }
        }
        // Clearance, one dense block per group of rows on the same blocks:
        // Σ_rows λ_r Σ_{a,b} c_a c_b H_r at blocks (o_a, o_b). Pushing every
        // row's terms instead made the clearance most of the Hessian's
        // entries (S5 Hermite-Simpson round 3: 4 418 pushes for 774 slots, 1 128 grouped)
        // and of its evaluation time.
        for grp in &self.clear_groups {
            let (t, m) = (grp.offsets.len(), grp.m);
            let w = t * m;
            let d = &mut block[..w * w];
            d.iter_mut().for_each(|v| *v = 0.0);
            for &ri in &grp.rows {
                let c = &self.clearance[ri];
                let mr = c.link + 1;
                let l = lambda[c.row];
                link_clearance_derivatives(
                    &self.arm,
                    &self.clear_frames[c.point],
                    c.link,
                    &c.obstacle,
                    &mut g,
                    Some(&mut h),
                );
                for (a, &(_, wa)) in c.q.terms.iter().enumerate() {
                    for (b, &(_, wb)) in c.q.terms.iter().enumerate() {
                        let f = l * wa * wb;
                        for j in 0..mr {
                            let rowp = (a * m + j) * w + b * m;
                            for k in 0..mr {
                                d[rowp + k] += f * h[j][k];
                            }
                        }
                    }
                }
            }
            for (a, &oa) in grp.offsets.iter().enumerate() {
                for (b, &ob) in grp.offsets.iter().enumerate() {
                    for j in 0..m {
                        for k in 0..m {
                            let (r, c) = (oa + j, ob + k);
                            if r >= c {
                                sink.push(r, c, d[(a * m + j) * w + b * m + k]);
                            }
                        }
                    }
                }
            }
        }
        if let Some(d) = &self.dmoc {
            d.visit_hessian(&self.arm, x, lambda, sink);
        }
    }
}

/// x(T) − x* of a terminal quadratic from the end state's q and q̇.
#[inline]
fn terminal_error(c: &crate::problem::TerminalQuadratic, q: &[f64], qd: &[f64], n: usize) -> [f64; 2 * MAX_LINKS] {
    let mut e = [0.0; 2 * MAX_LINKS];
    for i in 0..n {
        e[i] = q[i] - c.q[i];
        e[n + i] = qd[i] - c.qd[i];
    }
    e
}

/// P e on the leading 2n entries.
#[inline]
fn quad_apply(c: &crate::problem::TerminalQuadratic, e: &[f64; 2 * MAX_LINKS], n: usize) -> [f64; 2 * MAX_LINKS] {
    let mut out = [0.0; 2 * MAX_LINKS];
    for (i, o) in out.iter_mut().enumerate().take(2 * n) {
        *o = (0..2 * n).map(|j| c.p[i][j] * e[j]).sum();
    }
    out
}

/// Pushes the lower triangle of Σ_{a,b} c_a c_b H placed at blocks (o_a, o_b),
/// for H of size `m1`×`m2` given entry-wise by `hv(j, k)`.
fn push_combo_hessian<S: Sink>(
    sink: &mut S,
    ca: &Combo,
    cb: &Combo,
    m1: usize,
    m2: usize,
    hv: impl Fn(usize, usize) -> f64,
) {
    for &(oa, wa) in &ca.terms {
        for &(ob, wb) in &cb.terms {
            for j in 0..m1 {
                for k in 0..m2 {
                    let (r, c) = (oa + j, ob + k);
                    if r >= c {
                        sink.push(r, c, wa * wb * hv(j, k));
                    }
                }
            }
        }
    }
}

/// FxHash (rustc's multiply-rotate hash, the `rustc-hash` crate) for the
/// build-time maps keyed by small integers: std's SipHash made `merge` and
/// the check-point index a visible part of every refinement round's
/// transcription.
pub(crate) type FxMap<K, V> = rustc_hash::FxHashMap<K, V>;

/// Unique entries of `raw` (in first-seen order) and, per raw entry, its
/// slot << 1 | (whether it is that slot's first occurrence), see [`StoreSink`].
///
/// Entries are bucketed by row (a stable counting sort) and deduplicated per
/// row with a column marker, then numbered in first-seen order: the same
/// result as a hash map from entry to slot, but in two `u32` arrays of
/// `raw.len()` instead of a table of 24-byte buckets. That table (over
/// 128 KiB on S5 Hermite-Simpson) came from a fresh `mmap` in every
/// round's transcription, and its first touch was 60 % of the one-shot's
/// page faults (S5 Hermite-Simpson: 80 → 56 per one-shot, kernel time
/// 72 → 36 ms over 300 runs; instructions +0.2 %).
fn merge(raw: &[(usize, usize)]) -> (Vec<(usize, usize)>, Vec<usize>) {
    let rows = raw.iter().map(|e| e.0 + 1).max().unwrap_or(0);
    let cols = raw.iter().map(|e| e.1 + 1).max().unwrap_or(0);
    assert!(raw.len() < u32::MAX as usize, "structure too large");
    // Raw indices bucketed by row, in raw order within a row.
    let mut start = vec![0u32; rows + 1];
    for e in raw {
        start[e.0 + 1] += 1;
    }
    for r in 0..rows {
        start[r + 1] += start[r];
    }
    let mut order = vec![0u32; raw.len()];
    {
        let mut next = start.clone();
        for (i, e) in raw.iter().enumerate() {
            order[next[e.0] as usize] = i as u32;
            next[e.0] += 1;
        }
    }
    // first[i]: raw index of the first occurrence of raw[i].
    let mut first = vec![0u32; raw.len()];
    let mut seen_in = vec![u32::MAX; cols];
    let mut seen_at = vec![0u32; cols];
    for r in 0..rows {
        for &i in &order[start[r] as usize..start[r + 1] as usize] {
            let c = raw[i as usize].1;
            if seen_in[c] != r as u32 {
                seen_in[c] = r as u32;
                seen_at[c] = i;
            }
            first[i as usize] = seen_at[c];
        }
    }
    // Slots in first-seen order; `first` of a first occurrence becomes its
    // slot (a later entry's first occurrence comes before it in raw order).
    let mut unique = Vec::new();
    let mut map = Vec::with_capacity(raw.len());
    for (i, &e) in raw.iter().enumerate() {
        let f = first[i] as usize;
        if f == i {
            first[i] = unique.len() as u32;
            map.push(unique.len() << 1 | 1);
            unique.push(e);
        } else {
            map.push((first[f] as usize) << 1);
        }
    }
    (unique, map)
}

impl NlpProblem for Transcription {
    fn num_vars(&self) -> usize {
        self.layout.num_vars
    }
    fn num_cons(&self) -> usize {
        self.g_lo.len()
    }
    fn bounds(&self, x_lo: &mut [f64], x_hi: &mut [f64], g_lo: &mut [f64], g_hi: &mut [f64]) {
        x_lo.copy_from_slice(&self.x_lo);
        x_hi.copy_from_slice(&self.x_hi);
        g_lo.copy_from_slice(&self.g_lo);
        g_hi.copy_from_slice(&self.g_hi);
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        assert!(self.finalized, "transcription not finalized");
        self.jac_struct.clone()
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        assert!(self.finalized, "transcription not finalized");
        self.hess_struct.clone()
    }

    fn objective(&mut self, x: &[f64]) -> f64 {
        let n = self.n();
        self.refresh_cost_frames(x);
        let mut f = 0.0;
        let mut y = [0.0; MAX_LINKS];
        for (p, fr) in self.cost.iter().zip(&self.cost_frames) {
            let mut l = 0.0;
            if let Some(t) = p.tau {
                let tau = &x[t..t + n];
                if self.effort_gravity {
                    p.q.eval(x, n, &mut y);
                    let (r, _) = self.gravity_residual(&y[..n], tau, None);
                    l += 0.5 * self.w_u * r[..n].iter().map(|v| v * v).sum::<f64>();
                } else {
                    l += 0.5 * self.w_u * tau.iter().map(|v| v * v).sum::<f64>();
                }
            }
            if p.r.is_some() || self.penalty.is_some() {
                p.q.eval(x, n, &mut y);
                if let Some(r) = p.r {
                    // `TipError` (½‖p_tip − r‖², the same operations) on the
                    // cached frames of y.
                    let tip = fr.joint[n];
                    let (dx, dy) = (tip[0] - r[0], tip[1] - r[1]);
                    l += self.w_e * ((dx * dx + dy * dy) * 0.5);
                }
                let w_path = self.path_weight(p);
                if w_path != 0.0 {
                    let pen = self.penalty.as_ref().expect("a path weight comes from a penalty");
                    l += 0.5 * w_path * (0..n).map(|i| (y[i] - pen.q[i]).powi(2)).sum::<f64>();
                }
            }
            f += p.w * l;
        }
        if let (Some(tm), Some(pen)) = (&self.terminal, &self.penalty) {
            tm.q.eval(x, n, &mut y);
            f += 0.5 * pen.w_terminal * (0..n).map(|i| (y[i] - pen.q[i]).powi(2)).sum::<f64>();
            let mut yd = [0.0; MAX_LINKS];
            tm.qd.eval(x, n, &mut yd);
            f += 0.5 * pen.w_terminal_qd * (0..n).map(|i| (yd[i] - pen.qd[i]).powi(2)).sum::<f64>();
            if let Some(c) = &pen.cost_to_go {
                let e = terminal_error(c, &y, &yd, n);
                let pe = quad_apply(c, &e, n);
                f += 0.5 * (0..2 * n).map(|i| e[i] * pe[i]).sum::<f64>();
            }
        }
        f
    }

    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) {
        let n = self.n();
        self.refresh_cost_frames(x);
        grad.iter_mut().for_each(|g| *g = 0.0);
        let mut y = [0.0; MAX_LINKS];
        let mut g = [0.0; MAX_LINKS];
        for (p, fr) in self.cost.iter().zip(&self.cost_frames) {
            if let Some(t) = p.tau {
                if self.effort_gravity {
                    // ∂/∂τ = W_u r, ∂/∂q = −W_u (∂g/∂q)ᵀ r.
                    p.q.eval(x, n, &mut y);
                    let mut dg = [[0.0; MAX_LINKS]; MAX_LINKS];
                    let (r, _) = self.gravity_residual(&y[..n], &x[t..t + n], Some(&mut dg));
                    for i in 0..n {
                        grad[t + i] += p.w * self.w_u * r[i];
                    }
                    for &(o, c) in &p.q.terms {
                        for k in 0..n {
                            let gk: f64 = (0..n).map(|i| dg[i][k] * r[i]).sum();
                            grad[o + k] -= p.w * c * self.w_u * gk;
                        }
                    }
                } else {
                    for i in 0..n {
                        grad[t + i] += p.w * self.w_u * x[t + i];
                    }
                }
            }
            if p.r.is_some() || self.penalty.is_some() {
                p.q.eval(x, n, &mut y);
                self.cost_q_grad_hess(p, &y[..n], fr, &mut g, None);
                for &(o, c) in &p.q.terms {
                    for i in 0..n {
                        grad[o + i] += p.w * c * g[i];
                    }
                }
            }
        }
        if let (Some(tm), Some(pen)) = (&self.terminal, &self.penalty) {
            tm.q.eval(x, n, &mut y);
            for &(o, c) in &tm.q.terms {
                for i in 0..n {
                    grad[o + i] += c * pen.w_terminal * (y[i] - pen.q[i]);
                }
            }
            let mut yd = [0.0; MAX_LINKS];
            tm.qd.eval(x, n, &mut yd);
            for &(o, c) in &tm.qd.terms {
                for i in 0..n {
                    grad[o + i] += c * pen.w_terminal_qd * (yd[i] - pen.qd[i]);
                }
            }
            if let Some(ctg) = &pen.cost_to_go {
                tm.q.eval(x, n, &mut y);
                let pe = quad_apply(ctg, &terminal_error(ctg, &y, &yd, n), n);
                for &(o, c) in &tm.q.terms {
                    for i in 0..n {
                        grad[o + i] += c * pe[i];
                    }
                }
                for &(o, c) in &tm.qd.terms {
                    for i in 0..n {
                        grad[o + i] += c * pe[n + i];
                    }
                }
            }
        }
    }

    fn constraints(&mut self, x: &[f64], g: &mut [f64]) {
        let n = self.n();
        for (k, &r) in self.lin_rows.iter().enumerate() {
            g[r] = self.lin_terms[self.lin_start[k]..self.lin_start[k + 1]].iter().map(|&(c, v)| v * x[c]).sum();
        }
        self.refresh_frames(x);
        // q̇, q̈ straight from x (the kernels no longer need a gathered z:
        // the q part enters through the cached trig).
        for (r, t) in self.id.iter().zip(&self.id_trig) {
            let tau = self.id_kernel.value_trig(t, &x[r.qd..r.qd + n], &x[r.a..r.a + n]);
            for i in 0..n {
                g[r.row + i] = tau[i] - x[r.tau + i];
            }
        }
        for c in &self.clearance {
            g[c.row] = link_clearance_generic(&self.arm, &self.clear_frames[c.point], c.link, &c.obstacle);
        }
        if let Some(d) = &self.dmoc {
            d.constraints(&self.arm, x, g);
        }
    }

    fn jacobian_values(&mut self, x: &[f64], vals: &mut [f64]) {
        self.refresh_frames(x);
        // No zero-fill: the sink's first entry per slot stores (StoreSink).
        debug_assert_eq!(vals.len(), self.jac_struct.len());
        let mut sink = StoreSink { map: &self.jac_map, vals, k: 0 };
        self.visit_jacobian(x, &mut sink);
        debug_assert_eq!(sink.k, self.jac_map.len());
    }

    fn hessian_values(&mut self, x: &[f64], obj_factor: f64, lambda: &[f64], vals: &mut [f64]) {
        self.refresh_frames(x);
        self.refresh_cost_frames(x);
        vals.iter_mut().for_each(|v| *v = 0.0);
        let mut block = std::mem::take(&mut self.clear_block);
        let mut sink = AddSink { map: &self.hess_map, vals, k: 0 };
        self.visit_hessian(x, obj_factor, lambda, &mut block, &mut sink);
        debug_assert_eq!(sink.k, self.hess_map.len());
        self.clear_block = block;
    }
}

impl Transcription {
    /// Number of intervals between nodes.
    pub fn num_intervals(&self) -> usize {
        self.layout.num_nodes() - 1
    }
    /// Start and end time of interval k.
    pub fn interval_span(&self, k: usize) -> (f64, f64) {
        (self.layout.node(k).t, self.layout.node(k + 1).t)
    }
    /// q at fraction s ∈ [0, 1] of interval k on the method's own
    /// interpolant, as a linear combination of variable blocks.
    pub fn q_combo(&self, k: usize, s: f64) -> Combo {
        match self.method {
            Method::Trapezoidal => crate::trapezoidal::q_combo(&self.layout, k, s),
            Method::HermiteSimpson => crate::hermite_simpson::q_combo(&self.layout, k, s),
            Method::Lgl => crate::lgl::q_combo(&self.layout, k, s),
            Method::Dmoc => crate::dmoc::q_combo(&self.layout, k, s),
        }
    }
    /// (q, q̇, τ) at fraction s of interval k on the method's interpolant.
    /// (DMOC: q linear, q̇ the interval's constant velocity, τ held.)
    /// q alone of [`Transcription::interpolate`] (bitwise the same): the
    /// dense clearance check samples only q, and the full interpolation
    /// (q̇ and τ too) was a third of its cost.
    pub fn interpolate_q(&self, x: &[f64], k: usize, s: f64) -> Joints {
        let n = self.n();
        let mut q = Joints::zeros();
        match self.method {
            Method::Trapezoidal => {
                let (a, b) = (&self.layout.points[k], &self.layout.points[k + 1]);
                let h = b.t - a.t;
                let sig = s * h;
                let c = sig * sig / (2.0 * h);
                for i in 0..n {
                    let (va, vb) = (x[a.qd.unwrap() + i], x[b.qd.unwrap() + i]);
                    q[i] = x[a.q + i] + va * sig + (vb - va) * c;
                }
            }
            Method::HermiteSimpson => {
                let (a, b) = (&self.layout.points[2 * k], &self.layout.points[2 * k + 2]);
                let h = b.t - a.t;
                let c = crate::hermite_simpson::hermite(s);
                for i in 0..n {
                    let (qa, qb) = (x[a.q + i], x[b.q + i]);
                    let (va, vb) = (x[a.qd.unwrap() + i], x[b.qd.unwrap() + i]);
                    q[i] = c[0] * qa + c[1] * h * va + c[2] * qb + c[3] * h * vb;
                }
            }
            Method::Dmoc => {
                let (a, b) = (&self.layout.points[k], &self.layout.points[k + 1]);
                for i in 0..n {
                    q[i] = (1.0 - s) * x[a.q + i] + s * x[b.q + i];
                }
            }
            Method::Lgl => q = self.interpolate(x, k, s).0,
        }
        q
    }

    pub fn interpolate(&self, x: &[f64], k: usize, s: f64) -> (Joints, Joints, Joints) {
        match self.method {
            Method::Trapezoidal => crate::trapezoidal::interpolate(&self.layout, x, k, s),
            Method::HermiteSimpson => crate::hermite_simpson::interpolate(&self.layout, x, k, s),
            Method::Lgl => crate::lgl::interpolate(&self.layout, x, k, s),
            Method::Dmoc => {
                let n = self.n();
                let (a, b) = (&self.layout.points[k], &self.layout.points[k + 1]);
                let h = b.t - a.t;
                let mut q = Joints::zeros();
                let mut qd = Joints::zeros();
                let mut tau = Joints::zeros();
                for i in 0..n {
                    q[i] = (1.0 - s) * x[a.q + i] + s * x[b.q + i];
                    qd[i] = (x[b.q + i] - x[a.q + i]) / h;
                    tau[i] = x[a.tau.unwrap() + i];
                }
                (q, qd, tau)
            }
        }
    }
    /// The interval containing problem time t and the fraction within it.
    pub fn locate(&self, t: f64) -> (usize, f64) {
        let m = self.num_intervals();
        let mut k = 0;
        while k + 1 < m && t >= self.layout.node(k + 1).t {
            k += 1;
        }
        let (t0, t1) = self.interval_span(k);
        (k, ((t - t0) / (t1 - t0)).clamp(0.0, 1.0))
    }
    /// Planned torque at problem time t (the method's control interpolant).
    pub fn torque_at(&self, x: &[f64], t: f64) -> Joints {
        let (k, s) = self.locate(t);
        self.interpolate(x, k, s).2
    }
    /// Node states (q, q̇, τ) of the solution x. DMOC: q̇ from the discrete
    /// Legendre transforms, τ the torque of the following interval (the last
    /// node repeats the last interval's).
    pub fn node_states(&self, x: &[f64]) -> Vec<(f64, Joints, Joints, Joints)> {
        let n = self.n();
        let get = |o: usize| {
            let mut v = Joints::zeros();
            v.as_mut_slice()[..n].copy_from_slice(&x[o..o + n]);
            v
        };
        let count = self.layout.num_nodes();
        match self.method {
            Method::Dmoc => {
                let qd = crate::dmoc::node_velocities(self, x);
                (0..count)
                    .map(|k| {
                        let p = self.layout.node(k);
                        let tau = p.tau.unwrap_or_else(|| self.layout.node(k - 1).tau.unwrap());
                        (p.t, get(p.q), qd[k], get(tau))
                    })
                    .collect()
            }
            _ => (0..count)
                .map(|k| {
                    let p = self.layout.node(k);
                    (p.t, get(p.q), get(p.qd.unwrap()), get(p.tau.unwrap()))
                })
                .collect(),
        }
    }
}

impl Transcription {
    /// Refreshes the data of the problem without changing its structure, for
    /// receding-horizon re-solves: start state, goal values, weights, penalty,
    /// time offset (reference and obstacle positions at every row's time).
    /// The method, node count, number of links, durations and the *presence*
    /// of the goal parts must be as at build time. Fails with
    /// [`crate::OcpError::StructureChanged`] if an obstacle moved into reach of
    /// a link that had no rows (the passive set changed): rebuild then.
    pub fn update(&mut self, ocp: &crate::problem::Ocp) -> Result<(), crate::OcpError> {
        use crate::OcpError;
        if ocp.n() != self.n() || (ocp.goal.q.is_some(), ocp.goal.qd.is_some()) != self.goal_shape {
            return Err(OcpError::StructureChanged("links or goal parts differ".into()));
        }
        let (_, t_end) = self.interval_span(self.num_intervals() - 1);
        if (t_end - ocp.duration).abs() > 1e-12 * ocp.duration.max(1.0) {
            return Err(OcpError::StructureChanged("duration differs".into()));
        }
        if ocp.obstacles.len() != self.num_obstacles {
            return Err(OcpError::StructureChanged(format!(
                "{} obstacles, built for {}",
                ocp.obstacles.len(),
                self.num_obstacles
            )));
        }
        // Passive set: every (link, obstacle, interval) now in reach must have
        // rows (always true when every link has rows).
        for j in 0..if self.all_links { 0 } else { ocp.obstacles.len() } {
            for link in 0..ocp.n() {
                for k in 0..self.num_intervals() {
                    let (t0, t1) = self.interval_span(k);
                    if crate::clearance::link_active(ocp, link, j, t0, t1) && !self.active.contains(&(link, j, k)) {
                        return Err(OcpError::StructureChanged(format!(
                            "obstacle {} came into reach of link {} in interval {k}",
                            j + 1,
                            link + 1
                        )));
                    }
                }
            }
        }
        // The Hessian's structure has a q block per running-cost point with a
        // tracking or path-penalty term and the terminal blocks with a goal
        // penalty (`visit_hessian`): switching one on or off would shift
        // every later value into the wrong slot.
        let path = |pen: &Option<GoalPenalty>| pen.is_some_and(|pen| pen.w_path != 0.0);
        let (old_path, new_path) = (path(&self.penalty), path(&ocp.penalty));
        let blocks_differ =
            self.cost.iter().any(|p| (p.r.is_some() || old_path) != (ocp.reference_at(p.t).is_some() || new_path))
                || self.effort_gravity
                    != (ocp.effort == crate::problem::Effort::BeyondGravity && ocp.arm.gravity() != 0.0);
        let ctg = |pen: &Option<GoalPenalty>| pen.is_some_and(|pen| pen.cost_to_go.is_some());
        let terminal_differs = self.terminal.is_some()
            && (self.penalty.is_some() != ocp.penalty.is_some() || ctg(&self.penalty) != ctg(&ocp.penalty));
        if blocks_differ || terminal_differs {
            return Err(OcpError::StructureChanged(
                "the cost's Hessian terms differ (tracking, path penalty or goal penalty switched on or off)".into(),
            ));
        }
        self.w_u = ocp.w_u;
        self.w_e = ocp.w_e;
        self.penalty = ocp.penalty;
        match self.method {
            Method::Dmoc => crate::dmoc::set_bounds(self, ocp),
            _ => self.set_collocation_bounds(ocp),
        }
        for i in 0..self.cost.len() {
            let t = self.cost[i].t;
            self.cost[i].r = ocp.reference_at(t).map(|p| [p.x, p.y]);
        }
        // Which points have a tracking term may have changed.
        self.cost_frames_x.clear();
        self.cost_tracking = self.cost.iter().any(|p| p.r.is_some());
        for c in self.clearance.iter_mut() {
            c.obstacle = ocp.obstacle_at(c.obstacle_index, c.t);
        }
        if let Some(d) = self.dmoc.as_mut() {
            d.set_velocities(ocp.start.qd, ocp.goal.qd);
        }
        Ok(())
    }
}

impl Transcription {
    /// The solution x shifted forward in time by `dt` (for a receding-horizon
    /// warm start): every point takes the interpolated trajectory at t + dt;
    /// past the end the final state is held. q̈ is interpolated linearly
    /// between the nodes' values.
    pub fn shifted(&self, x: &[f64], dt: f64) -> Vec<f64> {
        let n = self.n();
        let (_, tf) = self.interval_span(self.num_intervals() - 1);
        let mut out = x.to_vec();
        for p in &self.layout.points {
            let t = (p.t + dt).min(tf);
            let (k, s) = self.locate(t);
            let (q, qd, tau) = self.interpolate(x, k, s);
            out[p.q..p.q + n].copy_from_slice(&q.as_slice()[..n]);
            if let Some(o) = p.qd {
                out[o..o + n].copy_from_slice(&qd.as_slice()[..n]);
            }
            if let Some(o) = p.tau {
                out[o..o + n].copy_from_slice(&tau.as_slice()[..n]);
            }
            if let Some(o) = p.a {
                let (a0, a1) = (self.layout.node(k).a.unwrap(), self.layout.node(k + 1).a.unwrap());
                for i in 0..n {
                    out[o + i] = (1.0 - s) * x[a0 + i] + s * x[a1 + i];
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::merge;

    /// Slots are numbered in first-seen order, every raw entry points at its
    /// slot, and only an entry's first occurrence carries the flag.
    #[test]
    fn merge_numbers_unique_entries_in_first_seen_order() {
        let raw = [(3, 1), (0, 2), (3, 1), (0, 0), (0, 2), (5, 4), (3, 1), (0, 0)];
        let (unique, map) = merge(&raw);
        assert_eq!(unique, vec![(3, 1), (0, 2), (0, 0), (5, 4)]);
        assert_eq!(map, vec![0 << 1 | 1, 1 << 1 | 1, 0 << 1, 2 << 1 | 1, 1 << 1, 3 << 1 | 1, 0 << 1, 2 << 1]);
        for (e, &m) in raw.iter().zip(&map) {
            assert_eq!(unique[m >> 1], *e);
        }
        assert_eq!(merge(&[]), (vec![], vec![]));
    }
}
