//! Correctness on standard test problems.
#![allow(clippy::needless_range_loop)]

mod common;

use std::sync::atomic::AtomicBool;

use common::*;
use horizon_nlp::{Barrier, NlpProblem, Settings, Solver, Start, Status};

fn solve<P: NlpProblem>(p: &mut P, x0: &[f64], settings: Settings) -> (Solver, horizon_nlp::Info) {
    let mut solver = Solver::new(p, settings).expect("setup");
    let info = solver.solve(p, &Start::Cold(x0), &AtomicBool::new(false));
    (solver, info)
}

/// Independent KKT check in problem units: stationarity of
/// L = f + λᵀg − z_Lᵀx + z_Uᵀx, and feasibility.
fn kkt_residual<P: NlpProblem>(p: &mut P, s: &horizon_nlp::Solution) -> (f64, f64) {
    let (n, m) = (p.num_vars(), p.num_cons());
    let (mut xl, mut xu, mut gl, mut gu) = (vec![0.0; n], vec![0.0; n], vec![0.0; m], vec![0.0; m]);
    p.bounds(&mut xl, &mut xu, &mut gl, &mut gu);
    let mut grad = vec![0.0; n];
    p.gradient(&s.x, &mut grad);
    let js = p.jacobian_structure();
    let mut jv = vec![0.0; js.len()];
    p.jacobian_values(&s.x, &mut jv);
    for (k, &(r, c)) in js.iter().enumerate() {
        grad[c] += jv[k] * s.lambda[r];
    }
    let mut dual = 0.0f64;
    for j in 0..n {
        dual = dual.max((grad[j] - s.z_l[j] + s.z_u[j]).abs());
    }
    let mut g = vec![0.0; m];
    p.constraints(&s.x, &mut g);
    let mut viol = 0.0f64;
    for i in 0..m {
        viol = viol.max(gl[i] - g[i]).max(g[i] - gu[i]);
    }
    for j in 0..n {
        viol = viol.max(xl[j] - s.x[j]).max(s.x[j] - xu[j]);
    }
    (dual, viol)
}

#[test]
fn hs071() {
    let mut p = Hs071;
    let (solver, info) = solve(&mut p, &[1.0, 5.0, 5.0, 1.0], Settings::default());
    assert_eq!(info.status, Status::Solved, "{info:?}");
    assert!((info.objective - 17.0140173).abs() < 1e-6, "f = {}", info.objective);
    let x = &solver.solution().x;
    let xs = [1.0, 4.74299964, 3.82114998, 1.37940829];
    for j in 0..4 {
        assert!((x[j] - xs[j]).abs() < 1e-5, "x = {x:?}");
    }
    // IPOPT's reference multipliers: λ = (−0.55229366, 0.16146857).
    let l = &solver.solution().lambda;
    assert!((l[0] + 0.55229366).abs() < 1e-5, "λ = {l:?}");
    assert!((l[1] - 0.16146857).abs() < 1e-5, "λ = {l:?}");
    // z_L on x0 (active at 1) = 1.08787121.
    assert!((solver.solution().z_l[0] - 1.08787121).abs() < 1e-5);
    let (dual, viol) = kkt_residual(&mut p, solver.solution());
    assert!(dual < 1e-6 && viol < 1e-6, "dual {dual} viol {viol}");
    assert!(info.iterations < 30, "{} iterations", info.iterations);
    assert!(info.evaluations.hessian >= 1 && info.factorizations >= info.iterations);
}

#[test]
fn rosenbrock_unconstrained() {
    let mut p = Rosenbrock { lo: [f64::NEG_INFINITY; 2], hi: [f64::INFINITY; 2] };
    let (solver, info) = solve(&mut p, &[-1.2, 1.0], Settings::default());
    assert_eq!(info.status, Status::Solved, "{info:?}");
    let x = &solver.solution().x;
    assert!((x[0] - 1.0).abs() < 1e-6 && (x[1] - 1.0).abs() < 1e-6, "x = {x:?}");
    assert!(info.objective < 1e-12);
}

#[test]
fn rosenbrock_bounded() {
    // x0 <= 0.5 is active: optimum (0.5, 0.25), f = 0.25, z_U = 1.
    let mut p = Rosenbrock { lo: [-2.0, -1.0], hi: [0.5, 2.0] };
    let (solver, info) = solve(&mut p, &[-1.2, 1.0], Settings::default());
    assert_eq!(info.status, Status::Solved, "{info:?}");
    let s = solver.solution();
    assert!((s.x[0] - 0.5).abs() < 1e-6 && (s.x[1] - 0.25).abs() < 1e-6, "x = {:?}", s.x);
    assert!((info.objective - 0.25).abs() < 1e-7);
    assert!((s.z_u[0] - 1.0).abs() < 1e-5, "z_U = {:?}", s.z_u);
    assert!(s.z_l[0].abs() < 1e-6);
}

#[test]
fn concave_needs_inertia_correction() {
    let mut p = Concave;
    let (solver, info) = solve(&mut p, &[0.5], Settings::default());
    assert_eq!(info.status, Status::Solved, "{info:?}");
    let x = solver.solution().x[0];
    // Local minimisers of −x² on [−1, 2] are the two bounds.
    assert!((x - 2.0).abs() < 1e-6 || (x + 1.0).abs() < 1e-6, "x = {x}");
    // The Hessian is −2: the first KKT matrix has the wrong inertia, so
    // more factorisations than iterations were needed.
    assert!(info.factorizations > info.iterations, "{info:?}");
}

#[test]
fn indefinite_lagrangian_on_circle() {
    let mut p = SaddleCircle;
    let (solver, info) = solve(&mut p, &[2.0, 0.1], Settings::default());
    assert_eq!(info.status, Status::Solved, "{info:?}");
    let s = solver.solution();
    assert!((info.objective + 1.0).abs() < 1e-7, "f = {}", info.objective);
    assert!((s.x[0].abs() - 1.0).abs() < 1e-6 && (s.x[0] - s.x[1]).abs() < 1e-6, "x = {:?}", s.x);
    assert!((s.lambda[0] - 0.5).abs() < 1e-6, "λ = {:?}", s.lambda);
}

#[test]
fn hs7_equality() {
    let mut p = Hs7;
    let (solver, info) = solve(&mut p, &[2.0, 2.0], Settings::default());
    assert_eq!(info.status, Status::Solved, "{info:?}");
    let s = solver.solution();
    assert!((info.objective + 3f64.sqrt()).abs() < 1e-7, "f = {}", info.objective);
    assert!(s.x[0].abs() < 1e-5 && (s.x[1] - 3f64.sqrt()).abs() < 1e-6, "x = {:?}", s.x);
}

#[test]
fn hs6_equality() {
    let mut p = Hs6;
    let (solver, info) = solve(&mut p, &[-1.2, 1.0], Settings::default());
    assert_eq!(info.status, Status::Solved, "{info:?}");
    let s = solver.solution();
    assert!((s.x[0] - 1.0).abs() < 1e-5 && (s.x[1] - 1.0).abs() < 1e-5, "x = {:?}", s.x);
    assert!(info.objective < 1e-10);
}

#[test]
fn equality_and_inequality_qp() {
    let mut p = EqIneqQp;
    let (solver, info) = solve(&mut p, &[0.0, 0.0, 0.0], Settings::default());
    assert_eq!(info.status, Status::Solved, "{info:?}");
    let s = solver.solution();
    let xs = [1.0, 0.0, 2.0];
    for j in 0..3 {
        assert!((s.x[j] - xs[j]).abs() < 1e-6, "x = {:?}", s.x);
    }
    assert!((info.objective - 5.0).abs() < 1e-6);
    // IPOPT signs: ∇f + Jᵀλ = 0, active lower bound ⇒ λ <= 0.
    assert!((s.lambda[0] - 2.0).abs() < 1e-6, "λ = {:?}", s.lambda);
    assert!((s.lambda[1] + 2.0).abs() < 1e-6, "λ = {:?}", s.lambda);
}

/// Catenary parameter: sinh(t) = (len/span) t, a = span / (2t).
fn catenary_sag(len: f64) -> f64 {
    let mut t: f64 = 2.0;
    for _ in 0..100 {
        let f = t.sinh() - len * t;
        let df = t.cosh() - len;
        t -= f / df;
    }
    let a = 0.5 / t;
    a * (t.cosh() - 1.0)
}

#[test]
fn hanging_chain_large_sparse() {
    let links = 1000;
    let mut p = Chain { links, length: 2.0 };
    let x0 = p.sagging_line(0.05);
    let (solver, info) = solve(&mut p, &x0, Settings { max_iter: 500, ..Default::default() });
    assert_eq!(info.status, Status::Solved, "{info:?}");
    let s = solver.solution();
    let (dual, viol) = kkt_residual(&mut p, s);
    assert!(viol < 1e-8, "violation {viol}");
    assert!(dual < 1e-5, "dual {dual}");
    // Symmetric shape hanging below the supports, sag close to the catenary.
    let ymin = (0..=links).map(|k| s.x[2 * k + 1]).fold(f64::INFINITY, f64::min);
    let sag = catenary_sag(2.0);
    assert!((-ymin - sag).abs() < 2e-3, "sag {} vs catenary {}", -ymin, sag);
    for k in 0..=links {
        assert!((s.x[2 * k + 1] - s.x[2 * (links - k) + 1]).abs() < 1e-4);
        assert!(s.x[2 * k + 1] <= 1e-9);
    }
    let (nnz, lnnz) = solver.kkt_nonzeros();
    assert!(lnnz < 40 * nnz, "factor fill {lnnz} vs {nnz}: ordering is not sparse");
}

fn obstacle_problem(nodes: usize) -> PointMass {
    PointMass::rest_to_rest(nodes, 2.0 / (nodes - 1) as f64, 10.0, 0.2, vec![([0.5, 0.03], 0.2), ([0.8, -0.2], 0.1)])
}

#[test]
fn trajectory_through_obstacle_from_straight_line() {
    // The straight-line initial guess goes right through the first obstacle.
    let mut p = obstacle_problem(41);
    let x0 = p.straight_line();
    let (solver, info) = solve(&mut p, &x0, Settings::default());
    assert_eq!(info.status, Status::Solved, "{info:?}");
    let s = solver.solution();
    let (dual, viol) = kkt_residual(&mut p, s);
    assert!(viol < 1e-6 && dual < 1e-5, "viol {viol} dual {dual}");
    let mut d = Vec::new();
    p.obstacle_values(&s.x, &mut d);
    for (k, v) in d.iter().enumerate() {
        let r = p.obstacles[k % 2].1;
        assert!(*v >= r * r - 1e-6, "node {} inside obstacle", k / 2);
    }
}

#[test]
fn large_trajectory_problem() {
    // ~3000 variables.
    let mut p = obstacle_problem(500);
    let x0 = p.straight_line();
    let (solver, info) = solve(&mut p, &x0, Settings::default());
    assert_eq!(info.status, Status::Solved, "{info:?}");
    let (dual, viol) = kkt_residual(&mut p, solver.solution());
    assert!(viol < 1e-6 && dual < 1e-5, "viol {viol} dual {dual}");
}

/// The adaptive barrier rule reaches the monotone rule's optimum (same KKT
/// point) on problems with bounds, inequalities, a large sparse equality
/// system and an obstacle avoided from an infeasible straight line; warm starts from the
/// solution stop within 3 iterations.
#[test]
fn adaptive_barrier_reaches_the_same_optima() {
    fn check<P: NlpProblem>(name: &str, p: &mut P, x0: &[f64]) {
        let mono = Settings { max_iter: 500, ..Default::default() };
        let (_, m) = solve(p, x0, mono.clone());
        assert_eq!(m.status, Status::Solved, "{name} monotone: {m:?}");
        for barrier in [Barrier::Adaptive, Barrier::AdaptiveWarm] {
            let settings = Settings { barrier, ..mono.clone() };
            let (mut solver, a) = solve(p, x0, settings);
            assert_eq!(a.status, Status::Solved, "{name} {barrier:?}: {a:?}");
            assert!(
                (a.objective - m.objective).abs() <= 1e-6 * m.objective.abs().max(1.0),
                "{name} {barrier:?}: f = {} vs monotone {}",
                a.objective,
                m.objective
            );
            let (dual, viol) = kkt_residual(p, solver.solution());
            assert!(viol < 1e-6 && dual < 1e-5, "{name} {barrier:?}: viol {viol} dual {dual}");
            let sol = solver.solution().clone();
            let w = solver.solve(p, &Start::Warm(&sol), &AtomicBool::new(false));
            assert_eq!(w.status, Status::Solved, "{name} {barrier:?} warm: {w:?}");
            assert!(w.iterations <= 3, "{name} {barrier:?}: warm start took {} iterations", w.iterations);
        }
    }
    check("hs071", &mut Hs071, &[1.0, 5.0, 5.0, 1.0]);
    let mut chain = Chain { links: 300, length: 2.0 };
    let x0 = chain.sagging_line(0.05);
    check("chain", &mut chain, &x0);
    let mut pm = obstacle_problem(41);
    let x0 = pm.straight_line();
    check("obstacle", &mut pm, &x0);
}
