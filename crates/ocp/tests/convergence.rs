//! Convergence order on a smooth obstacle-free problem (S1 without its
//! obstacle): objective error against a fine LGL reference at several N.

mod common;

use common::*;
use horizon_ocp::{solve_scenario, ClearanceMode, Method, SolveOptions};

fn objective(method: Method, nodes: usize) -> f64 {
    let mut s = s1(method, nodes);
    s.obstacles.clear();
    let mut o = SolveOptions::from_section(&s.solver);
    o.tolerance = 1e-11;
    o.constraint_tolerance = 1e-12;
    o.clearance.mode = ClearanceMode::NodesOnly;
    let r = solve_scenario(&s, &o).unwrap();
    assert!(r.is_success(), "{} N={nodes}: {:?}", method.name(), r.status);
    r.objective
}

fn reference() -> f64 {
    objective(Method::Lgl, 36)
}

/// Observed orders log2(e(h)/e(h/2)) for node counts with halving steps.
fn orders(method: Method, nodes: &[usize], j_ref: f64) -> (Vec<f64>, Vec<f64>) {
    let errs: Vec<f64> = nodes.iter().map(|&n| (objective(method, n) - j_ref).abs()).collect();
    let ord = errs.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    eprintln!("{}: N={nodes:?} errors={errs:?} orders={ord:.3?}", method.name());
    (errs, ord)
}

#[test]
fn convergence_orders() {
    let j_ref = reference();
    // Node counts 1 + 2^k·m: the step halves each time.
    let (_, trap) = orders(Method::Trapezoidal, &[9, 17, 33], j_ref);
    let (_, dmoc) = orders(Method::Dmoc, &[9, 17, 33], j_ref);
    let (hs_err, hs) = orders(Method::HermiteSimpson, &[9, 17, 33], j_ref);
    for (name, ord, lo, hi) in [("trapezoidal", &trap, 1.6, 2.6), ("dmoc", &dmoc, 1.6, 2.6)] {
        let last = *ord.last().unwrap();
        assert!(last > lo && last < hi, "{name}: order {last} not ≈ 2");
    }
    let last = *hs.last().unwrap();
    assert!(last > 3.3 && last < 5.0, "hermite-simpson: order {last} not ≈ 4");
    // LGL: spectral — the error falls faster than any fixed power: from 8 to
    // 16 nodes it drops by far more than a 4th-order method's 2^4.
    let e8 = (objective(Method::Lgl, 8) - j_ref).abs();
    let e12 = (objective(Method::Lgl, 12) - j_ref).abs();
    let e16 = (objective(Method::Lgl, 16) - j_ref).abs();
    eprintln!("lgl: errors N=8 {e8:.3e} N=12 {e12:.3e} N=16 {e16:.3e}");
    assert!(e16 < e8 / 1e3, "lgl not spectral: {e8:e} → {e16:e}");
    assert!(e16 < hs_err[2], "lgl with 16 nodes ({e16:e}) should beat HS with 17 ({:e})", hs_err[2]);
}
