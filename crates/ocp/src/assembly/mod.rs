//! Shared row assembly: what every method builds its rows from.
//!
//! A method ([`crate::methods`]) fills a [`Rows`] over its [`Layout`]:
//! variable bounds, row bounds, and the *elements* — running-cost points, a
//! terminal penalty, linear rows (collocation defects, DMOC velocity
//! bounds), inverse-dynamics rows, DMOC's discrete Euler-Lagrange rows
//! ([`DmocRows`]) — and [`crate::clearance`] adds the clearance rows. The
//! [`crate::Transcription`] on top evaluates them. Each element writes its
//! Jacobian and Hessian entries through a [`sink::Sink`] in a fixed order,
//! so that one code path gives both the structure and the values.
//!
//! Nothing here knows which method built the rows.

mod dmoc_rows;
mod elements;
pub(crate) mod sink;

use horizon_arm::Joints;

pub(crate) use dmoc_rows::{DmocInterval, DmocRows, Momentum};
pub(crate) use elements::{ClearanceRow, CostPoint, IdRows, Terminal};
use sink::FxMap;

use crate::layout::{Combo, Layout};
use crate::problem::Ocp;

/// The bounds and elements of one transcription, as its method and the
/// clearance rows built them.
#[derive(Clone, Debug)]
pub(crate) struct Rows {
    /// Number of links.
    pub n: usize,
    /// Variable bounds (fixed variables: lo = hi).
    pub x_lo: Vec<f64>,
    pub x_hi: Vec<f64>,
    /// Row bounds, one per constraint row.
    pub g_lo: Vec<f64>,
    pub g_hi: Vec<f64>,
    /// Running-cost quadrature points.
    pub cost: Vec<CostPoint>,
    /// The terminal penalty's end state (with a goal penalty).
    pub terminal: Option<Terminal>,
    /// Linear rows: row `lin_rows[k]` is Σ over
    /// `lin_terms[lin_start[k]..lin_start[k + 1]]` of coef · x\[col\].
    pub lin_rows: Vec<usize>,
    pub lin_start: Vec<usize>,
    pub lin_terms: Vec<(usize, f64)>,
    /// Inverse-dynamics rows, one entry per point.
    pub id: Vec<IdRows>,
    /// Clearance rows.
    pub clearance: Vec<ClearanceRow>,
    /// The distinct configurations (combinations of blocks) of the clearance
    /// rows: rows of different links or obstacles at the same time share
    /// their kinematics.
    pub clear_points: Vec<Combo>,
    clear_point_index: FxMap<Vec<(usize, u64)>, usize>,
    /// DMOC's discrete Euler-Lagrange and Legendre rows.
    pub dmoc: Option<DmocRows>,
}

impl Rows {
    /// No rows, every variable free.
    pub(crate) fn new(layout: &Layout) -> Self {
        let nv = layout.num_vars;
        Rows {
            n: layout.n,
            x_lo: vec![f64::NEG_INFINITY; nv],
            x_hi: vec![f64::INFINITY; nv],
            g_lo: Vec::new(),
            g_hi: Vec::new(),
            cost: Vec::new(),
            terminal: None,
            lin_rows: Vec::new(),
            lin_start: vec![0],
            lin_terms: Vec::new(),
            id: Vec::new(),
            clearance: Vec::new(),
            clear_points: Vec::new(),
            clear_point_index: FxMap::default(),
            dmoc: None,
        }
    }

    /// Appends `count` rows with bounds [lo, hi]; returns the first row.
    pub(crate) fn add_rows(&mut self, count: usize, lo: f64, hi: f64) -> usize {
        let r = self.g_lo.len();
        self.g_lo.extend(std::iter::repeat_n(lo, count));
        self.g_hi.extend(std::iter::repeat_n(hi, count));
        r
    }

    /// Appends one linear row Σ coef·x\[col\] in \[lo, hi\].
    pub(crate) fn add_linear(&mut self, terms: &[(usize, f64)], lo: f64, hi: f64) -> usize {
        let r = self.add_rows(1, lo, hi);
        self.lin_rows.push(r);
        self.lin_terms.extend(terms.iter().copied().filter(|t| t.1 != 0.0));
        self.lin_start.push(self.lin_terms.len());
        r
    }

    /// Appends n ID rows at a collocation point.
    pub(crate) fn add_id(&mut self, q: usize, qd: usize, a: usize, tau: usize) {
        let row = self.add_rows(self.n, 0.0, 0.0);
        self.id.push(IdRows { row, q, qd, a, tau });
    }

    /// Sets bounds of the block at `offset` from per-joint limits.
    pub(crate) fn bound_block(&mut self, offset: usize, lo: &Joints, hi: &Joints) {
        for i in 0..self.n {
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
    pub(crate) fn set_collocation_bounds(&mut self, layout: &Layout, ocp: &Ocp) {
        let (ql, qh) = ocp.arm.position_limits();
        let (vl, vh) = ocp.arm.velocity_limits();
        let (tl, th) = ocp.arm.torque_limits();
        let pts = &layout.points;
        for p in pts {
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

    /// A terminal-penalty element on the last point's q and q̇ (collocation),
    /// if the problem has a goal penalty.
    pub(crate) fn set_collocation_terminal(&mut self, layout: &Layout, ocp: &Ocp) {
        if ocp.penalty.is_some() {
            let last = layout.points[layout.points.len() - 1];
            self.terminal = Some(Terminal { q: Combo::block(last.q), qd: Combo::block(last.qd.expect("q̇ block")) });
        }
    }

    /// Whether variable `i` is fixed by its bounds.
    pub(crate) fn is_fixed(&self, i: usize) -> bool {
        self.x_lo[i] == self.x_hi[i]
    }

    /// The index of clearance configuration `q` in [`Rows::clear_points`]
    /// (added if new; the key compares the coefficients' bits).
    pub(crate) fn clearance_point(&mut self, q: &Combo) -> usize {
        let key: Vec<(usize, u64)> = q.terms.iter().map(|&(o, c)| (o, c.to_bits())).collect();
        if let Some(&i) = self.clear_point_index.get(&key) {
            return i;
        }
        self.clear_points.push(q.clone());
        self.clear_point_index.insert(key, self.clear_points.len() - 1);
        self.clear_points.len() - 1
    }
}
