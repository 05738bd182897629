//! Problem evaluation with scaling, counters and timing (no allocation).

use std::time::{Duration, Instant};

use crate::solution::Evaluations;
use crate::NlpProblem;

/// Wraps calls into the problem: applies the objective scale `a` and the
/// constraint scales `d_i` (scaled problem: `a f(x)`, `d ∘ g(x)`), counts
/// calls and accumulates the time spent.
pub(crate) struct Evaluator {
    pub obj_scale: f64,
    pub con_scale: Vec<f64>,
    /// Row index of every Jacobian triplet.
    pub jac_rows: Vec<usize>,
    lam_buf: Vec<f64>,
    pub counts: Evaluations,
    pub time: Duration,
}

impl Evaluator {
    pub fn new(m: usize, jac: &[(usize, usize)]) -> Self {
        Self {
            obj_scale: 1.0,
            con_scale: vec![1.0; m],
            jac_rows: jac.iter().map(|&(r, _)| r).collect(),
            lam_buf: vec![0.0; m],
            counts: Evaluations::default(),
            time: Duration::ZERO,
        }
    }

    /// Zeroes the counters and the evaluation time (keeps the scaling).
    pub fn reset_counts(&mut self) {
        self.counts = Evaluations::default();
        self.time = Duration::ZERO;
    }

    /// Zeroes the counters and the time, and the scaling.
    pub fn reset(&mut self) {
        self.reset_counts();
        self.obj_scale = 1.0;
        self.con_scale.iter_mut().for_each(|d| *d = 1.0);
    }

    pub fn objective<P: NlpProblem + ?Sized>(&mut self, p: &mut P, x: &[f64]) -> f64 {
        let t = Instant::now();
        let f = p.objective(x) * self.obj_scale;
        self.counts.objective += 1;
        self.time += t.elapsed();
        f
    }

    pub fn gradient<P: NlpProblem + ?Sized>(&mut self, p: &mut P, x: &[f64], out: &mut [f64]) {
        let t = Instant::now();
        p.gradient(x, out);
        if self.obj_scale != 1.0 {
            out.iter_mut().for_each(|v| *v *= self.obj_scale);
        }
        self.counts.gradient += 1;
        self.time += t.elapsed();
    }

    pub fn constraints<P: NlpProblem + ?Sized>(&mut self, p: &mut P, x: &[f64], out: &mut [f64]) {
        if out.is_empty() {
            return;
        }
        let t = Instant::now();
        p.constraints(x, out);
        for (v, d) in out.iter_mut().zip(&self.con_scale) {
            *v *= d;
        }
        self.counts.constraints += 1;
        self.time += t.elapsed();
    }

    pub fn jacobian<P: NlpProblem + ?Sized>(&mut self, p: &mut P, x: &[f64], out: &mut [f64]) {
        if out.is_empty() {
            return;
        }
        let t = Instant::now();
        p.jacobian_values(x, out);
        for (v, &r) in out.iter_mut().zip(&self.jac_rows) {
            *v *= self.con_scale[r];
        }
        self.counts.jacobian += 1;
        self.time += t.elapsed();
    }

    /// Hessian of `sigma · a f + Σ lam_i d_i g_i` (lam in scaled units).
    pub fn hessian<P: NlpProblem + ?Sized>(&mut self, p: &mut P, x: &[f64], sigma: f64, lam: &[f64], out: &mut [f64]) {
        if out.is_empty() {
            return;
        }
        let t = Instant::now();
        for ((b, l), d) in self.lam_buf.iter_mut().zip(lam).zip(&self.con_scale) {
            *b = l * d;
        }
        p.hessian_values(x, sigma * self.obj_scale, &self.lam_buf, out);
        self.counts.hessian += 1;
        self.time += t.elapsed();
    }

    /// Gradient-based scaling (IPOPT): `a = min(1, gmax/‖∇f‖∞)`,
    /// `d_i = min(1, gmax/‖∇g_i‖∞)`, from *unscaled* gradient/Jacobian values,
    /// which are rescaled in place.
    pub fn compute_scaling(&mut self, grad: &mut [f64], jac: &mut [f64], gmax: f64) {
        let gn = crate::iterate::norm_inf(grad);
        self.obj_scale = if gn > gmax { (gmax / gn).max(1e-8) } else { 1.0 };
        self.con_scale.iter_mut().for_each(|d| *d = 0.0);
        for (v, &r) in jac.iter().zip(&self.jac_rows) {
            self.con_scale[r] = self.con_scale[r].max(v.abs());
        }
        for d in self.con_scale.iter_mut() {
            *d = if *d > gmax { (gmax / *d).max(1e-8) } else { 1.0 };
        }
        grad.iter_mut().for_each(|v| *v *= self.obj_scale);
        for (v, &r) in jac.iter_mut().zip(&self.jac_rows) {
            *v *= self.con_scale[r];
        }
    }
}
