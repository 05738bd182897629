//! One cold solve of the scaling bench's problems (`benches/scaling.rs`),
//! for deterministic instruction counts under callgrind: (a) S4's 2-link
//! task, trapezoidal, nodes-only clearance, at `NODES` (default 16); or (b)
//! with `LINKS=<n>` the n-link problem of `links_trace` (default arm,
//! N = 16). Prints status, iterations and factorisations.
//!
//! Run: `NODES=64 valgrind --tool=callgrind
//! --toggle-collect='horizon_nlp::solver::Solver::solve' (the exact name: a glob also toggles at solve_direction)
//! target/release/examples/scaling_profile` (Solver::new, i.e. the symbolic
//! analysis, is outside the toggle, as in the bench).

use std::sync::atomic::AtomicBool;

use horizon_arm::ArmState;
use horizon_bench::{joints, scaling_problem_2link, uniform_arm};
use horizon_nlp::{Settings, Solver, Start};
use horizon_ocp::{guess, transcribe, CheckPlan, Method, Ocp};
use horizon_scenario::Goal;

fn main() {
    let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<usize>().ok());
    let (mut tr, x0, what) = match env("LINKS") {
        Some(n) => {
            // The problem of benches/scaling.rs (b).
            let start = ArmState::new(joints(n, 0.0), joints(n, 0.0));
            let mut goal_q = joints(n, 0.0);
            for i in 0..n {
                goal_q[i] = 0.5 / n as f64 * (i as f64 + 1.0);
            }
            let goal = Goal { q: Some(goal_q), qd: Some(joints(n, 0.0)) };
            let ocp = Ocp::from_parts(uniform_arm(n), start, goal, None, 1.0, 0.0, None, Vec::new(), 0.0, 1.0);
            let tr = transcribe(&ocp, Method::Trapezoidal, 16, &CheckPlan::nodes_only(15), true).unwrap();
            let x0 = guess::straight_line(&tr, &ocp);
            (tr, x0, format!("n={n} N=16"))
        }
        None => {
            let nodes = env("NODES").unwrap_or(16);
            let (_ocp, tr, x0) = scaling_problem_2link(nodes);
            (tr, x0, format!("n=2 N={nodes}"))
        }
    };
    let mut solver = Solver::new(&tr, Settings { tolerance: 1e-6, ..Default::default() }).unwrap();
    let info = solver.solve(&mut tr, &Start::Cold(&x0), &AtomicBool::new(false));
    println!(
        "{what}: {:?} iterations {} factorisations {} objective {:.6e}",
        info.status, info.iterations, info.factorizations, info.objective
    );
}
