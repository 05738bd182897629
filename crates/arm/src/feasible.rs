//! The torque within the arm's limits whose acceleration is nearest to a
//! wanted one, in the kinetic-energy metric: what the controller's laws and
//! brake and the drive's own brake apply when their torque is beyond the
//! limits.

use crate::{Arm, JointMatrix, Joints, MAX_LINKS};

impl Arm {
    /// The torque within the limits whose acceleration is nearest to `qdd`
    /// in the arm's kinetic-energy metric: τ minimising
    /// ‖q̈(τ) − q̈*‖²_M = (τ − τ*)ᵀ M⁻¹ (τ − τ*), τ* = M q̈* + b, over the
    /// torque box. τ* itself when it is within the limits. Otherwise the
    /// joints at a limit apply it and every other joint still gets exactly
    /// its q̈*_i, the coupling of the limited ones accounted for (a small
    /// active-set loop). Clipping τ* joint by joint instead (the Euclidean
    /// projection) drops the coupling torques the others relied on: a braking
    /// arm in a vertical plane whose shoulder saturates then folds and speeds
    /// up (from 2 rad/s to 12 rad/s on a 6-link arm, tests/gravity_hold.rs).
    /// Stack only. Also says whether τ* was beyond the limits. The
    /// controller's laws and brake and the drive's own brake (the plant) use it.
    pub fn feasible_torque(&self, m: &JointMatrix, b: &Joints, qdd: &Joints) -> (Joints, bool) {
        let n = self.n();
        let (lo, hi) = self.torque_limits();
        let target = m * qdd + b;
        // Which joints sit at a limit: 0 free, +1 at hi, −1 at lo.
        let mut at = [0i8; MAX_LINKS];
        for i in 0..n {
            at[i] = if target[i] > hi[i] {
                1
            } else if target[i] < lo[i] {
                -1
            } else {
                0
            };
        }
        if at[..n].iter().all(|&a| a == 0) {
            return (target, false);
        }
        let mut tau = target;
        for _ in 0..4 * n {
            // Limited joints A apply their limit, free joints F get q̈*:
            // M_AA q̈_A = τ_A − b_A − M_AF q̈*_F, then τ_F = b_F + M_F· q̈.
            let mut acc = *qdd;
            let mut maa = JointMatrix::identity();
            let mut rhs = Joints::zeros();
            for i in (0..n).filter(|&i| at[i] != 0) {
                rhs[i] = if at[i] > 0 { hi[i] } else { lo[i] } - b[i];
                for j in 0..n {
                    if at[j] != 0 {
                        maa[(i, j)] = m[(i, j)];
                    } else {
                        rhs[i] -= m[(i, j)] * qdd[j];
                    }
                }
            }
            let Some(ch) = maa.cholesky() else { break };
            let qa = ch.solve(&rhs);
            for i in (0..n).filter(|&i| at[i] != 0) {
                acc[i] = qa[i];
            }
            let t = m * acc + b;
            for i in 0..n {
                tau[i] = if at[i] > 0 {
                    hi[i]
                } else if at[i] < 0 {
                    lo[i]
                } else {
                    t[i]
                };
            }
            // A free joint beyond its limit joins A; else a limited joint
            // whose acceleration error says it would rather move off its
            // limit (the KKT sign) leaves A; else done.
            let mut changed = false;
            for i in 0..n {
                if at[i] == 0 && (tau[i] > hi[i] || tau[i] < lo[i]) {
                    at[i] = if tau[i] > hi[i] { 1 } else { -1 };
                    changed = true;
                }
            }
            if !changed {
                let mut worst = (0.0, n);
                for i in (0..n).filter(|&i| at[i] != 0) {
                    let wrong = f64::from(at[i]) * (acc[i] - qdd[i]);
                    if wrong > worst.0 + 1e-9 {
                        worst = (wrong, i);
                    }
                }
                if worst.1 == n {
                    break;
                }
                at[worst.1] = 0;
            }
        }
        (tau, true)
    }
}
