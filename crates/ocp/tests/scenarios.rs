//! S1 and S4 solved by every method: converged, dynamics satisfied, clear at
//! the nodes and between them, and the planned torques reproduce the plan
//! when integrated by the plant integrator.

mod common;

use common::*;
use horizon_ocp::{plan_scenario, solve_scenario, Method, Report, SolveOptions};

fn solve(s: &horizon_scenario::Scenario) -> Report {
    let opts = SolveOptions::from_section(&s.solver);
    let r = solve_scenario(s, &opts).unwrap();
    eprintln!(
        "{} {:>15} N={:>2}: {:?} J={:.6} iters={} rounds={} checks={} defect={:.1e} node_h={:.4} cont_h={:.4} replay: dq={:.2e} dqd={:.2e} h={:.4} vars={} cons={} jnnz={} hnnz={} t={:?}",
        s.name,
        r.method_name(),
        r.nodes,
        r.status,
        r.objective,
        r.iterations,
        r.rounds,
        r.check_points,
        r.max_defect,
        r.node_clearance,
        r.continuous_clearance,
        r.replay.q_error,
        r.replay.qd_error,
        r.replay.clearance,
        r.num_vars,
        r.num_cons,
        r.jacobian_nnz,
        r.hessian_nnz,
        r.solve_time
    );
    r
}

/// Per-method bound on the replay error in q (rad) — the transcription's own
/// discretisation error, not the solver's.
fn replay_bound(m: Method) -> f64 {
    match m {
        Method::Trapezoidal => 0.05,
        Method::HermiteSimpson => 5e-3,
        Method::Lgl => 5e-3,
        Method::Dmoc => 0.05,
    }
}

fn check(r: &Report, reference: f64) {
    assert!(r.is_success(), "{:?}", r.status);
    assert!(r.max_defect <= 1e-6, "defect {}", r.max_defect);
    assert!(r.node_clearance >= -1e-6, "node clearance {}", r.node_clearance);
    assert!(r.continuous_clearance >= -1e-4, "continuous clearance {}", r.continuous_clearance);
    assert!(
        r.replay.q_error <= replay_bound(r.method),
        "replay error {} > {}",
        r.replay.q_error,
        replay_bound(r.method)
    );
    // A local optimum of the same problem should not be far above CasADi's.
    assert!(r.objective <= 1.25 * reference, "objective {} vs reference {}", r.objective, reference);
}

#[test]
fn s1_trapezoidal() {
    check(&solve(&s1(Method::Trapezoidal, 12)), 0.487);
}
#[test]
fn s1_hermite_simpson() {
    check(&solve(&s1(Method::HermiteSimpson, 12)), 0.464);
}
#[test]
fn s1_lgl() {
    check(&solve(&s1(Method::Lgl, 12)), 0.464);
}
#[test]
fn s1_dmoc() {
    check(&solve(&s1(Method::Dmoc, 12)), 0.487);
}
#[test]
fn s4_trapezoidal() {
    check(&solve(&s4(Method::Trapezoidal, 24)), 0.0198);
}
#[test]
fn s4_hermite_simpson() {
    check(&solve(&s4(Method::HermiteSimpson, 24)), 0.0197);
}
#[test]
fn s4_lgl() {
    check(&solve(&s4(Method::Lgl, 24)), 0.0197);
}
#[test]
fn s4_dmoc() {
    check(&solve(&s4(Method::Dmoc, 24)), 0.0198);
}

/// The nodes-only round's pause at its central point (on by default) moves
/// on early when that trajectory already crosses the obstacle: the same
/// problem solved, as good an optimum, fewer iterations (S1 trapezoidal:
/// 58 without the pause, 53 with it; iteration counts are deterministic).
#[test]
fn homotopy_pause_saves_iterations_not_quality() {
    let s = s1(Method::Trapezoidal, 12);
    let on = SolveOptions::from_section(&s.solver);
    assert!(on.clearance.homotopy_pause, "the pause is the default");
    let mut off = on.clone();
    off.clearance.homotopy_pause = false;
    let (a, b) = (solve_scenario(&s, &on).unwrap(), solve_scenario(&s, &off).unwrap());
    check(&a, 0.4866);
    check(&b, 0.4866);
    assert!(a.iterations < b.iterations, "iterations with the pause {} vs without {}", a.iterations, b.iterations);
    assert!((a.objective - b.objective).abs() <= 1e-4 * b.objective, "J {} vs {}", a.objective, b.objective);
}

/// Every refinement round extends the previous round's KKT ordering instead
/// of running AMD. It changes only the factor's fill and rounding: the same
/// optimum in about the same iterations as with AMD every round.
#[test]
fn carried_ordering_changes_only_rounding() {
    let s = s1(Method::HermiteSimpson, 12);
    let on = SolveOptions::from_section(&s.solver);
    assert!(on.carry_ordering, "carrying is the default");
    let mut off = on.clone();
    off.carry_ordering = false;
    let (a, b) = (plan_scenario(&s, &on).unwrap(), plan_scenario(&s, &off).unwrap());
    assert!(a.is_success() && b.is_success(), "{:?} {:?}", a.status, b.status);
    assert!(a.rounds >= 3, "S1 Hermite-Simpson refines twice ({} rounds)", a.rounds);
    assert_eq!(a.carried_orderings, a.rounds - 1, "every round after the first carries");
    assert_eq!(b.carried_orderings, 0);
    assert_eq!(a.rounds, b.rounds);
    assert!(a.iterations.abs_diff(b.iterations) <= 2, "iterations {} vs {}", a.iterations, b.iterations);
    assert!((a.objective - b.objective).abs() <= 1e-6 * b.objective, "J {} vs {}", a.objective, b.objective);
}
