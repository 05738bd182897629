//! Per-call bookkeeping and the result: timings, the pause state, and
//! writing the [`Solution`](crate::Solution), the central point and the
//! [`Info`](crate::Info) of a call.

use std::time::{Duration, Instant};

use super::Solver;
use crate::solution::{Info, Timings};
use crate::{NlpProblem, Status};

/// Bookkeeping of one `solve`/`resume` call.
#[derive(Default)]
pub(crate) struct CallState {
    /// Time spent in factorisations and in KKT solves.
    pub time_factor: Duration,
    pub time_solve: Duration,
    /// Set by `save_central` when `Settings::pause_at_central_point` asks the
    /// loop to return `Status::Paused` after this iteration's barrier update.
    pub pause_pending: bool,
    /// Whether the last `solve`/`resume` paused (so `resume` may continue it),
    /// and the iterations and time spent before the pause (the iteration
    /// limit and the wall-clock budget cover the whole solve).
    pub paused: bool,
    pub paused_iters: usize,
    pub paused_elapsed: Duration,
    /// Consecutive acceptable iterations (see `Settings::acceptable_iter`).
    pub acceptable_count: usize,
}

impl Solver {
    /// Per-call counters start at zero (`Info` reports one call); returns
    /// the factorisation and solve counts to subtract at the end.
    pub(super) fn begin_call(&mut self) -> (usize, usize) {
        self.call.time_factor = Duration::ZERO;
        self.call.time_solve = Duration::ZERO;
        self.restoration.iters = 0;
        (self.kkt.factorizations, self.kkt.solves)
    }

    pub(super) fn end_call<P: NlpProblem + ?Sized>(
        &mut self,
        problem: &mut P,
        status: Status,
        iters: usize,
        t0: Instant,
        fact0: usize,
        solves0: usize,
    ) -> Info {
        self.call.paused = status == Status::Paused;
        if self.call.paused {
            self.call.paused_iters += iters;
            self.call.paused_elapsed += t0.elapsed();
        }
        self.finish(problem, status, iters);
        self.info.factorizations = self.kkt.factorizations - fact0;
        self.info.kkt_solves = self.kkt.solves - solves0;
        self.info.timings = Timings {
            total: t0.elapsed(),
            evaluation: self.ev.time,
            factorization: self.call.time_factor,
            kkt_solve: self.call.time_solve,
        };
        self.info
    }

    pub(super) fn finish<P: NlpProblem + ?Sized>(&mut self, prob: &mut P, status: Status, iters: usize) {
        let a = self.ev.obj_scale;
        if !self.values.f_valid {
            self.values.f = self.ev.objective(prob, &self.vars.cur.x);
            self.values.f_valid = true;
        }
        self.update_residuals();
        let mut status = status;
        let viol = self.violation_total_inf();
        if matches!(status, Status::Solved | Status::AlmostSolved)
            && self.settings.elastic
            && viol > self.settings.constr_viol_tol
        {
            status = Status::SolvedElastic;
        }
        let sol = &mut self.solution;
        sol.x.copy_from_slice(&self.vars.cur.x);
        for i in 0..self.m {
            sol.lambda[i] = if self.bounds.row_free[i] { 0.0 } else { self.vars.cur.lam[i] * self.ev.con_scale[i] / a };
        }
        for j in 0..self.n {
            if self.bounds.fixed[j] {
                let r = (self.values.grad[j] + self.values.jtl[j]) / a;
                sol.z_l[j] = r.max(0.0);
                sol.z_u[j] = (-r).max(0.0);
            } else {
                sol.z_l[j] = if self.bounds.has_xl[j] { self.vars.cur.zl[j] / a } else { 0.0 };
                sol.z_u[j] = if self.bounds.has_xu[j] { self.vars.cur.zu[j] / a } else { 0.0 };
            }
        }
        let mut elastic = 0.0;
        if !self.restoration.active {
            for i in 0..self.m {
                if self.has_pn(i) {
                    elastic += (self.vars.cur.p[i] + self.vars.cur.nn[i]) / self.ev.con_scale[i];
                }
            }
        }
        let info = &mut self.info;
        info.status = status;
        info.iterations = iters;
        info.restoration_iterations = self.restoration.iters;
        info.objective = self.values.f / a;
        info.primal_infeasibility = viol;
        info.mu = self.barrier.mu;
        info.regularization = self.newton.last_delta_w;
        info.elastic_violation = elastic;
        info.evaluations = self.ev.counts;
    }

    /// Copies the current iterate into `central` (problem units).
    #[cold]
    #[inline(never)]
    pub(super) fn save_central(&mut self) {
        let a = self.ev.obj_scale;
        let c = &mut self.central;
        c.x.copy_from_slice(&self.vars.cur.x);
        for i in 0..self.m {
            c.lambda[i] = if self.bounds.row_free[i] { 0.0 } else { self.vars.cur.lam[i] * self.ev.con_scale[i] / a };
        }
        for j in 0..self.n {
            c.z_l[j] = if self.bounds.has_xl[j] { self.vars.cur.zl[j] / a } else { 0.0 };
            c.z_u[j] = if self.bounds.has_xu[j] { self.vars.cur.zu[j] / a } else { 0.0 };
        }
        self.central_valid = true;
        self.call.pause_pending = self.settings.pause_at_central_point;
    }

    /// Max violation of constraint and variable bounds (problem units).
    pub(super) fn violation_total_inf(&self) -> f64 {
        let mut v = self.violation_orig_inf();
        for j in 0..self.n {
            let x = self.vars.cur.x[j];
            v = v.max(self.bounds.ux_lo[j] - x).max(x - self.bounds.ux_hi[j]);
        }
        v.max(0.0)
    }
}
