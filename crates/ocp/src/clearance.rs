//! Clearance constraints at the nodes and between them.
//!
//! A row h_L(q(t), o_j(t)) >= 0 is imposed at every node and at check points
//! inside every interval, with q(t) the method's own interpolant (so each row
//! is a fixed linear combination of variable blocks, see
//! [`Transcription::q_combo`]).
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
//! which the margin absorbs instead of a further round (S1 trapezoidal /
//! Hermite-Simpson and S2 trapezoidal: 4 → 3 rounds; objective unchanged to
//! 5 digits). Node rows keep h ≥ 0; `Fixed` and `NodesOnly` use no margin.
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

use horizon_arm::{Arm, Joints, MAX_LINKS};

use crate::problem::Ocp;
use crate::transcription::{ClearanceRow, Transcription};

/// Where clearance is imposed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ClearanceMode {
    /// At the nodes only (the thesis).
    NodesOnly,
    /// At the nodes and this many evenly spaced points per interval.
    Fixed(usize),
    /// At the nodes and a sweep-adaptive number of points per interval, with refinement.
    Adaptive,
}

/// Clearance settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClearanceOptions {
    pub mode: ClearanceMode,
    /// κ: the largest sweep between two checks, as a fraction of the semi-minor axis.
    pub sweep_fraction: f64,
    /// Fewest extra points per interval in adaptive mode.
    pub min_points: usize,
    /// Most extra points per interval (adaptive counts and refinement).
    pub max_points: usize,
    /// Refinement rounds after the first solve (0: none). Also used by `Fixed`.
    pub refine_rounds: usize,
    /// Samples per interval of the dense check (report and refinement).
    pub dense_samples: usize,
    /// Dense-check clearance below −`tolerance` triggers a refinement point.
    pub tolerance: f64,
    /// Adaptive mode: solve the nodes-only problem first and place the check
    /// points from its solution (a homotopy: the first solve is not pushed to
    /// one side of an obstacle by check points of the straight-line guess).
    pub nodes_first: bool,
    /// Adaptive mode: the rows at check points between nodes require
    /// h ≥ `check_margin` instead of h ≥ 0 (the node rows keep 0). Between
    /// two touching checks the interpolant dips by ~h''·g²/8; a margin a
    /// little above `tolerance` absorbs the last few-µ dips that would
    /// otherwise cost one more refinement round (a new transcription,
    /// symbolic analysis and warm solve) — see [`crate::solve`]. The
    /// objective moves by about Σλ·margin (S1–S6: below 1e-5).
    pub check_margin: f64,
    /// Adaptive mode with `nodes_first`: the nodes-only stage stops at its
    /// central point when the trajectory there already passes through an
    /// obstacle, and the first refinement round starts from that point
    /// (which is where it would start from anyway); see [`crate::solve`].
    pub homotopy_pause: bool,
}

impl Default for ClearanceOptions {
    fn default() -> Self {
        ClearanceOptions {
            mode: ClearanceMode::Adaptive,
            sweep_fraction: 0.25,
            min_points: 1,
            max_points: 24,
            refine_rounds: 4,
            dense_samples: 64,
            tolerance: 1e-6,
            nodes_first: true,
            check_margin: 1e-5,
            homotopy_pause: true,
        }
    }
}

/// Check-point fractions s ∈ (0, 1) per interval (sorted).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct CheckPlan {
    pub fractions: Vec<Vec<f64>>,
}

impl CheckPlan {
    /// No check points between nodes.
    pub fn nodes_only(intervals: usize) -> Self {
        CheckPlan { fractions: vec![Vec::new(); intervals] }
    }
    /// `m` evenly spaced points in every interval.
    pub fn uniform(intervals: usize, m: usize) -> Self {
        CheckPlan { fractions: vec![even(m); intervals] }
    }
    /// Total number of check points.
    pub fn total(&self) -> usize {
        self.fractions.iter().map(Vec::len).sum()
    }
    /// Raises interval k to at least m evenly spaced points (keeping extra
    /// refinement points); returns whether anything changed.
    pub fn ensure(&mut self, k: usize, m: usize) -> bool {
        let cur = &mut self.fractions[k];
        let even_now = cur.len();
        if m <= even_now {
            return false;
        }
        let mut v = even(m);
        // Keep points not close to the new even grid.
        for &s in cur.iter() {
            if v.iter().all(|&e| (e - s).abs() > 0.25 / (m + 1) as f64) {
                v.push(s);
            }
        }
        v.sort_by(|a, b| a.partial_cmp(b).unwrap());
        *cur = v;
        true
    }
    /// Adds the point s to interval k unless one is already within `eps`.
    pub fn add(&mut self, k: usize, s: f64, eps: f64) -> bool {
        let cur = &mut self.fractions[k];
        if cur.iter().any(|&e| (e - s).abs() < eps) || s <= 0.0 || s >= 1.0 {
            return false;
        }
        cur.push(s);
        cur.sort_by(|a, b| a.partial_cmp(b).unwrap());
        true
    }
}

fn even(m: usize) -> Vec<f64> {
    (1..=m).map(|j| j as f64 / (m + 1) as f64).collect()
}

/// Whether link L can touch obstacle j at some time in [t0, t1] (problem time).
pub fn link_active(ocp: &Ocp, link: usize, j: usize, t0: f64, t1: f64) -> bool {
    let pts = ocp.obstacle_polyline(j, t0, t1);
    let r = ocp.obstacles[j].radius;
    pts.windows(2).any(|w| ocp.arm.link_can_reach_segment(link, w[0], w[1], r))
}

/// Adds the clearance rows of `plan` (and of the nodes) to `tr`.
pub(crate) fn add_rows(tr: &mut Transcription, ocp: &Ocp, plan: &CheckPlan, nodes: bool) {
    let n = ocp.n();
    let count = tr.layout.num_nodes();
    let intervals = count - 1;
    tr.goal_shape = (ocp.goal.q.is_some(), ocp.goal.qd.is_some());
    tr.num_obstacles = ocp.obstacles.len();
    // With `all_links`, passive links keep their rows too.
    let all = tr.all_links;
    let active = |link: usize, j: usize, t0: f64, t1: f64| all || link_active(ocp, link, j, t0, t1);
    for j in 0..ocp.obstacles.len() {
        for link in 0..n {
            for k in 0..intervals {
                let (t0, t1) = tr.interval_span(k);
                if active(link, j, t0, t1) {
                    tr.active.push((link, j, k));
                }
            }
        }
    }
    for j in 0..ocp.obstacles.len() {
        for link in 0..n {
            // Nodes.
            if nodes {
                for i in 0..count {
                    let t = tr.layout.node(i).t;
                    let (ta, tb) = if i == 0 { (t, tr.interval_span(0).1) } else { (tr.interval_span(i - 1).0, t) };
                    if !active(link, j, ta.min(t), tb.max(t)) {
                        continue;
                    }
                    let q = crate::layout::Combo::block(tr.layout.node(i).q);
                    push_row(tr, ocp, q, link, j, t, i.min(intervals - 1), true);
                }
            }
            // Between nodes.
            for k in 0..intervals {
                let (t0, t1) = tr.interval_span(k);
                if plan.fractions[k].is_empty() || !active(link, j, t0, t1) {
                    continue;
                }
                for &s in &plan.fractions[k] {
                    let q = tr.q_combo(k, s);
                    push_row(tr, ocp, q, link, j, t0 + s * (t1 - t0), k, false);
                }
            }
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn push_row(
    tr: &mut Transcription,
    ocp: &Ocp,
    q: crate::layout::Combo,
    link: usize,
    j: usize,
    t: f64,
    interval: usize,
    at_node: bool,
) {
    // Drop rows whose relevant variables are all fixed.
    let all_fixed = q.terms.iter().all(|&(o, _)| (0..=link).all(|i| tr.is_fixed(o + i)));
    if all_fixed {
        return;
    }
    let row = tr.add_rows(1, 0.0, f64::INFINITY);
    let point = tr.clearance_point(&q);
    tr.clearance.push(ClearanceRow {
        row,
        q,
        point,
        link,
        obstacle: ocp.obstacle_at(j, t),
        obstacle_index: j,
        t,
        interval,
        at_node,
    });
}

/// R_{i,L}: a bound on the distance from joint i to any point of link L's ellipse.
fn reach_bound(arm: &Arm, i: usize, link: usize, radius: f64) -> f64 {
    let e = arm.link(link).ellipse;
    let mut d = 0.0;
    for m in i..link {
        d += arm.link(m).length;
    }
    d + e.center.abs() + e.a.max(e.b) + radius
}

/// Adaptive check-point counts per interval from the trajectory x (its
/// interpolant on `tr`): the largest over active (link, obstacle) pairs.
pub(crate) fn adaptive_counts(tr: &Transcription, ocp: &Ocp, x: &[f64], opts: &ClearanceOptions) -> Vec<usize> {
    let n = ocp.n();
    let intervals = tr.num_intervals();
    let sub = 16;
    let mut out = vec![0; intervals];
    for (k, o) in out.iter_mut().enumerate() {
        let (t0, t1) = tr.interval_span(k);
        let mut tv = [0.0; MAX_LINKS];
        let mut prev = tr.interpolate_q(x, k, 0.0);
        for s in 1..=sub {
            let q = tr.interpolate_q(x, k, s as f64 / sub as f64);
            for i in 0..n {
                tv[i] += (q[i] - prev[i]).abs();
            }
            prev = q;
        }
        let mut m_max = 0;
        for j in 0..ocp.obstacles.len() {
            let pts = ocp.obstacle_polyline(j, t0, t1);
            let travel: f64 = pts.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
            let r = ocp.obstacles[j].radius;
            for link in 0..n {
                if !link_active(ocp, link, j, t0, t1) {
                    continue;
                }
                let sweep: f64 = (0..=link).map(|i| reach_bound(&ocp.arm, i, link, r) * tv[i]).sum::<f64>() + travel;
                let b = ocp.arm.link(link).ellipse.b + r;
                let m = (sweep / (opts.sweep_fraction * b)).ceil() as usize;
                let m = m.saturating_sub(1).clamp(opts.min_points, opts.max_points);
                m_max = m_max.max(m);
            }
        }
        *o = m_max;
    }
    out
}

/// Minimum clearance over all links and obstacles for configuration q at time t.
/// No allocation: the obstacles are taken one at a time (the dense check
/// calls this thousands of times per refinement round).
pub fn min_clearance(arm: &Arm, ocp: &Ocp, q: &Joints, t: f64) -> f64 {
    (0..ocp.obstacles.len())
        .map(|j| arm.clearance(q, std::slice::from_ref(&ocp.obstacle_at(j, t))).value)
        .fold(f64::INFINITY, f64::min)
}

/// [`min_clearance`] of q at problem time t, bitwise: the same link
/// clearances compared the same way (`Arm::clearance`'s strict `<` from +∞
/// per obstacle, then `f64::min` over obstacles), but the frames of q are
/// computed once into `fr` (`frames_into`, the same values as `frames`)
/// instead of once per obstacle into a fresh, zero-filled `Frames`: the
/// dense check evaluates this at (samples + 1) points per interval.
fn sample_clearance(ocp: &Ocp, q: &Joints, t: f64, fr: &mut horizon_arm::kinematics::Frames<f64>) -> f64 {
    let arm = &ocp.arm;
    let n = arm.n();
    horizon_arm::kinematics::frames_into(arm, &q.as_slice()[..n], fr);
    let mut out = f64::INFINITY;
    for j in 0..ocp.obstacles.len() {
        let o = ocp.obstacle_at(j, t);
        let mut best = f64::INFINITY;
        for link in 0..n {
            let h = horizon_arm::clearance::link_clearance_generic(arm, fr, link, &o);
            if h < best {
                best = h;
            }
        }
        out = out.min(best);
    }
    out
}

/// Dense check of the interpolant: per interval, the local minima of the
/// clearance below −`tol` as (interval, fraction, value), refined by golden
/// section; and the overall minimum.
pub(crate) fn dense_violations(
    tr: &Transcription,
    ocp: &Ocp,
    x: &[f64],
    samples: usize,
    tol: f64,
) -> (Vec<(usize, f64, f64)>, f64) {
    let intervals = tr.num_intervals();
    let mut out = Vec::new();
    let mut overall = f64::INFINITY;
    // One frames buffer for all samples (see `sample_clearance`).
    let mut fr = horizon_arm::kinematics::frames(&ocp.arm, &[0.0; MAX_LINKS][..ocp.arm.n()]);
    let mut h_at = |k: usize, s: f64| {
        let (t0, t1) = tr.interval_span(k);
        let q = tr.interpolate_q(x, k, s);
        sample_clearance(ocp, &q, t0 + s * (t1 - t0), &mut fr)
    };
    // One sample buffer for the whole check (this runs after every
    // refinement round: no allocation per sample).
    let mut vals = Vec::with_capacity(samples + 1);
    for k in 0..intervals {
        vals.clear();
        vals.extend((0..=samples).map(|j| h_at(k, j as f64 / samples as f64)));
        for (j, &v) in vals.iter().enumerate() {
            overall = overall.min(v);
            let left = if j > 0 { vals[j - 1] } else { f64::INFINITY };
            let right = if j < samples { vals[j + 1] } else { f64::INFINITY };
            if v < -tol && v <= left && v <= right && j > 0 && j < samples {
                // Golden-section refine on [s_{j−1}, s_{j+1}].
                let (mut a, mut b) = ((j - 1) as f64 / samples as f64, (j + 1) as f64 / samples as f64);
                let g = 0.5 * (5f64.sqrt() - 1.0);
                let mut c = b - g * (b - a);
                let mut d = a + g * (b - a);
                let (mut fc, mut fd) = (h_at(k, c), h_at(k, d));
                for _ in 0..30 {
                    if fc < fd {
                        b = d;
                        d = c;
                        fd = fc;
                        c = b - g * (b - a);
                        fc = h_at(k, c);
                    } else {
                        a = c;
                        c = d;
                        fc = fd;
                        d = a + g * (b - a);
                        fd = h_at(k, d);
                    }
                }
                let s = 0.5 * (a + b);
                let v = h_at(k, s).min(v);
                overall = overall.min(v);
                out.push((k, s, v));
            }
        }
    }
    (out, overall)
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;
    use std::sync::atomic::AtomicBool;

    use horizon_arm::{ArmState, Point};
    use horizon_nlp::{Settings, Solver, Start};
    use horizon_scenario::{Goal, Method, MovingObstacle};

    use super::*;
    use crate::{guess, transcribe_with, GoalPenalty, OcpError, TranscribeOptions};

    fn arm() -> Arm {
        Arm::thesis_two_link(0.0)
    }

    fn ocp(obstacles: &[(f64, f64)]) -> Ocp {
        let mut start = ArmState::default();
        start.q[1] = PI / 3.0;
        let mut goal = Joints::zeros();
        goal[0] = PI / 4.0;
        goal[1] = PI / 4.0;
        Ocp::from_parts(
            arm(),
            start,
            Goal::default(),
            Some(GoalPenalty::soft(goal, Joints::zeros(), 50.0, 200.0, 10.0)),
            1.0,
            0.0,
            None,
            obstacles
                .iter()
                .map(|&(x, y)| MovingObstacle { at: Point::new(x, y), radius: 0.0, path: Vec::new() })
                .collect(),
            0.0,
            0.6,
        )
    }

    /// The dense check's q-only interpolation is bitwise the full one's q.
    #[test]
    fn interpolate_q_is_interpolate_s_q() {
        let o = ocp(&[(0.5, 0.5)]);
        for method in Method::ALL {
            let tr = transcribe_with(&o, method, 8, &CheckPlan::nodes_only(7), TranscribeOptions::default()).unwrap();
            let x: Vec<f64> = (0..tr.x_lo.len()).map(|i| (i as f64 * 0.37).sin()).collect();
            for k in 0..tr.num_intervals() {
                for s in [0.0, 0.13, 0.5, 0.871, 1.0] {
                    let full = tr.interpolate(&x, k, s).0;
                    let q = tr.interpolate_q(&x, k, s);
                    for i in 0..o.n() {
                        assert_eq!(q[i].to_bits(), full[i].to_bits(), "{method:?} k={k} s={s} joint {i}");
                    }
                }
            }
        }
    }

    /// Adaptive mode puts `check_margin` on the rows between nodes only;
    /// `Fixed` (the baseline's constraint set) keeps h >= 0 everywhere.
    #[test]
    fn check_margin_on_rows_between_nodes() {
        let o = ocp(&[(0.0, 0.5)]);
        let plan = CheckPlan::uniform(7, 2);
        let mut opts = crate::SolveOptions { nodes: 8, ..Default::default() };
        let tr = crate::solve::transcribe_plan(&o, &opts, &plan).unwrap();
        assert!(tr.clearance.iter().any(|c| c.at_node) && tr.clearance.iter().any(|c| !c.at_node));
        for c in &tr.clearance {
            let want = if c.at_node { 0.0 } else { opts.clearance.check_margin };
            assert_eq!(tr.g_lo[c.row], want);
        }
        assert!(opts.clearance.check_margin > 0.0);
        opts.clearance.mode = ClearanceMode::Fixed(2);
        let tr = crate::solve::transcribe_plan(&o, &opts, &plan).unwrap();
        assert!(tr.clearance.iter().all(|c| tr.g_lo[c.row] == 0.0));
    }

    /// Rows for every link keep the structure fixed when an obstacle comes into
    /// reach of a passive link, and do not change the optimum.
    #[test]
    fn all_links_keeps_structure_and_optimum() {
        let (nodes, checks) = (8, 2);
        let plan = CheckPlan::uniform(nodes - 1, checks);
        // (0, 0.5): out of reach of link 1 (its ellipse reaches 0.417 m), in reach of link 2.
        let far = ocp(&[(0.0, 0.5)]);
        assert!(
            !far.arm.link_can_reach(0, &far.obstacle_at(0, 0.0)) && far.arm.link_can_reach(1, &far.obstacle_at(0, 0.0))
        );
        let opts = |all_links| TranscribeOptions { node_rows: true, all_links };
        let mut some = transcribe_with(&far, Method::Trapezoidal, nodes, &plan, opts(false)).unwrap();
        let mut all = transcribe_with(&far, Method::Trapezoidal, nodes, &plan, opts(true)).unwrap();
        // Per link: every node but the (fixed) start, and the check points.
        let per_link = (nodes - 1) + (nodes - 1) * checks;
        assert_eq!(some.clearance_rows(), per_link);
        assert!(some.clearance.iter().all(|c| c.link == 1));
        assert_eq!(all.clearance_rows(), 2 * per_link);
        assert!(all.all_links() && !some.all_links());

        // The same optimum.
        let cancel = AtomicBool::new(false);
        let solve = |tr: &mut Transcription| {
            let mut s = Solver::new(tr, Settings { tolerance: 1e-8, ..Default::default() }).unwrap();
            let info = s.solve(tr, &Start::Cold(&guess::straight_line(tr, &far)), &cancel);
            assert!(info.status.is_success(), "{:?}", info.status);
            (info.objective, s.solution().x.clone())
        };
        let (fa, xa) = solve(&mut some);
        let (fb, xb) = solve(&mut all);
        assert!((fa - fb).abs() <= 1e-6 * (1.0 + fa.abs()), "objective {fa} vs {fb}");
        let dx = xa.iter().zip(&xb).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(dx < 1e-4, "solutions differ by {dx}");

        // The obstacle moves into reach of link 1: only the all-links
        // transcription keeps its structure.
        let near = ocp(&[(0.0, 0.3)]);
        assert!(near.arm.link_can_reach(0, &near.obstacle_at(0, 0.0)));
        assert!(matches!(some.update(&near), Err(OcpError::StructureChanged(_))));
        all.update(&near).unwrap();
        assert!(all.clearance.iter().all(|c| c.obstacle.at == Point::new(0.0, 0.3)));
        // A different obstacle count is a structure change either way.
        assert!(matches!(all.update(&ocp(&[(0.0, 0.5), (0.4, 0.4)])), Err(OcpError::StructureChanged(_))));
    }

    /// Switching a cost term with a Hessian block on or off (here the path
    /// penalty, then the goal penalty as a whole) changes the Hessian's
    /// structure: `update` refuses it, and the Hessian still has one value
    /// per slot after an update it accepts.
    #[test]
    fn update_refuses_cost_terms_switched_on_or_off() {
        let base = ocp(&[(0.5, 0.5)]);
        let mut tr =
            transcribe_with(&base, Method::Trapezoidal, 8, &CheckPlan::nodes_only(7), TranscribeOptions::default())
                .unwrap();
        let mut no_path = base.clone();
        no_path.penalty.as_mut().unwrap().w_path = 0.0;
        assert!(matches!(tr.update(&no_path), Err(OcpError::StructureChanged(_))));
        let mut no_penalty = base.clone();
        no_penalty.penalty = None;
        assert!(matches!(tr.update(&no_penalty), Err(OcpError::StructureChanged(_))));
        // Another weight of the same terms is fine.
        let mut heavier = base.clone();
        heavier.penalty.as_mut().unwrap().w_path = 80.0;
        tr.update(&heavier).unwrap();
        let x: Vec<f64> = (0..tr.x_lo.len()).map(|i| 0.1 * (i as f64).cos()).collect();
        let lambda = vec![0.5; tr.g_lo.len()];
        let mut h = vec![0.0f64; tr.hessian_nnz()];
        horizon_nlp::NlpProblem::hessian_values(&mut tr, &x, 1.0, &lambda, &mut h);
        assert!(h.iter().all(|v| v.is_finite()));
    }
}
