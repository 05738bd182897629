//! Kinematics shared between the evaluations at one x: the solver asks for
//! the constraints, Jacobian and Hessian (and f, ∇f) at the same point in
//! turn, and each would recompute the frames of every check point and cost
//! point and the sin/cos of every ID row. The keys compare x bitwise, so a
//! cached value is exactly what an uncached evaluation gives.

use horizon_arm::kinematics::{frames_into, Frames};
use horizon_arm::planar::Trig;
use horizon_arm::MAX_LINKS;

use super::Transcription;

/// The cached kinematics (allocated in `finalize`).
#[derive(Clone, Debug, Default)]
pub(super) struct Cache {
    /// Frames of every clearance configuration (`Rows::clear_points`) at
    /// `clear_frames_x`, shared by the rows at it.
    pub clear_frames: Vec<Frames<f64>>,
    /// The x of `clear_frames` and `id_trig` (bitwise; empty: none yet). The
    /// solver asks for the constraints, Jacobian and Hessian at the same x in
    /// turn.
    pub clear_frames_x: Vec<f64>,
    /// The link angles' sin/cos of every inverse-dynamics row's q at
    /// `clear_frames_x` (the ID value, Jacobian and Hessian each need them).
    pub id_trig: Vec<Trig>,
    /// Frames of every running-cost point's q at the x of `cost_frames_x`
    /// (bitwise; empty: none yet), for the tracking term: the solver asks for
    /// f at a trial point and then ∇f and the Hessian at the same point once
    /// it is accepted, and each would recompute the frames (`sin_cos` per
    /// link and point).
    pub cost_frames: Vec<Frames<f64>>,
    pub cost_frames_x: Vec<f64>,
    /// Whether any cost point has a tracking term (else the cache is idle).
    pub cost_tracking: bool,
}

impl Transcription {
    /// Frames of every clearance configuration at x (one `sin_cos` per link
    /// and configuration, shared by the rows at it), and the ID rows' sin/cos.
    /// The key compares bits: a −0 / +0 change recomputes (the cached values
    /// are then exactly what an uncached evaluation gives).
    #[inline]
    pub(super) fn refresh_frames(&mut self, x: &[f64]) {
        if self.cache.clear_frames_x.len() == x.len()
            && self.cache.clear_frames_x.iter().zip(x).all(|(a, b)| a.to_bits() == b.to_bits())
        {
            return;
        }
        let n = self.n();
        let mut y = [0.0; MAX_LINKS];
        for (p, f) in self.rows.clear_points.iter().zip(self.cache.clear_frames.iter_mut()) {
            p.eval(x, n, &mut y);
            frames_into(&self.arm, &y[..n], f);
        }
        for (r, t) in self.rows.id.iter().zip(self.cache.id_trig.iter_mut()) {
            *t = self.id_kernel.trig(&x[r.q..r.q + n]);
        }
        // Allocates once (the first call, at build time), then copies.
        self.cache.clear_frames_x.clear();
        self.cache.clear_frames_x.extend_from_slice(x);
    }

    /// Frames of every tracking cost point at x (cached on x, bitwise):
    /// `frames_into` computes exactly what `frames` does for these entries.
    #[inline]
    pub(super) fn refresh_cost_frames(&mut self, x: &[f64]) {
        if !self.cache.cost_tracking {
            return;
        }
        if self.cache.cost_frames_x.len() == x.len()
            && self.cache.cost_frames_x.iter().zip(x).all(|(a, b)| a.to_bits() == b.to_bits())
        {
            return;
        }
        let n = self.n();
        let mut y = [0.0; MAX_LINKS];
        for (p, f) in self.rows.cost.iter().zip(self.cache.cost_frames.iter_mut()) {
            if p.r.is_some() {
                p.q.eval(x, n, &mut y);
                frames_into(&self.arm, &y[..n], f);
            }
        }
        // Allocates once (the first call, in `finalize`), then copies.
        self.cache.cost_frames_x.clear();
        self.cache.cost_frames_x.extend_from_slice(x);
    }
}
