//! Every shipped scenario (data/scenarios/S1-S6) solved by every method from
//! the straight-line guess, on the file's own node count and default
//! (adaptive) clearance: converged, dynamics satisfied, clear at the nodes
//! and between them, and the planned torques reproduce the planned states
//! when integrated by the plant integrator. Plus the thesis's flaw (clearance
//! at the nodes only lets S1 pass through the obstacle between nodes) and an
//! impossible scenario refused before any solve.

use std::path::PathBuf;

use horizon_ocp::{solve_scenario, ClearanceMode, Method, OcpError, Report, SolveOptions};
use horizon_scenario::{PrecheckError, Scenario};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn scenario(name: &str) -> Scenario {
    let file = root().join("data/scenarios").join(format!("{name}.toml"));
    let s = horizon_scenario::load(&file).unwrap_or_else(|e| panic!("{e}"));
    if let Err(p) = horizon_scenario::precheck(&s) {
        panic!("{}: pre-check failed: {p:?}", file.display());
    }
    s
}

fn solve(s: &Scenario, method: Method, mode: Option<ClearanceMode>) -> Report {
    let mut o = SolveOptions::from_section(&s.solver);
    o.method = method;
    if let Some(m) = mode {
        o.clearance.mode = m;
    }
    let r = solve_scenario(s, &o).unwrap_or_else(|e| panic!("{}: {e}", s.name));
    eprintln!(
        "| {} | {} | {} | {:?} | {:.6} | {} | {:.1e} | {:.5} | {:.5} | {:.2e} | {:.2e} | {:.0} |",
        s.name.split(':').next().unwrap_or(""),
        r.method_name(),
        r.nodes,
        r.status,
        r.objective,
        r.iterations,
        r.max_defect,
        r.node_clearance,
        r.continuous_clearance,
        r.replay.q_error,
        r.replay.qd_error,
        r.solve_time.as_secs_f64() * 1e3
    );
    r
}

/// Per-method bound on the replay error in q (rad): the transcription's own
/// discretisation error (as in crates/ocp/tests/scenarios.rs), not the solver's.
fn replay_bound(m: Method) -> f64 {
    match m {
        Method::Trapezoidal => 0.05,
        Method::HermiteSimpson => 5e-3,
        Method::Lgl => 5e-3,
        Method::Dmoc => 0.05,
    }
}

fn check(name: &str, method: Method) {
    let s = scenario(name);
    let r = solve(&s, method, None);
    let what = format!("{name} {} N={}", method.name(), r.nodes);
    assert_eq!(r.nodes, s.solver.nodes, "{what}: the file's node count");
    assert!(r.is_success(), "{what}: status {:?}", r.status);
    assert!(r.max_defect <= 1e-6, "{what}: max defect {:e}", r.max_defect);
    assert!(r.node_clearance >= -1e-6, "{what}: node clearance {}", r.node_clearance);
    assert!(r.continuous_clearance >= -1e-4, "{what}: continuous clearance {}", r.continuous_clearance);
    assert!(
        r.replay.q_error <= replay_bound(method),
        "{what}: replay error {:e} rad > {:e}",
        r.replay.q_error,
        replay_bound(method)
    );
    assert!(r.replay.q_error.is_finite() && r.replay.qd_error.is_finite(), "{what}: replay diverged");
    assert!(r.objective.is_finite() && r.objective >= 0.0, "{what}: objective {}", r.objective);
    assert_eq!(r.trajectory.len(), r.nodes, "{what}: one sample per node");
}

macro_rules! sweep {
    ($($test:ident: $scenario:literal, $method:expr;)*) => {
        $(
            #[test]
            fn $test() {
                check($scenario, $method);
            }
        )*
    };
}

sweep! {
    s1_trapezoidal: "s1", Method::Trapezoidal;
    s1_hermite_simpson: "s1", Method::HermiteSimpson;
    s1_lgl: "s1", Method::Lgl;
    s1_dmoc: "s1", Method::Dmoc;
    s2_trapezoidal: "s2", Method::Trapezoidal;
    s2_hermite_simpson: "s2", Method::HermiteSimpson;
    s2_lgl: "s2", Method::Lgl;
    s2_dmoc: "s2", Method::Dmoc;
    s3_trapezoidal: "s3", Method::Trapezoidal;
    s3_hermite_simpson: "s3", Method::HermiteSimpson;
    s3_lgl: "s3", Method::Lgl;
    s3_dmoc: "s3", Method::Dmoc;
    s4_trapezoidal: "s4", Method::Trapezoidal;
    s4_hermite_simpson: "s4", Method::HermiteSimpson;
    s4_lgl: "s4", Method::Lgl;
    s4_dmoc: "s4", Method::Dmoc;
    s5_trapezoidal: "s5", Method::Trapezoidal;
    s5_hermite_simpson: "s5", Method::HermiteSimpson;
    s5_lgl: "s5", Method::Lgl;
    s5_dmoc: "s5", Method::Dmoc;
    s6_trapezoidal: "s6", Method::Trapezoidal;
    s6_hermite_simpson: "s6", Method::HermiteSimpson;
    s6_lgl: "s6", Method::Lgl;
    s6_dmoc: "s6", Method::Dmoc;
}

#[test]
fn every_shipped_scenario_is_covered() {
    let mut names: Vec<String> = std::fs::read_dir(root().join("data/scenarios"))
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            (p.extension()? == "toml").then(|| p.file_stem().unwrap().to_string_lossy().into_owned())
        })
        .collect();
    names.sort();
    assert_eq!(names, ["s1", "s2", "s3", "s4", "s5", "s6"], "new scenario files need a line in sweep!");
}

/// The thesis's formulation: clearance at the nodes only. S1's solution is
/// clear at every node but its tip sweeps through the obstacle between two
/// of them; the default (adaptive) formulation does not.
#[test]
fn s1_nodes_only_passes_through_the_obstacle_between_nodes() {
    let s = scenario("s1");
    let r = solve(&s, Method::Trapezoidal, Some(ClearanceMode::NodesOnly));
    assert!(r.is_success(), "status {:?}", r.status);
    assert_eq!(r.check_points, 0, "nodes-only has no check points between nodes");
    assert!(r.node_clearance >= -1e-6, "clear at the nodes: {}", r.node_clearance);
    assert!(
        r.continuous_clearance < -1e-3,
        "nodes-only S1 should pass through the obstacle between nodes; continuous clearance {}",
        r.continuous_clearance
    );
    let fixed = solve(&s, Method::Trapezoidal, None);
    assert!(fixed.continuous_clearance >= -1e-4, "the default formulation is clear: {}", fixed.continuous_clearance);
}

/// The thesis's Experiment 2 taken literally: the obstacle is inside link 2's
/// ellipse at the start pose. Refused by the pre-check, and by the solver
/// entry point too (before any iteration).
#[test]
fn start_in_collision_is_refused_before_solving() {
    let file = root().join("crates/scenario/tests/fixtures/exp2-literal.toml");
    let s = horizon_scenario::load(&file).unwrap_or_else(|e| panic!("{e}"));
    let problems = horizon_scenario::precheck(&s).expect_err("the pre-check must refuse it");
    assert!(
        problems.iter().any(|p| matches!(p, PrecheckError::StartInCollision { link: 1, obstacle: 0, .. })),
        "{problems:?}"
    );
    let msg = problems.iter().map(|p| p.to_string()).collect::<Vec<_>>().join("; ");
    assert!(msg.contains("start pose") && msg.contains("link 2"), "{msg}");
    match solve_scenario(&s, &SolveOptions::from_section(&s.solver)) {
        Err(OcpError::Invalid(m)) => assert!(m.contains("start pose"), "{m}"),
        other => panic!("expected a refusal, got {:?}", other.map(|r| r.status)),
    }
}
