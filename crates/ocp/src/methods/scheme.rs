//! The interface every transcription method implements.

use horizon_arm::{Arm, Joints};

use crate::assembly::Rows;
use crate::layout::{Combo, Layout};
use crate::problem::Ocp;

/// One transcription method: how it lays out the variables and builds its
/// rows, and its interpolant between the nodes (which the clearance checks,
/// the report and the warm starts evaluate).
pub(crate) trait Scheme: Sync {
    /// Smallest number of nodes the method accepts.
    fn min_nodes(&self) -> usize {
        2
    }

    /// The layout and rows of `ocp` on `nodes` nodes, without clearance rows.
    fn build(&self, ocp: &Ocp, nodes: usize) -> (Layout, Rows);

    /// (Re)sets the variable bounds from `ocp`: limits, start, given goal parts.
    fn set_bounds(&self, rows: &mut Rows, layout: &Layout, ocp: &Ocp) {
        rows.set_collocation_bounds(layout, ocp);
    }

    /// q at fraction s ∈ [0, 1] of interval k, as a combination of blocks.
    fn q_combo(&self, layout: &Layout, k: usize, s: f64) -> Combo;

    /// (q, q̇, τ) at fraction s of interval k of the trajectory x.
    fn interpolate(&self, layout: &Layout, x: &[f64], k: usize, s: f64) -> (Joints, Joints, Joints);

    /// q alone of [`Scheme::interpolate`], bitwise the same.
    fn interpolate_q(&self, layout: &Layout, x: &[f64], k: usize, s: f64) -> Joints {
        self.interpolate(layout, x, k, s).0
    }

    /// Node states (t, q, q̇, τ) of x: collocation methods read their blocks.
    fn node_states(&self, layout: &Layout, _rows: &Rows, _arm: &Arm, x: &[f64]) -> Vec<(f64, Joints, Joints, Joints)> {
        (0..layout.num_nodes())
            .map(|k| {
                let p = layout.node(k);
                (p.t, joints(layout, x, p.q), joints(layout, x, p.qd.unwrap()), joints(layout, x, p.tau.unwrap()))
            })
            .collect()
    }
}

/// The block of x at offset `o` as a joint vector.
pub(crate) fn joints(layout: &Layout, x: &[f64], o: usize) -> Joints {
    let n = layout.n;
    let mut v = Joints::zeros();
    v.as_mut_slice()[..n].copy_from_slice(&x[o..o + n]);
    v
}
