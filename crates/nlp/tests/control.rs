//! Warm start, re-solves, cancellation, time and iteration limits.

mod common;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use common::*;
use horizon_nlp::{NlpProblem, Settings, Solver, Start, Status};

#[test]
fn warm_start_from_solution_converges_immediately() {
    let mut p = Hs071;
    let no = AtomicBool::new(false);
    let mut solver = Solver::new(&p, Settings::default()).unwrap();
    let cold = solver.solve(&mut p, &Start::Cold(&[1.0, 5.0, 5.0, 1.0]), &no);
    assert_eq!(cold.status, Status::Solved);
    let sol = solver.solution().clone();
    let warm = solver.solve(&mut p, &Start::Warm(&sol), &no);
    assert_eq!(warm.status, Status::Solved, "{warm:?}");
    assert!(warm.iterations <= 3, "warm start took {} iterations", warm.iterations);
    assert!((warm.objective - 17.0140173).abs() < 1e-6);
    assert!(warm.iterations < cold.iterations);
}

#[test]
fn warm_start_on_large_problem() {
    let mut p = Chain { links: 400, length: 2.0 };
    let no = AtomicBool::new(false);
    let mut solver = Solver::new(&p, Settings::default()).unwrap();
    let x0 = p.sagging_line(0.05);
    let cold = solver.solve(&mut p, &Start::Cold(&x0), &no);
    assert_eq!(cold.status, Status::Solved, "{cold:?}");
    let sol = solver.solution().clone();
    let warm = solver.solve(&mut p, &Start::Warm(&sol), &no);
    assert_eq!(warm.status, Status::Solved, "{warm:?}");
    assert!(warm.iterations <= 3, "warm start took {} iterations", warm.iterations);
}

/// Receding horizon: the same solver re-solves a perturbed problem (start
/// state moved) warm-started from the previous solution, repeatedly.
#[test]
fn receding_horizon_resolves() {
    let mut p = PointMass::rest_to_rest(16, 0.1, 20.0, 0.2, vec![([0.5, 0.05], 0.15)]);
    let no = AtomicBool::new(false);
    let mut solver = Solver::new(&p, Settings::default()).unwrap();
    let x0 = p.straight_line();
    let cold = solver.solve(&mut p, &Start::Cold(&x0), &no);
    assert_eq!(cold.status, Status::Solved, "{cold:?}");
    let mut prev = solver.solution().clone();
    let mut total_warm = 0;
    for step in 1..=10 {
        // Move the initial state a little along the previous plan.
        let t = 0.02 * step as f64;
        p.start = [t * 0.5, 0.01 * t, 0.1, 0.0];
        let info = solver.solve(&mut p, &Start::Warm(&prev), &no);
        assert!(info.status.is_success(), "step {step}: {info:?}");
        total_warm += info.iterations;
        prev = solver.solution().clone();
        // The fixed initial state is honoured exactly.
        assert!((prev.x[0] - p.start[0]).abs() < 1e-12);
    }
    // Each re-solve from the previous plan must be much cheaper than a cold solve.
    assert!(
        (total_warm as f64) / 10.0 < cold.iterations as f64,
        "warm avg {} vs cold {}",
        total_warm as f64 / 10.0,
        cold.iterations
    );
}

#[test]
fn cancel_flag_already_set() {
    let mut p = Chain { links: 200, length: 2.0 };
    let mut solver = Solver::new(&p, Settings::default()).unwrap();
    let x0 = p.sagging_line(0.05);
    let cancel = Arc::new(AtomicBool::new(true));
    let info = solver.solve(&mut p, &Start::Cold(&x0), &cancel);
    assert_eq!(info.status, Status::Cancelled);
    assert!(info.iterations <= 1);
    assert_eq!(solver.solution().x.len(), x0.len());
    // The solver is still usable afterwards.
    cancel.store(false, Ordering::Relaxed);
    let info = solver.solve(&mut p, &Start::Cold(&x0), &cancel);
    assert_eq!(info.status, Status::Solved, "{info:?}");
}

/// Problem wrapper that raises the cancel flag from inside a callback after
/// a given number of gradient evaluations (one per iteration).
struct CancelAfter<P> {
    inner: P,
    grads: usize,
    after: usize,
    flag: Arc<AtomicBool>,
    hessians_after_flag: usize,
}

impl<P: NlpProblem> NlpProblem for CancelAfter<P> {
    fn num_vars(&self) -> usize {
        self.inner.num_vars()
    }
    fn num_cons(&self) -> usize {
        self.inner.num_cons()
    }
    fn bounds(&self, a: &mut [f64], b: &mut [f64], c: &mut [f64], d: &mut [f64]) {
        self.inner.bounds(a, b, c, d)
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        self.inner.jacobian_structure()
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        self.inner.hessian_structure()
    }
    fn objective(&mut self, x: &[f64]) -> f64 {
        self.inner.objective(x)
    }
    fn gradient(&mut self, x: &[f64], g: &mut [f64]) {
        self.grads += 1;
        if self.grads > self.after {
            self.flag.store(true, Ordering::Relaxed);
        }
        self.inner.gradient(x, g)
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) {
        self.inner.constraints(x, g)
    }
    fn jacobian_values(&mut self, x: &[f64], v: &mut [f64]) {
        self.inner.jacobian_values(x, v)
    }
    fn hessian_values(&mut self, x: &[f64], s: f64, l: &[f64], v: &mut [f64]) {
        if self.flag.load(Ordering::Relaxed) {
            self.hessians_after_flag += 1;
        }
        if let Some(d) = SLEEP.with(|s| s.get()) {
            std::thread::sleep(d);
        }
        self.inner.hessian_values(x, s, l, v)
    }
}

thread_local! {
    static SLEEP: std::cell::Cell<Option<Duration>> = const { std::cell::Cell::new(None) };
}

#[test]
fn cancel_during_solve_stops_next_iteration() {
    let flag = Arc::new(AtomicBool::new(false));
    let inner = Chain { links: 200, length: 2.0 };
    let x0 = inner.sagging_line(0.05);
    let mut p = CancelAfter { inner, grads: 0, after: 3, flag: flag.clone(), hessians_after_flag: 0 };
    let mut solver = Solver::new(&p, Settings::default()).unwrap();
    let info = solver.solve(&mut p, &Start::Cold(&x0), &flag);
    assert_eq!(info.status, Status::Cancelled, "{info:?}");
    // Gradient #1 is at the starting point, #k+1 after iteration k; the flag
    // is raised during gradient #4, i.e. at the end of iteration 3 (or later
    // if a line search failed); no iteration may start after that.
    assert!(info.iterations >= 3, "{info:?}");
    assert_eq!(p.hessians_after_flag, 0);
}

#[test]
fn zero_time_budget() {
    let mut p = Chain { links: 200, length: 2.0 };
    let x0 = p.sagging_line(0.05);
    let settings = Settings { max_time: Some(Duration::from_nanos(1)), ..Default::default() };
    let mut solver = Solver::new(&p, settings).unwrap();
    let info = solver.solve(&mut p, &Start::Cold(&x0), &AtomicBool::new(false));
    assert_eq!(info.status, Status::MaxTime);
    assert!(info.iterations <= 1);
}

#[test]
fn time_budget_overrun_at_most_one_iteration() {
    // Every iteration sleeps 5 ms in the Hessian callback (called exactly
    // once per iteration), so after k iterations at least 5k ms have passed. With a 12 ms budget the solver
    // may start iteration k+1 only while 5k < 12, i.e. k <= 2: it must stop
    // after at most 3 iterations (budget + one iteration), whatever the load.
    SLEEP.with(|s| s.set(Some(Duration::from_millis(5))));
    let flag = Arc::new(AtomicBool::new(false));
    let inner = Chain { links: 200, length: 2.0 };
    let x0 = inner.sagging_line(0.05);
    let mut p = CancelAfter { inner, grads: 0, after: usize::MAX, flag: flag.clone(), hessians_after_flag: 0 };
    let budget = Duration::from_millis(12);
    let settings = Settings { max_time: Some(budget), ..Default::default() };
    let mut solver = Solver::new(&p, settings).unwrap();
    let t0 = Instant::now();
    let info = solver.solve(&mut p, &Start::Cold(&x0), &flag);
    let elapsed = t0.elapsed();
    SLEEP.with(|s| s.set(None));
    assert_eq!(info.status, Status::MaxTime, "{info:?}");
    assert!(info.iterations >= 1 && info.iterations <= 3, "{} iterations", info.iterations);
    assert!(elapsed >= budget);
    assert!(info.timings.total >= budget);
}

#[test]
fn iteration_limit() {
    let mut p = Chain { links: 200, length: 2.0 };
    let x0 = p.sagging_line(0.05);
    let settings = Settings { max_iter: 2, ..Default::default() };
    let mut solver = Solver::new(&p, settings).unwrap();
    let info = solver.solve(&mut p, &Start::Cold(&x0), &AtomicBool::new(false));
    assert_eq!(info.status, Status::MaxIterations);
    assert_eq!(info.iterations, 2);
    assert!(info.evaluations.hessian == 2);
}

#[test]
fn info_reports_counts_and_timings() {
    let mut p = Hs071;
    let mut solver = Solver::new(&p, Settings::default()).unwrap();
    let info = solver.solve(&mut p, &Start::Cold(&[1.0, 5.0, 5.0, 1.0]), &AtomicBool::new(false));
    assert_eq!(info.status, Status::Solved);
    let e = info.evaluations;
    assert!(e.objective >= info.iterations && e.constraints >= info.iterations);
    assert_eq!(e.gradient, e.jacobian);
    assert_eq!(e.hessian, info.iterations);
    assert!(info.kkt_solves >= info.iterations);
    assert!(info.timings.total >= info.timings.evaluation);
    assert!(info.timings.total >= info.timings.factorization + info.timings.kkt_solve);
    assert!(info.primal_infeasibility < 1e-6 && info.dual_infeasibility < 1e-6);
    assert!(info.mu > 0.0 && info.mu < 1e-8);
}

#[test]
fn solver_is_send() {
    // The real-time thread owns the solver; it must be movable across threads.
    fn assert_send<T: Send>() {}
    assert_send::<Solver>();
    assert_send::<horizon_nlp::Solution>();
}

/// Warm starts after the problem changed: rows whose multiplier is NaN (no
/// estimate) start on the central path, and the iterate saved where μ
/// dropped below `warm_start_mu` (`Solver::central_solution`) is a valid
/// start; both reach the cold optimum.
#[test]
fn warm_start_with_unknown_multipliers_and_from_central_point() {
    let mut p = PointMass::rest_to_rest(16, 0.1, 20.0, 0.2, vec![([0.5, 0.05], 0.15)]);
    let no = AtomicBool::new(false);
    let settings = Settings { keep_central_point: true, ..Default::default() };
    let mut solver = Solver::new(&p, settings).unwrap();
    let x0 = p.straight_line();
    let cold = solver.solve(&mut p, &Start::Cold(&x0), &no);
    assert_eq!(cold.status, Status::Solved, "{cold:?}");
    let central = solver.central_solution().expect("μ crossed warm_start_mu").clone();
    let mut unknown = solver.solution().clone();
    unknown.lambda.iter_mut().for_each(|l| *l = f64::NAN);
    let close = |j: f64| (j - cold.objective).abs() <= 1e-6 * cold.objective.abs().max(1.0);

    let info = solver.solve(&mut p, &Start::Warm(&unknown), &no);
    assert!(info.status.is_success(), "{info:?}");
    assert!(close(info.objective), "{} vs {}", info.objective, cold.objective);
    assert!(solver.solution().lambda.iter().all(|l| l.is_finite()));

    let info = solver.solve(&mut p, &Start::Warm(&central), &no);
    assert!(info.status.is_success(), "{info:?}");
    assert!(close(info.objective), "{} vs {}", info.objective, cold.objective);
    assert!(info.iterations < cold.iterations, "{} vs cold {}", info.iterations, cold.iterations);
}

/// `pause_at_central_point` stops the solve at the central point with
/// `Status::Paused`, and `resume` continues it along exactly the path of a
/// solve that did not pause: same iterations in total, bitwise the same
/// solution. A `resume` without a pause is refused (`Unsolved`).
#[test]
fn pause_at_central_point_and_resume_take_the_unpaused_path() {
    let mut p = PointMass::rest_to_rest(16, 0.1, 20.0, 0.2, vec![([0.5, 0.05], 0.15)]);
    let no = AtomicBool::new(false);
    let x0 = p.straight_line();
    let plain = Settings { keep_central_point: true, ..Default::default() };
    let mut solver = Solver::new(&p, plain.clone()).unwrap();
    let whole = solver.solve(&mut p, &Start::Cold(&x0), &no);
    assert_eq!(whole.status, Status::Solved, "{whole:?}");
    let whole_x = solver.solution().x.clone();
    let central = solver.central_solution().expect("central point").clone();
    assert_eq!(solver.resume(&mut p, &no).status, Status::Unsolved);

    let paused = Settings { pause_at_central_point: true, ..plain };
    let mut solver = Solver::new(&p, paused).unwrap();
    let first = solver.solve(&mut p, &Start::Cold(&x0), &no);
    assert_eq!(first.status, Status::Paused, "{first:?}");
    assert!(
        first.iterations > 0 && first.iterations < whole.iterations,
        "{} of {}",
        first.iterations,
        whole.iterations
    );
    // The paused iterate is the central point.
    assert_eq!(solver.solution().x, central.x);
    assert_eq!(solver.central_solution().unwrap().x, central.x);
    let rest = solver.resume(&mut p, &no);
    assert_eq!(rest.status, Status::Solved, "{rest:?}");
    assert_eq!(first.iterations + rest.iterations, whole.iterations);
    assert_eq!(solver.solution().x, whole_x);
    assert_eq!(rest.objective, whole.objective);
    // Nothing left to resume.
    assert_eq!(solver.resume(&mut p, &no).status, Status::Unsolved);
}

/// `Solver::with_ordering` given the ordering AMD chose is the same solver:
/// the same factor size and bitwise the same path. A reversed ordering is a
/// different factorisation of the same problem: the same optimum.
#[test]
fn given_ordering_is_used_and_changes_only_the_factor() {
    let mut p = PointMass::rest_to_rest(16, 0.1, 20.0, 0.2, vec![([0.5, 0.05], 0.15)]);
    let no = AtomicBool::new(false);
    let x0 = p.straight_line();
    let mut amd = Solver::new(&p, Settings::default()).unwrap();
    let a = amd.solve(&mut p, &Start::Cold(&x0), &no);
    assert_eq!(a.status, Status::Solved, "{a:?}");
    let order = amd.kkt_ordering().expect("AMD permutes").to_vec();
    assert_eq!(order.len(), p.num_vars() + p.num_cons());

    let mut same = Solver::with_ordering(&p, Settings::default(), &order).unwrap();
    assert_eq!(same.kkt_ordering(), Some(&order[..]));
    assert_eq!(same.kkt_nonzeros(), amd.kkt_nonzeros());
    let b = same.solve(&mut p, &Start::Cold(&x0), &no);
    assert_eq!(b.iterations, a.iterations);
    assert_eq!(same.solution().x, amd.solution().x, "same ordering, same bits");

    let reversed: Vec<usize> = order.iter().rev().copied().collect();
    let mut other = Solver::with_ordering(&p, Settings::default(), &reversed).unwrap();
    assert_eq!(other.kkt_ordering(), Some(&reversed[..]));
    assert_ne!(other.kkt_nonzeros().1, amd.kkt_nonzeros().1, "a different factor");
    let c = other.solve(&mut p, &Start::Cold(&x0), &no);
    assert_eq!(c.status, Status::Solved, "{c:?}");
    assert!(
        (c.objective - a.objective).abs() <= 1e-6 * a.objective.abs().max(1.0),
        "{} vs {}",
        c.objective,
        a.objective
    );
}

#[test]
fn an_ordering_that_is_not_a_permutation_is_refused() {
    let p = Hs071;
    let dim = p.num_vars() + p.num_cons();
    let short: Vec<usize> = (0..dim - 1).collect();
    let mut repeated: Vec<usize> = (0..dim).collect();
    repeated[1] = 0;
    let mut out_of_range: Vec<usize> = (0..dim).collect();
    out_of_range[0] = dim;
    for bad in [short, repeated, out_of_range] {
        match Solver::with_ordering(&p, Settings::default(), &bad) {
            Err(e) => assert!(e.to_string().contains("not a permutation"), "{e}"),
            Ok(_) => panic!("{bad:?} accepted"),
        }
    }
}
