//! `Solver::solve` must not touch the heap: everything is allocated in
//! `Solver::new`. A counting global allocator (per thread, so the parallel
//! test harness does not interfere) proves it — for cold and warm solves,
//! problems with and without restoration / inertia correction, and for
//! different iteration counts.

mod common;

use std::sync::atomic::AtomicBool;

use common::*;
use horizon_nlp::{Barrier, NlpProblem, Settings, Solver, Start, Status};

#[global_allocator]
static ALLOC: horizon_alloc_count::CountingAlloc = horizon_alloc_count::CountingAlloc;

/// Allocations during one `solve` call, and its iteration count.
fn count_solve<P: NlpProblem>(solver: &mut Solver, p: &mut P, start: &Start<'_>) -> (usize, usize, Status) {
    let flag = AtomicBool::new(false);
    let (info, allocations) = horizon_alloc_count::count(|| solver.solve(p, start, &flag));
    (allocations as usize, info.iterations, info.status)
}

#[test]
fn solve_does_not_allocate() {
    // HS071: cold, then warm.
    let mut p = Hs071;
    let mut solver = Solver::new(&p, Settings::default()).unwrap();
    let x0 = [1.0, 5.0, 5.0, 1.0];
    let (a, it, st) = count_solve(&mut solver, &mut p, &Start::Cold(&x0));
    assert_eq!(st, Status::Solved);
    assert_eq!(a, 0, "cold HS071 solve ({it} iterations) allocated {a} times");
    let sol = solver.solution().clone();
    let (a, _, st) = count_solve(&mut solver, &mut p, &Start::Warm(&sol));
    assert_eq!(st, Status::Solved);
    assert_eq!(a, 0, "warm HS071 solve allocated {a} times");

    // Different iteration counts: must all be zero (not growing).
    let mut chain = Chain { links: 300, length: 2.0 };
    let x0 = chain.sagging_line(0.05);
    for max_iter in [1, 5, 20, 500] {
        let settings = Settings { max_iter, ..Default::default() };
        let mut solver = Solver::new(&chain, settings).unwrap();
        let (a, it, _) = count_solve(&mut solver, &mut chain, &Start::Cold(&x0));
        assert_eq!(a, 0, "chain solve with {it} iterations allocated {a} times");
    }

    // Trajectory with obstacles (inertia correction, SOC, maybe restoration)
    // and the elastic mode on an infeasible start.
    let mut pm = PointMass::rest_to_rest(31, 0.05, 10.0, 0.1, vec![([0.5, 0.02], 0.2)]);
    let x0 = pm.straight_line();
    let mut solver = Solver::new(&pm, Settings::default()).unwrap();
    let (a, it, st) = count_solve(&mut solver, &mut pm, &Start::Cold(&x0));
    assert_eq!(st, Status::Solved);
    assert_eq!(a, 0, "trajectory solve ({it} iterations) allocated {a} times");
    let sol = solver.solution().clone();
    pm.start = [0.01, 0.0, 0.1, 0.0];
    let (a, _, _) = count_solve(&mut solver, &mut pm, &Start::Warm(&sol));
    assert_eq!(a, 0, "warm re-solve allocated {a} times");

    // Central point kept, warm start from it with rows marked as new (NaN λ).
    pm.start = [0.0, 0.0, 0.0, 0.0];
    let settings = Settings { keep_central_point: true, ..Default::default() };
    let mut solver = Solver::new(&pm, settings).unwrap();
    let (a, it, st) = count_solve(&mut solver, &mut pm, &Start::Cold(&x0));
    assert_eq!(st, Status::Solved);
    assert_eq!(a, 0, "solve keeping the central point ({it} iterations) allocated {a} times");
    let mut central = solver.central_solution().expect("central point").clone();
    central.lambda.iter_mut().step_by(2).for_each(|l| *l = f64::NAN);
    let (a, _, st) = count_solve(&mut solver, &mut pm, &Start::Warm(&central));
    assert!(st.is_success(), "{st:?}");
    assert_eq!(a, 0, "warm solve from the central point allocated {a} times");

    // Paused at the central point and resumed.
    let settings = Settings { keep_central_point: true, pause_at_central_point: true, ..Default::default() };
    let mut solver = Solver::new(&pm, settings).unwrap();
    let (a, _, st) = count_solve(&mut solver, &mut pm, &Start::Cold(&x0));
    assert_eq!(st, Status::Paused);
    assert_eq!(a, 0, "solve up to the pause allocated {a} times");
    let no = AtomicBool::new(false);
    let (info, a) = horizon_alloc_count::count(|| solver.resume(&mut pm, &no));
    assert_eq!(info.status, Status::Solved);
    assert_eq!(a, 0, "resume ({} iterations) allocated {a} times", info.iterations);

    // Adaptive barrier rule (probing oracle, monotone fallback), cold and warm.
    let settings = Settings { barrier: Barrier::Adaptive, ..Default::default() };
    let mut solver = Solver::new(&pm, settings).unwrap();
    let (a, it, st) = count_solve(&mut solver, &mut pm, &Start::Cold(&x0));
    assert_eq!(st, Status::Solved);
    assert_eq!(a, 0, "adaptive-barrier solve ({it} iterations) allocated {a} times");
    let sol = solver.solution().clone();
    pm.start = [0.01, 0.0, 0.1, 0.0];
    let (a, _, _) = count_solve(&mut solver, &mut pm, &Start::Warm(&sol));
    assert_eq!(a, 0, "adaptive-barrier warm re-solve allocated {a} times");

    pm.obstacles = vec![([0.05, 0.0], 0.2)];
    let settings = Settings { elastic: true, ..Default::default() };
    let mut solver = Solver::new(&pm, settings).unwrap();
    let (a, it, st) = count_solve(&mut solver, &mut pm, &Start::Cold(&x0));
    assert_eq!(st, Status::SolvedElastic);
    assert_eq!(a, 0, "elastic solve ({it} iterations) allocated {a} times");
    // Infeasible without elastic mode: exercises the restoration phase.
    let mut solver = Solver::new(&pm, Settings::default()).unwrap();
    let (a, it, st) = count_solve(&mut solver, &mut pm, &Start::Cold(&x0));
    assert!(!st.is_success());
    assert_eq!(a, 0, "restoration solve ({it} iterations, {st:?}) allocated {a} times");
}
