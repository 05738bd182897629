//! Cubic Hermite interpolation on one interval: the one implementation that
//! the Hermite-Simpson transcription, the controller's reference and the
//! tests share.
//!
//! On an interval of length h from node a to node b at fraction s ∈ [0, 1],
//! q(s) = c₀ q_a + c₁ h q̇_a + c₂ q_b + c₃ h q̇_b with c = [`basis`]`(s)`; the
//! derivatives with respect to s are [`basis_d1`] and [`basis_d2`] (divide
//! by h and h² for time derivatives).

/// The four cubic Hermite basis functions h₀₀, h₁₀, h₀₁, h₁₁ at `s`.
#[inline]
pub fn basis(s: f64) -> [f64; 4] {
    let (s2, s3) = (s * s, s * s * s);
    [2.0 * s3 - 3.0 * s2 + 1.0, s3 - 2.0 * s2 + s, -2.0 * s3 + 3.0 * s2, s3 - s2]
}

/// First derivatives of [`basis`] with respect to `s`.
#[inline]
pub fn basis_d1(s: f64) -> [f64; 4] {
    let s2 = s * s;
    [6.0 * s2 - 6.0 * s, 3.0 * s2 - 4.0 * s + 1.0, -6.0 * s2 + 6.0 * s, 3.0 * s2 - 2.0 * s]
}

/// Second derivatives of [`basis`] with respect to `s`.
#[inline]
pub fn basis_d2(s: f64) -> [f64; 4] {
    [12.0 * s - 6.0, 6.0 * s - 4.0, -12.0 * s + 6.0, 6.0 * s - 2.0]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// With exact slopes the interpolant reproduces a cubic and its
    /// derivatives on the interval.
    #[test]
    fn reproduces_a_cubic() {
        let (t0, h) = (0.3, 0.7);
        let f = |t: f64| 2.0 * t * t * t - t * t + 0.5 * t - 1.0;
        let df = |t: f64| 6.0 * t * t - 2.0 * t + 0.5;
        let ddf = |t: f64| 12.0 * t - 2.0;
        let p = [f(t0), h * df(t0), f(t0 + h), h * df(t0 + h)];
        for i in 0..=10 {
            let s = i as f64 / 10.0;
            let t = t0 + s * h;
            let dot = |c: [f64; 4]| c.iter().zip(p).map(|(c, p)| c * p).sum::<f64>();
            assert!((dot(basis(s)) - f(t)).abs() < 1e-12, "q at {s}");
            assert!((dot(basis_d1(s)) / h - df(t)).abs() < 1e-11, "q̇ at {s}");
            assert!((dot(basis_d2(s)) / (h * h) - ddf(t)).abs() < 1e-10, "q̈ at {s}");
        }
    }
}
