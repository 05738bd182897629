//! [`NlpProblem`] for [`Transcription`]: what the interior-point solver calls.

use horizon_arm::clearance::link_clearance_generic;
use horizon_nlp::NlpProblem;

use super::Transcription;
use crate::assembly::sink::{AddSink, StoreSink};

impl NlpProblem for Transcription {
    fn num_vars(&self) -> usize {
        self.layout.num_vars
    }
    fn num_cons(&self) -> usize {
        self.rows.g_lo.len()
    }
    fn bounds(&self, x_lo: &mut [f64], x_hi: &mut [f64], g_lo: &mut [f64], g_hi: &mut [f64]) {
        x_lo.copy_from_slice(&self.rows.x_lo);
        x_hi.copy_from_slice(&self.rows.x_hi);
        g_lo.copy_from_slice(&self.rows.g_lo);
        g_hi.copy_from_slice(&self.rows.g_hi);
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        assert!(self.structure.finalized, "transcription not finalized");
        self.structure.jac.clone()
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        assert!(self.structure.finalized, "transcription not finalized");
        self.structure.hess.clone()
    }

    fn objective(&mut self, x: &[f64]) -> f64 {
        self.cost_value(x)
    }

    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) {
        self.cost_gradient(x, grad)
    }

    fn constraints(&mut self, x: &[f64], g: &mut [f64]) {
        let n = self.n();
        for (k, &r) in self.rows.lin_rows.iter().enumerate() {
            g[r] = self.rows.lin_terms[self.rows.lin_start[k]..self.rows.lin_start[k + 1]]
                .iter()
                .map(|&(c, v)| v * x[c])
                .sum();
        }
        self.refresh_frames(x);
        // q̇, q̈ straight from x (the kernels no longer need a gathered z:
        // the q part enters through the cached trig).
        for (r, t) in self.rows.id.iter().zip(&self.cache.id_trig) {
            let tau = self.id_kernel.value_trig(t, &x[r.qd..r.qd + n], &x[r.a..r.a + n]);
            for i in 0..n {
                g[r.row + i] = tau[i] - x[r.tau + i];
            }
        }
        for c in &self.rows.clearance {
            g[c.row] = link_clearance_generic(&self.arm, &self.cache.clear_frames[c.point], c.link, &c.obstacle);
        }
        if let Some(d) = &self.rows.dmoc {
            d.constraints(&self.arm, x, g);
        }
    }

    fn jacobian_values(&mut self, x: &[f64], vals: &mut [f64]) {
        self.refresh_frames(x);
        // No zero-fill: the sink's first entry per slot stores (StoreSink).
        debug_assert_eq!(vals.len(), self.structure.jac.len());
        let mut sink = StoreSink { map: &self.structure.jac_map, vals, k: 0 };
        self.visit_jacobian(x, &mut sink);
        debug_assert_eq!(sink.k, self.structure.jac_map.len());
    }

    fn hessian_values(&mut self, x: &[f64], obj_factor: f64, lambda: &[f64], vals: &mut [f64]) {
        self.refresh_frames(x);
        self.refresh_cost_frames(x);
        vals.iter_mut().for_each(|v| *v = 0.0);
        let mut block = std::mem::take(&mut self.structure.clear_block);
        let mut sink = AddSink { map: &self.structure.hess_map, vals, k: 0 };
        self.visit_hessian(x, obj_factor, lambda, &mut block, &mut sink);
        debug_assert_eq!(sink.k, self.structure.hess_map.len());
        self.structure.clear_block = block;
    }
}
