//! Infeasible problems: detection, and least-violating solutions in
//! elastic mode.

mod common;

use std::sync::atomic::AtomicBool;

use common::*;
use horizon_nlp::{NlpProblem, Settings, Solver, Start, Status};

const INF: f64 = f64::INFINITY;

/// x₀ fixed at 0.5 by its bounds, constraint x₀² >= 1 cannot hold;
/// objective (x₁ − 1)². Least violation 0.75 at x₁ = 1.
struct FixedInside;

impl NlpProblem for FixedInside {
    fn num_vars(&self) -> usize {
        2
    }
    fn num_cons(&self) -> usize {
        2
    }
    fn bounds(&self, xl: &mut [f64], xu: &mut [f64], gl: &mut [f64], gu: &mut [f64]) {
        xl[0] = 0.5;
        xu[0] = 0.5;
        xl[1] = -INF;
        xu[1] = INF;
        gl[0] = 1.0;
        gu[0] = INF;
        // A satisfiable coupling constraint x₀ + x₁ <= 10.
        gl[1] = -INF;
        gu[1] = 10.0;
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        vec![(0, 0), (1, 0), (1, 1)]
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        vec![(0, 0), (1, 1)]
    }
    fn objective(&mut self, x: &[f64]) -> f64 {
        (x[1] - 1.0).powi(2)
    }
    fn gradient(&mut self, x: &[f64], g: &mut [f64]) {
        g[0] = 0.0;
        g[1] = 2.0 * (x[1] - 1.0);
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) {
        g[0] = x[0] * x[0];
        g[1] = x[0] + x[1];
    }
    fn jacobian_values(&mut self, x: &[f64], v: &mut [f64]) {
        v[0] = 2.0 * x[0];
        v[1] = 1.0;
        v[2] = 1.0;
    }
    fn hessian_values(&mut self, _: &[f64], s: f64, l: &[f64], v: &mut [f64]) {
        v[0] = 2.0 * l[0];
        v[1] = 2.0 * s;
    }
}

/// min x₀² + x₁² s.t. x₀ + x₁ >= 4 and x₀ + x₁ <= 2: inconsistent.
/// ℓ1-least-violating with minimal f: x = (1, 1), first row violated by 2.
struct Inconsistent {
    /// Pose both rows as equalities (x₀ + x₁ = 4 and x₀ + x₁ = 2).
    equalities: bool,
}

impl NlpProblem for Inconsistent {
    fn num_vars(&self) -> usize {
        2
    }
    fn num_cons(&self) -> usize {
        2
    }
    fn bounds(&self, xl: &mut [f64], xu: &mut [f64], gl: &mut [f64], gu: &mut [f64]) {
        xl.fill(-INF);
        xu.fill(INF);
        gl[0] = 4.0;
        gu[0] = INF;
        gl[1] = -INF;
        gu[1] = 2.0;
        if self.equalities {
            gu[0] = 4.0;
            gl[1] = 2.0;
        }
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        vec![(0, 0), (0, 1), (1, 0), (1, 1)]
    }
    fn hessian_structure(&self) -> Vec<(usize, usize)> {
        vec![(0, 0), (1, 1)]
    }
    fn objective(&mut self, x: &[f64]) -> f64 {
        x[0] * x[0] + x[1] * x[1]
    }
    fn gradient(&mut self, x: &[f64], g: &mut [f64]) {
        g[0] = 2.0 * x[0];
        g[1] = 2.0 * x[1];
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) {
        g[0] = x[0] + x[1];
        g[1] = x[0] + x[1];
    }
    fn jacobian_values(&mut self, _: &[f64], v: &mut [f64]) {
        v.fill(1.0);
    }
    fn hessian_values(&mut self, _: &[f64], s: f64, _: &[f64], v: &mut [f64]) {
        v.fill(2.0 * s);
    }
}

fn run<P: NlpProblem>(p: &mut P, x0: &[f64], elastic: bool) -> (Solver, horizon_nlp::Info) {
    let settings = Settings { elastic, max_iter: 500, ..Default::default() };
    let mut solver = Solver::new(p, settings).unwrap();
    let info = solver.solve(p, &Start::Cold(x0), &AtomicBool::new(false));
    (solver, info)
}

#[test]
fn fixed_state_inside_constraint_is_infeasible() {
    let (_, info) = run(&mut FixedInside, &[0.5, 0.0], false);
    assert!(!info.status.is_success(), "{info:?}");
    assert!(matches!(info.status, Status::Infeasible | Status::RestorationFailed), "{info:?}");
    assert!(info.primal_infeasibility > 0.7);
}

#[test]
fn fixed_state_inside_constraint_elastic() {
    let (solver, info) = run(&mut FixedInside, &[0.5, 0.0], true);
    assert_eq!(info.status, Status::SolvedElastic, "{info:?}");
    assert!((info.primal_infeasibility - 0.75).abs() < 1e-6, "{info:?}");
    assert!((info.elastic_violation - 0.75).abs() < 1e-5, "{info:?}");
    let x = &solver.solution().x;
    assert_eq!(x[0], 0.5);
    assert!((x[1] - 1.0).abs() < 1e-5, "x = {x:?}");
}

#[test]
fn inconsistent_constraints() {
    let mut p = Inconsistent { equalities: false };
    let (_, info) = run(&mut p, &[0.0, 0.0], false);
    assert!(!info.status.is_success(), "{info:?}");
    let (solver, info) = run(&mut p, &[0.0, 0.0], true);
    assert_eq!(info.status, Status::SolvedElastic, "{info:?}");
    assert!((info.primal_infeasibility - 2.0).abs() < 1e-5, "{info:?}");
    let x = &solver.solution().x;
    assert!((x[0] - 1.0).abs() < 1e-4 && (x[1] - 1.0).abs() < 1e-4, "x = {x:?}");
}

#[test]
fn elastic_on_feasible_problem_is_exact() {
    let (solver, info) = run(&mut Hs071, &[1.0, 5.0, 5.0, 1.0], true);
    assert_eq!(info.status, Status::Solved, "{info:?}");
    assert!((info.objective - 17.0140173).abs() < 1e-6);
    assert!(info.primal_infeasibility < 1e-6);
    assert!((solver.solution().lambda[0] + 0.55229366).abs() < 1e-4);
}

#[test]
fn robot_starts_inside_obstacle_elastic() {
    // The fixed initial state lies inside the obstacle: the obstacle
    // constraints at the first nodes cannot hold.
    let mut p = PointMass::rest_to_rest(31, 0.05, 10.0, 0.1, vec![([0.05, 0.0], 0.2)]);
    let x0 = p.straight_line();
    let (_, info) = run(&mut p, &x0, false);
    assert!(!info.status.is_success(), "{info:?}");

    let (solver, info) = run(&mut p, &x0, true);
    assert_eq!(info.status, Status::SolvedElastic, "{info:?}");
    let s = solver.solution();
    // Reported violation = independently computed max violation.
    let mut d = Vec::new();
    p.obstacle_values(&s.x, &mut d);
    let r2 = 0.2f64 * 0.2;
    let viol = d.iter().map(|v| (r2 - v).max(0.0)).fold(0.0, f64::max);
    assert!((info.primal_infeasibility - viol).abs() < 1e-7, "{} vs {viol}", info.primal_infeasibility);
    // At least the unavoidable violation of the fixed start node …
    assert!(viol >= r2 - 0.05f64.powi(2) - 1e-9);
    // … and the dynamics equalities (not elastic) and the goal hold.
    let m = p.num_cons();
    let mut g = vec![0.0; m];
    p.constraints(&s.x, &mut g);
    for v in &g[..4 * (p.nodes - 1)] {
        assert!(v.abs() < 1e-6);
    }
    // Nodes far from the start are outside the obstacle.
    for (k, v) in d.iter().enumerate().skip(20) {
        assert!(*v >= r2 - 1e-6, "node {k}");
    }
}

#[test]
fn inconsistent_equalities_elastic() {
    let mut p = Inconsistent { equalities: true };
    let settings = Settings { elastic: true, elastic_equalities: true, ..Default::default() };
    let mut solver = Solver::new(&p, settings).unwrap();
    let info = solver.solve(&mut p, &Start::Cold(&[0.0, 0.0]), &AtomicBool::new(false));
    assert_eq!(info.status, Status::SolvedElastic, "{info:?}");
    // Any t = x₀ + x₁ in [2, 4] violates by 2 in total; f prefers t = 2.
    assert!((info.primal_infeasibility - 2.0).abs() < 1e-5, "{info:?}");
    assert!((info.elastic_violation - 2.0).abs() < 1e-4, "{info:?}");
    let x = &solver.solution().x;
    assert!((x[0] - 1.0).abs() < 1e-4 && (x[1] - 1.0).abs() < 1e-4, "x = {x:?}");
}
