//! The main loop: residuals, termination tests, barrier update, Newton
//! step, line search (or restoration), per iteration.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use super::linesearch::Step;
use super::residuals::Errors;
use super::Solver;
use crate::settings::Barrier;
use crate::solution::Start;
use crate::{NlpProblem, Status};

impl Solver {
    pub(super) fn run<P: NlpProblem + ?Sized>(
        &mut self,
        prob: &mut P,
        start: &Start<'_>,
        cancel: &AtomicBool,
        t0: Instant,
    ) -> (Status, usize) {
        if let Err(status) = self.initialize(prob, start) {
            return (status, 0);
        }
        self.barrier.adaptive = match self.settings.barrier {
            Barrier::Monotone => false,
            Barrier::Adaptive => true,
            Barrier::AdaptiveWarm => matches!(start, Start::Warm(_)),
        };
        self.barrier.free_mode = self.barrier.adaptive;
        self.barrier.err_refs_len = 0;

        if self.barrier.adaptive {
            // IPOPT's mu_max_fact (1000) × the starting complementarity, at most 1e5.
            self.barrier.mu_max = (1e3 * self.avg_complementarity(None)).max(self.barrier.mu).min(1e5);
        }
        self.call.acceptable_count = 0;
        self.iterate(prob, cancel, t0)
    }

    /// The iteration loop from the current iterate (after `initialize`, or
    /// where a pause left it).
    pub(super) fn iterate<P: NlpProblem + ?Sized>(
        &mut self,
        prob: &mut P,
        cancel: &AtomicBool,
        t0: Instant,
    ) -> (Status, usize) {
        let iter0 = self.call.paused_iters;
        let (status, iter) = self.iterate_from(prob, cancel, t0, iter0);
        (status, iter - iter0)
    }

    /// The loop itself. It counts from `iter0` (the iterations before a
    /// pause) so that `max_iter` covers the whole solve and every return
    /// stays a plain `(status, iter)`; `iterate` subtracts `iter0`.
    pub(super) fn iterate_from<P: NlpProblem + ?Sized>(
        &mut self,
        prob: &mut P,
        cancel: &AtomicBool,
        t0: Instant,
        iter0: usize,
    ) -> (Status, usize) {
        let mut iter = iter0;
        loop {
            self.update_residuals();
            let err = self.errors(0.0);
            self.info.overall_error = err.overall;
            self.info.dual_infeasibility = err.dual_u;
            self.info.complementarity = err.compl_u;
            if !self.restoration.active {
                if err.overall <= self.settings.tolerance
                    && err.dual_u <= self.settings.dual_inf_tol
                    && err.primal_u <= self.settings.constr_viol_tol
                    && err.compl_u <= self.settings.compl_inf_tol
                {
                    return (Status::Solved, iter);
                }
                if self.is_acceptable(&err) {
                    self.call.acceptable_count += 1;
                    if self.settings.acceptable_iter > 0 && self.call.acceptable_count >= self.settings.acceptable_iter
                    {
                        return (Status::AlmostSolved, iter);
                    }
                } else {
                    self.call.acceptable_count = 0;
                }
            } else if err.overall <= self.settings.tolerance.max(1e-2 * self.mu_min()) {
                // The restoration problem converged: a stationary point of the
                // constraint violation.
                if self.violation_orig_inf() > self.settings.constr_viol_tol {
                    return (Status::Infeasible, iter);
                }
                self.exit_restoration(prob);
                continue;
            }
            if cancel.load(Ordering::Relaxed) {
                return (Status::Cancelled, iter);
            }
            if let Some(budget) = self.settings.max_time {
                if t0.elapsed() + self.call.paused_elapsed >= budget {
                    return (Status::MaxTime, iter);
                }
            }
            if iter >= self.settings.max_iter {
                return (Status::MaxIterations, iter);
            }

            let free = self.barrier.adaptive && !self.restoration.active && self.adaptive_mode(err.overall);
            if !free {
                self.update_barrier();
                if self.call.pause_pending {
                    // The central point was just saved (it is this iterate):
                    // hand control back; `resume` goes on from here.
                    self.call.pause_pending = false;
                    return (Status::Paused, iter);
                }
            }

            // Hessian of the Lagrangian of the current phase.
            let (sigma, _) = self.sigma_rho(self.restoration.active);
            self.ev.hessian(prob, &self.vars.cur.x, sigma, &self.vars.cur.lam, &mut self.values.hess);
            if self.values.hess.iter().any(|v| !v.is_finite()) {
                return (Status::NumericalError, iter);
            }
            self.assemble_kkt();
            if !self.factorize_kkt() {
                return (Status::NumericalError, iter);
            }
            if free {
                self.probing_mu();
            }
            self.compute_rhs();
            self.solve_direction(false);

            iter += 1;
            if self.restoration.active {
                self.restoration.iters += 1;
            }
            match self.line_search(prob) {
                Step::Accepted => {
                    if self.restoration.active {
                        self.check_restoration_exit(prob);
                    }
                }
                Step::Failed => {
                    if self.restoration.active {
                        self.update_residuals();
                        return if self.violation_orig_inf() > self.settings.constr_viol_tol {
                            (Status::RestorationFailed, iter)
                        } else {
                            (Status::NumericalError, iter)
                        };
                    }
                    self.enter_restoration(prob);
                }
            }
            if self.ls.tiny_steps >= 3 {
                // Stalled at the minimal barrier parameter.
                self.update_residuals();
                let err = self.errors(0.0);
                return if self.is_acceptable(&err) && !self.restoration.active {
                    (Status::AlmostSolved, iter)
                } else {
                    (Status::NumericalError, iter)
                };
            }
            if self.settings.verbose {
                self.print_iter(iter);
            }
        }
    }

    pub(super) fn is_acceptable(&self, err: &Errors) -> bool {
        err.overall <= self.settings.acceptable_tolerance
            && err.primal_u <= self.settings.acceptable_constr_viol_tol
            && err.compl_u <= 1e-2
            && err.dual_u <= 1e10
    }

    pub(super) fn print_iter(&self, iter: usize) {
        let err = self.errors(0.0);
        eprintln!(
            "{:4}{} f={:+.6e} θ={:.2e} err={:.2e} μ={:.1e} δw={:.1e} α={:.1e}/{:.1e}",
            iter,
            if self.restoration.active { "r" } else { " " },
            self.values.f / self.ev.obj_scale,
            self.values.theta,
            err.overall,
            self.barrier.mu,
            self.newton.last_delta_w,
            self.ls.last_alpha.0,
            self.ls.last_alpha.1
        );
    }
}
