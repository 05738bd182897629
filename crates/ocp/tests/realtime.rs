//! Receding-horizon use: evaluation allocates nothing, `update` keeps the
//! structure, and warm re-solves of a 2-link N=16 problem converge (their
//! time is printed, never asserted).

mod common;

use std::f64::consts::PI;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

use common::*;
use horizon_arm::{ArmState, Joints};
use horizon_nlp::{NlpProblem, Settings, Solver, Start};
use horizon_ocp::{guess, transcribe, CheckPlan, GoalPenalty, Method, Ocp};
use horizon_scenario::Goal;

#[global_allocator]
static ALLOC: horizon_alloc_count::CountingAlloc = horizon_alloc_count::CountingAlloc;

/// Experiment-2-like horizon: (0, π/3) towards (π/4, π/4), soft goal, 0.6 s, an obstacle.
fn horizon_ocp(start: ArmState) -> Ocp {
    let goal = joints(&[PI / 4.0, PI / 4.0]);
    Ocp::from_parts(
        two_link(),
        start,
        Goal::default(),
        Some(GoalPenalty::soft(goal, Joints::zeros(), 50.0, 200.0, 10.0)),
        1.0,
        0.0,
        None,
        vec![obstacle(0.30, 0.35)],
        0.0,
        0.6,
    )
}

/// Every evaluation the solver asks for, once, at the straight-line guess:
/// (the objective there, the heap allocations they made).
fn evaluate_counting(tr: &mut horizon_ocp::Transcription, ocp: &Ocp) -> (f64, u64) {
    let x = guess::straight_line(tr, ocp);
    let (nv, m) = (tr.num_vars(), tr.num_cons());
    let mut grad = vec![0.0; nv];
    let mut g = vec![0.0; m];
    let mut jac = vec![0.0; tr.jacobian_structure().len()];
    let mut hess = vec![0.0; tr.hessian_structure().len()];
    let lambda = vec![0.5; m];
    horizon_alloc_count::count(|| {
        let f = tr.objective(&x);
        tr.gradient(&x, &mut grad);
        tr.constraints(&x, &mut g);
        tr.jacobian_values(&x, &mut jac);
        tr.hessian_values(&x, 1.0, &lambda, &mut hess);
        f
    })
}

#[test]
fn evaluation_does_not_allocate() {
    for method in horizon_ocp::Method::ALL {
        let ocp = horizon_ocp::Ocp::from_scenario(&s1(method, 8));
        let mut tr = transcribe(&ocp, method, 8, &CheckPlan::uniform(7, 2), true).unwrap();
        let (f, allocations) = evaluate_counting(&mut tr, &ocp);
        assert!(f.is_finite());
        assert_eq!(allocations, 0, "{}: evaluation allocated {allocations} times", method.name());
    }
}

/// The planner's effort-to-go window on a gravity arm (effort beyond
/// gravity, a full terminal quadratic, the goal weight from mid-window on):
/// its evaluation allocates nothing either.
#[test]
fn effort_to_go_evaluation_does_not_allocate() {
    let goal = joints(&[0.4, 0.1, -0.2]);
    let mut penalty = GoalPenalty::soft(goal, Joints::zeros(), 1e3, 0.0, 0.0);
    penalty.path_from = 0.3;
    let mut p = [[0.0; 16]; 16];
    for (i, row) in p.iter_mut().enumerate().take(6) {
        row[i] = 2.0;
        row[(i + 3) % 6] += 0.5;
    }
    for i in 0..6 {
        for j in 0..i {
            let v = 0.5 * (p[i][j] + p[j][i]);
            p[i][j] = v;
            p[j][i] = v;
        }
    }
    penalty.cost_to_go = Some(horizon_ocp::TerminalQuadratic { q: goal, qd: Joints::zeros(), p });
    for method in horizon_ocp::Method::ALL {
        let mut ocp = Ocp::from_parts(
            three_link(9.81),
            ArmState::new(joints(&[0.1, 0.2, 0.3]), Joints::zeros()),
            Goal::default(),
            Some(penalty),
            1.0,
            0.0,
            None,
            vec![obstacle(0.6, 0.2)],
            0.0,
            0.6,
        );
        ocp.effort = horizon_ocp::Effort::BeyondGravity;
        let mut tr = transcribe(&ocp, method, 8, &CheckPlan::uniform(7, 2), true).unwrap();
        let (f, allocations) = evaluate_counting(&mut tr, &ocp);
        assert!(f.is_finite() && f > 0.0);
        assert_eq!(allocations, 0, "{}: evaluation allocated {allocations} times", method.name());
    }
}

#[test]
fn warm_receding_horizon_resolves() {
    let start = ArmState::new(joints(&[0.0, PI / 3.0]), Joints::zeros());
    let ocp = horizon_ocp(start);
    let nodes = 16;
    let mut tr = transcribe(&ocp, Method::Trapezoidal, nodes, &CheckPlan::uniform(nodes - 1, 2), true).unwrap();
    let settings = Settings { tolerance: 1e-6, ..Default::default() };
    let mut solver = Solver::new(&tr, settings).unwrap();
    let cancel = AtomicBool::new(false);
    let x0 = guess::straight_line(&tr, &ocp);
    let info = solver.solve(&mut tr, &Start::Cold(&x0), &cancel);
    assert!(info.status.is_success(), "cold: {:?}", info.status);
    let mut times = Vec::new();
    let mut iters = Vec::new();
    let mut eval_us = Vec::new();
    let mut state = start;
    let arm = two_link();
    let dt = 0.02;
    for step in 0..25 {
        // Advance the "plant" along the plan by dt, shift the problem.
        let sol = solver.solution().clone();
        let tau0 = tr.torque_at(&sol.x, 0.0);
        state = horizon_arm::Integrator::new(20).step(&arm, &state, &tau0, dt);
        let mut next = horizon_ocp(state);
        next.time_offset = (step + 1) as f64 * dt;
        tr.update(&next).unwrap();
        let t = Instant::now();
        let mut warm = sol.clone();
        warm.x = tr.shifted(&sol.x, dt);
        let info = solver.solve(&mut tr, &Start::Warm(&warm), &cancel);
        times.push(t.elapsed().as_secs_f64() * 1e6);
        iters.push(info.iterations);
        eval_us.push(info.timings.evaluation.as_secs_f64() * 1e6);
        assert!(info.status.is_success(), "step {step}: {:?}", info.status);
        assert!(tr.max_defect(&solver.solution().x) < 1e-5);
    }
    times.sort_by(|a, b| a.partial_cmp(b).unwrap());
    eprintln!(
        "warm re-solves 2-link N=16 trapezoidal: median {:.0} µs, max {:.0} µs, evaluation {:?} µs, iterations {:?} (vars {}, cons {})",
        times[times.len() / 2],
        times[times.len() - 1],
        eval_us.iter().map(|v| *v as u64).collect::<Vec<_>>(),
        iters,
        tr.num_vars(),
        tr.num_cons()
    );
}
