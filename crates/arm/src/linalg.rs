//! Small dense linear algebra on the active n×n block of stack matrices.
//! (nalgebra's fixed-size Cholesky would factor the full MAX_LINKS block.)

use crate::{JointMatrix, Joints};

/// In-place Cholesky factor L (lower) of the leading n×n block of `a`.
/// Returns false if the block is not positive definite.
pub(crate) fn cholesky(a: &mut JointMatrix, n: usize) -> bool {
    for j in 0..n {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= a[(j, k)] * a[(j, k)];
        }
        // Written so that a NaN pivot also fails.
        #[allow(clippy::neg_cmp_op_on_partial_ord)]
        if !(d > 0.0) {
            return false;
        }
        let d = d.sqrt();
        a[(j, j)] = d;
        for i in j + 1..n {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= a[(i, k)] * a[(j, k)];
            }
            a[(i, j)] = s / d;
        }
    }
    true
}

/// Solves L Lᵀ x = b in place, with L from [`cholesky`].
pub(crate) fn cholesky_solve(l: &JointMatrix, n: usize, b: &mut Joints) {
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[(i, k)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= l[(k, i)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
}
