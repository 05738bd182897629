//! The clearance rows: one row h_L(q, o_j(t)) >= 0 per node and check
//! point, for every link that can reach the obstacle in the interval (the
//! passive links of the module doc of [`crate::clearance`] get none).

use super::CheckPlan;
use crate::assembly::{ClearanceRow, Rows};
use crate::layout::Combo;
use crate::methods::Interpolant;
use crate::problem::Ocp;

/// Adds the clearance rows of `plan` (and of the nodes, if `nodes`) to
/// `tr`, on the interpolant `path`; with `all_links`, passive links keep
/// their rows too. Returns the (link, obstacle, interval) triples that have
/// rows (for the structure checks of [`crate::Transcription::update`]).
pub(crate) fn add_rows(
    tr: &mut Rows,
    path: Interpolant<'_>,
    ocp: &Ocp,
    plan: &CheckPlan,
    nodes: bool,
    all_links: bool,
) -> Vec<(usize, usize, usize)> {
    let n = ocp.n();
    let count = path.layout.num_nodes();
    let intervals = count - 1;
    let all = all_links;
    let active = |link: usize, j: usize, t0: f64, t1: f64| all || ocp.link_active(link, j, t0, t1);
    let mut out = Vec::new();
    for j in 0..ocp.obstacles.len() {
        for link in 0..n {
            for k in 0..intervals {
                let (t0, t1) = path.interval_span(k);
                if active(link, j, t0, t1) {
                    out.push((link, j, k));
                }
            }
        }
    }
    for j in 0..ocp.obstacles.len() {
        for link in 0..n {
            // Nodes.
            if nodes {
                for i in 0..count {
                    let t = path.layout.node(i).t;
                    let (ta, tb) = if i == 0 { (t, path.interval_span(0).1) } else { (path.interval_span(i - 1).0, t) };
                    if !active(link, j, ta.min(t), tb.max(t)) {
                        continue;
                    }
                    let q = Combo::block(path.layout.node(i).q);
                    push_row(tr, ocp, q, link, j, t, true);
                }
            }
            // Between nodes.
            for k in 0..intervals {
                let (t0, t1) = path.interval_span(k);
                if plan.fractions[k].is_empty() || !active(link, j, t0, t1) {
                    continue;
                }
                for &s in &plan.fractions[k] {
                    let q = path.q_combo(k, s);
                    push_row(tr, ocp, q, link, j, t0 + s * (t1 - t0), false);
                }
            }
        }
    }
    out
}

/// Appends the row of `link` against obstacle `j` at time t with q = `q`,
/// unless all its variables are fixed.
fn push_row(tr: &mut Rows, ocp: &Ocp, q: Combo, link: usize, j: usize, t: f64, at_node: bool) {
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
        at_node,
    });
}
