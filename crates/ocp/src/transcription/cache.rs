//! Kinematics shared between the evaluations at one x: the solver asks for
//! the constraints, Jacobian and Hessian (and f, ∇f) at the same point in
//! turn, and each would recompute the frames of every check point and cost
//! point and the sin/cos of every ID row. The keys compare x bitwise, so a
//! cached value is exactly what an uncached evaluation gives.

use horizon_arm::kinematics::frames_into;
use horizon_arm::MAX_LINKS;

use super::Transcription;

impl Transcription {
    /// Frames of every clearance configuration at x (one `sin_cos` per link
    /// and configuration, shared by the rows at it), and the ID rows' sin/cos.
    /// The key compares bits: a −0 / +0 change recomputes (the cached values
    /// are then exactly what an uncached evaluation gives).
    #[inline]
    pub(super) fn refresh_frames(&mut self, x: &[f64]) {
        if self.clear_frames_x.len() == x.len()
            && self.clear_frames_x.iter().zip(x).all(|(a, b)| a.to_bits() == b.to_bits())
        {
            return;
        }
        let n = self.n();
        let mut y = [0.0; MAX_LINKS];
        for (p, f) in self.rows.clear_points.iter().zip(self.clear_frames.iter_mut()) {
            p.eval(x, n, &mut y);
            frames_into(&self.arm, &y[..n], f);
        }
        for (r, t) in self.rows.id.iter().zip(self.id_trig.iter_mut()) {
            *t = self.id_kernel.trig(&x[r.q..r.q + n]);
        }
        // Allocates once (the first call, at build time), then copies.
        self.clear_frames_x.clear();
        self.clear_frames_x.extend_from_slice(x);
    }

    /// Frames of every tracking cost point at x (cached on x, bitwise):
    /// `frames_into` computes exactly what `frames` does for these entries.
    #[inline]
    pub(super) fn refresh_cost_frames(&mut self, x: &[f64]) {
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
        for (p, f) in self.rows.cost.iter().zip(self.cost_frames.iter_mut()) {
            if p.r.is_some() {
                p.q.eval(x, n, &mut y);
                frames_into(&self.arm, &y[..n], f);
            }
        }
        // Allocates once (the first call, in `finalize`), then copies.
        self.cost_frames_x.clear();
        self.cost_frames_x.extend_from_slice(x);
    }
}
