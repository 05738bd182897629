//! Primal-dual iterate storage (all vectors preallocated).

/// One primal-dual point of the internal (scaled, slack-augmented) problem
/// — also used to store search directions.
///
/// * `x` variables, `zl`/`zu` their bound multipliers;
/// * `s` constraint slacks (`g(x) − s − p + n = 0`), `vl`/`vu` their bound
///   multipliers (equality rows keep `s` fixed at the bound);
/// * `lam` constraint multipliers;
/// * `p`, `nn` elastic variables (elastic rows, or all rows during
///   restoration), `zp`, `zn` their multipliers.
#[derive(Clone, Debug)]
pub(crate) struct Iterate {
    pub x: Vec<f64>,
    pub zl: Vec<f64>,
    pub zu: Vec<f64>,
    pub s: Vec<f64>,
    pub vl: Vec<f64>,
    pub vu: Vec<f64>,
    pub lam: Vec<f64>,
    pub p: Vec<f64>,
    pub nn: Vec<f64>,
    pub zp: Vec<f64>,
    pub zn: Vec<f64>,
}

impl Iterate {
    pub fn new(n: usize, m: usize) -> Self {
        Self {
            x: vec![0.0; n],
            zl: vec![0.0; n],
            zu: vec![0.0; n],
            s: vec![0.0; m],
            vl: vec![0.0; m],
            vu: vec![0.0; m],
            lam: vec![0.0; m],
            p: vec![0.0; m],
            nn: vec![0.0; m],
            zp: vec![0.0; m],
            zn: vec![0.0; m],
        }
    }
}

/// `y = a + alpha * d`, element-wise.
#[inline]
pub(crate) fn axpy_into(y: &mut [f64], a: &[f64], alpha: f64, d: &[f64]) {
    for ((y, a), d) in y.iter_mut().zip(a).zip(d) {
        *y = a + alpha * d;
    }
}

/// Max-norm.
#[inline]
pub(crate) fn norm_inf(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |a, x| a.max(x.abs()))
}
