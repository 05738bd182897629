//! Exact Jacobian and Hessian of every transcription against central finite
//! differences, on a 2-link and a 3-link problem at a random point.

mod common;

use common::*;
use horizon_arm::{ArmState, Joints, Point};
use horizon_nlp::NlpProblem;
use horizon_ocp::{transcribe, CheckPlan, Effort, GoalPenalty, Method, Ocp, TerminalQuadratic, Transcription};
use horizon_scenario::{Goal, MovingObstacle, Profile, Reference};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

fn dense_jacobian(tr: &mut Transcription, x: &[f64]) -> Vec<Vec<f64>> {
    let s = tr.jacobian_structure();
    let mut v = vec![0.0; s.len()];
    tr.jacobian_values(x, &mut v);
    let mut d = vec![vec![0.0; tr.num_vars()]; tr.num_cons()];
    for (k, &(r, c)) in s.iter().enumerate() {
        d[r][c] += v[k];
    }
    d
}

/// ∇ₓ(σ f + λᵀ g) from the exact first derivatives.
fn lagrangian_gradient(tr: &mut Transcription, x: &[f64], sigma: f64, lambda: &[f64]) -> Vec<f64> {
    let mut g = vec![0.0; tr.num_vars()];
    tr.gradient(x, &mut g);
    g.iter_mut().for_each(|v| *v *= sigma);
    let j = dense_jacobian(tr, x);
    for (r, row) in j.iter().enumerate() {
        for (c, v) in row.iter().enumerate() {
            g[c] += lambda[r] * v;
        }
    }
    g
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs()).max(1.0)
}

fn check(mut tr: Transcription, seed: u64, label: &str) {
    let mut rng = SmallRng::seed_from_u64(seed);
    let nv = tr.num_vars();
    let m = tr.num_cons();
    let x: Vec<f64> = (0..nv).map(|_| rng.random_range(-1.0..1.0)).collect();
    let lambda: Vec<f64> = (0..m).map(|_| rng.random_range(-1.0..1.0)).collect();
    let sigma = 0.7;
    let eps: f64 = std::env::var("FD_EPS").ok().and_then(|v| v.parse().ok()).unwrap_or(1e-5);
    let tol = 1e-6;

    // Structure sanity.
    let hs = tr.hessian_structure();
    assert!(hs.iter().all(|&(r, c)| r >= c && r < nv), "{label}: Hessian structure not lower triangular");
    let js = tr.jacobian_structure();
    assert!(js.iter().all(|&(r, c)| r < m && c < nv), "{label}: Jacobian structure out of range");

    // Gradient.
    let mut grad = vec![0.0; nv];
    tr.gradient(&x, &mut grad);
    let mut xp = x.clone();
    for i in 0..nv {
        xp[i] = x[i] + eps;
        let fp = tr.objective(&xp);
        xp[i] = x[i] - eps;
        let fm = tr.objective(&xp);
        xp[i] = x[i];
        let fd = (fp - fm) / (2.0 * eps);
        assert!(close(grad[i], fd, tol), "{label}: gradient[{i}] = {} vs FD {fd}", grad[i]);
    }

    // Jacobian (dense comparison: also checks that the structure covers every nonzero).
    let jac = dense_jacobian(&mut tr, &x);
    let mut gp = vec![0.0; m];
    let mut gm = vec![0.0; m];
    for c in 0..nv {
        xp[c] = x[c] + eps;
        tr.constraints(&xp, &mut gp);
        xp[c] = x[c] - eps;
        tr.constraints(&xp, &mut gm);
        xp[c] = x[c];
        for r in 0..m {
            let fd = (gp[r] - gm[r]) / (2.0 * eps);
            assert!(close(jac[r][c], fd, tol), "{label}: J[{r}][{c}] = {} vs FD {fd}", jac[r][c]);
        }
    }

    // Hessian of the Lagrangian against FD of its exact gradient.
    let mut hv = vec![0.0; hs.len()];
    tr.hessian_values(&x, sigma, &lambda, &mut hv);
    let mut h = vec![vec![0.0; nv]; nv];
    for (k, &(r, c)) in hs.iter().enumerate() {
        h[r][c] += hv[k];
        if r != c {
            h[c][r] += hv[k];
        }
    }
    for c in 0..nv {
        xp[c] = x[c] + eps;
        let lp = lagrangian_gradient(&mut tr, &xp, sigma, &lambda);
        xp[c] = x[c] - eps;
        let lm = lagrangian_gradient(&mut tr, &xp, sigma, &lambda);
        xp[c] = x[c];
        for r in 0..nv {
            let fd = (lp[r] - lm[r]) / (2.0 * eps);
            assert!(close(h[r][c], fd, tol), "{label}: H[{r}][{c}] = {} vs FD {fd}", h[r][c]);
        }
    }
}

/// 2-link: S1 with a moving obstacle and soft goal terms (every cost term on).
fn two_link_ocp() -> Ocp {
    let s = s1(Method::Trapezoidal, 5);
    let mut ocp = Ocp::from_scenario(&s);
    ocp.obstacles.push(MovingObstacle {
        at: Point::new(0.3, 0.3),
        radius: 0.02,
        path: vec![(1.0, Point::new(0.2, 0.35)), (1.5, Point::new(0.1, 0.4))],
    });
    ocp.penalty = Some(GoalPenalty::soft(joints(&[0.3, 0.8]), joints(&[0.1, -0.1]), 2.0, 5.0, 3.0));
    ocp
}

/// 3-link with gravity, tracking, an obstacle in reach of every link, a goal,
/// and the receding-horizon planner's terms: a full terminal quadratic (with
/// q–q̇ coupling), the running goal weight from mid-horizon on, and a torque
/// effort beyond gravity.
fn three_link_ocp() -> Ocp {
    let mut rng = SmallRng::seed_from_u64(5);
    let mut p = [[0.0; 16]; 16];
    // P = AᵀA + I: symmetric positive definite, every entry nonzero.
    let a: Vec<Vec<f64>> = (0..6).map(|_| (0..6).map(|_| rng.random_range(-1.0..1.0)).collect()).collect();
    for i in 0..6 {
        for j in 0..6 {
            p[i][j] = (0..6).map(|k| a[k][i] * a[k][j]).sum::<f64>() + if i == j { 1.0 } else { 0.0 };
        }
    }
    let mut penalty = GoalPenalty::soft(joints(&[0.4, 0.1, -0.2]), Joints::zeros(), 1.0, 2.0, 1.0);
    penalty.path_from = 0.9;
    penalty.cost_to_go = Some(TerminalQuadratic { q: joints(&[0.3, 0.2, -0.1]), qd: joints(&[0.05, 0.0, -0.05]), p });
    let mut ocp = Ocp::from_parts(
        three_link(9.81),
        ArmState::new(joints(&[0.1, 0.2, 0.3]), Joints::zeros()),
        Goal { q: Some(joints(&[0.4, 0.1, -0.2])), qd: Some(Joints::zeros()) },
        Some(penalty),
        1.0,
        50.0,
        Some((Reference { from: Point::new(1.2, 0.3), to: Point::new(1.0, -0.2), profile: Profile::Linear }, 1.8)),
        vec![obstacle(0.6, 0.2), obstacle(0.96, 0.25)],
        0.0,
        1.8,
    );
    ocp.effort = Effort::BeyondGravity;
    ocp
}

fn run(method: Method, nodes: usize) {
    for (k, (ocp, name)) in [(two_link_ocp(), "2-link"), (three_link_ocp(), "3-link")].into_iter().enumerate() {
        let plan = CheckPlan::uniform(nodes - 1, 2);
        let tr = transcribe(&ocp, method, nodes, &plan, true).unwrap();
        assert!(tr.clearance_rows() > 0, "{name}: no clearance rows");
        check(tr, 17 + k as u64, &format!("{} {name}", method.name()));
    }
}

#[test]
fn trapezoidal_derivatives() {
    run(Method::Trapezoidal, 4);
}

#[test]
fn hermite_simpson_derivatives() {
    run(Method::HermiteSimpson, 4);
}

#[test]
fn lgl_derivatives() {
    run(Method::Lgl, 5);
}

#[test]
fn dmoc_derivatives() {
    run(Method::Dmoc, 5);
}
