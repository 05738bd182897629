//! The four transcription methods, each in its own file behind one trait (`Scheme`),
//! and the one place that picks a method's implementation (`scheme`).
//!
//! * **Trapezoidal** ([`trapezoidal`]): nodes carry (q, q̇, q̈, τ); rows
//!   ID(q_k, q̇_k, q̈_k) = τ_k and the trapezoidal defects of (q, q̇) with
//!   derivative (q̇, q̈); trapezoidal cost quadrature.
//! * **Hermite-Simpson, separated** ([`hermite_simpson`]): nodes *and*
//!   interval midpoints carry (q, q̇, q̈, τ) (the midpoint control is free);
//!   Simpson and Hermite rows per interval; Simpson cost quadrature.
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
//! `nodes` is the number of grid points including both ends (PSOPT's and the
//! thesis's convention): N nodes = N − 1 intervals of h = T/(N−1) (LGL: N
//! Legendre-Gauss-Lobatto points).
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
//! The methods build the shared row assembly's `Rows`; nothing here evaluates them.

pub mod dmoc;
pub mod hermite_simpson;
pub mod lgl;
mod scheme;
pub mod trapezoidal;

use horizon_arm::Joints;
use horizon_scenario::Method;

pub(crate) use scheme::Scheme;

use crate::layout::{Combo, Layout};

/// The implementation of `method`: the one match on the method.
pub(crate) fn scheme(method: Method) -> &'static dyn Scheme {
    match method {
        Method::Trapezoidal => &trapezoidal::Trapezoidal,
        Method::HermiteSimpson => &hermite_simpson::HermiteSimpson,
        Method::Lgl => &lgl::Lgl,
        Method::Dmoc => &dmoc::Dmoc,
    }
}

/// Smallest number of nodes a method accepts.
pub fn min_nodes(method: Method) -> usize {
    scheme(method).min_nodes()
}

/// A method's interpolant over a layout: the trajectory of a solution
/// between (and at) the nodes.
#[derive(Clone, Copy)]
pub(crate) struct Interpolant<'a> {
    /// The method.
    pub scheme: &'static dyn Scheme,
    /// Its variable layout.
    pub layout: &'a Layout,
}

impl Interpolant<'_> {
    /// Number of intervals between nodes.
    pub(crate) fn num_intervals(&self) -> usize {
        self.layout.num_nodes() - 1
    }
    /// Start and end time of interval k.
    pub(crate) fn interval_span(&self, k: usize) -> (f64, f64) {
        (self.layout.node(k).t, self.layout.node(k + 1).t)
    }
    /// q at fraction s of interval k as a combination of blocks.
    pub(crate) fn q_combo(&self, k: usize, s: f64) -> Combo {
        self.scheme.q_combo(self.layout, k, s)
    }
    /// (q, q̇, τ) at fraction s of interval k.
    pub(crate) fn interpolate(&self, x: &[f64], k: usize, s: f64) -> (Joints, Joints, Joints) {
        self.scheme.interpolate(self.layout, x, k, s)
    }
    /// q at fraction s of interval k.
    pub(crate) fn interpolate_q(&self, x: &[f64], k: usize, s: f64) -> Joints {
        self.scheme.interpolate_q(self.layout, x, k, s)
    }
    /// The interval containing problem time t and the fraction within it.
    pub(crate) fn locate(&self, t: f64) -> (usize, f64) {
        let m = self.num_intervals();
        let mut k = 0;
        while k + 1 < m && t >= self.layout.node(k + 1).t {
            k += 1;
        }
        let (t0, t1) = self.interval_span(k);
        (k, ((t - t0) / (t1 - t0)).clamp(0.0, 1.0))
    }
}
