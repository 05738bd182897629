//! Tests of the crate as a whole: the clearance rows a transcription gets
//! (and the margin the one-shot solve puts on them), the methods'
//! interpolants and `update`'s structure checks.

use std::f64::consts::PI;
use std::sync::atomic::AtomicBool;

use horizon_arm::{Arm, ArmState, Joints, Point};
use horizon_nlp::{Settings, Solver, Start};
use horizon_scenario::{Goal, Method, MovingObstacle};

use crate::clearance::{CheckPlan, ClearanceMode};
use crate::problem::Ocp;
use crate::transcription::{transcribe_with, Transcription};
use crate::{guess, GoalPenalty, OcpError, TranscribeOptions};

fn arm() -> Arm {
    Arm::thesis_two_link(0.0)
}

fn ocp(obstacles: &[(f64, f64)]) -> Ocp {
    let mut start = ArmState::default();
    start.q[1] = PI / 3.0;
    let mut goal = Joints::zeros();
    goal[0] = PI / 4.0;
    goal[1] = PI / 4.0;
    Ocp::from_parts(
        arm(),
        start,
        Goal::default(),
        Some(GoalPenalty::soft(goal, Joints::zeros(), 50.0, 200.0, 10.0)),
        1.0,
        0.0,
        None,
        obstacles
            .iter()
            .map(|&(x, y)| MovingObstacle { at: Point::new(x, y), radius: 0.0, path: Vec::new() })
            .collect(),
        0.0,
        0.6,
    )
}

/// The dense check's q-only interpolation is bitwise the full one's q.
#[test]
fn interpolate_q_is_interpolate_s_q() {
    let o = ocp(&[(0.5, 0.5)]);
    for method in Method::ALL {
        let tr = transcribe_with(&o, method, 8, &CheckPlan::nodes_only(7), TranscribeOptions::default()).unwrap();
        let x: Vec<f64> = (0..tr.rows.x_lo.len()).map(|i| (i as f64 * 0.37).sin()).collect();
        for k in 0..tr.num_intervals() {
            for s in [0.0, 0.13, 0.5, 0.871, 1.0] {
                let full = tr.interpolate(&x, k, s).0;
                let q = tr.interpolate_q(&x, k, s);
                for i in 0..o.n() {
                    assert_eq!(q[i].to_bits(), full[i].to_bits(), "{method:?} k={k} s={s} joint {i}");
                }
            }
        }
    }
}

/// Adaptive mode puts `check_margin` on the rows between nodes only;
/// `Fixed` (the baseline's constraint set) keeps h >= 0 everywhere.
#[test]
fn check_margin_on_rows_between_nodes() {
    let o = ocp(&[(0.0, 0.5)]);
    let plan = CheckPlan::uniform(7, 2);
    let mut opts = crate::SolveOptions { nodes: 8, ..Default::default() };
    let tr = crate::solve::transcribe_plan(&o, &opts, &plan).unwrap();
    assert!(tr.rows.clearance.iter().any(|c| c.at_node) && tr.rows.clearance.iter().any(|c| !c.at_node));
    for c in &tr.rows.clearance {
        let want = if c.at_node { 0.0 } else { opts.clearance.check_margin };
        assert_eq!(tr.rows.g_lo[c.row], want);
    }
    assert!(opts.clearance.check_margin > 0.0);
    opts.clearance.mode = ClearanceMode::Fixed(2);
    let tr = crate::solve::transcribe_plan(&o, &opts, &plan).unwrap();
    assert!(tr.rows.clearance.iter().all(|c| tr.rows.g_lo[c.row] == 0.0));
}

/// Rows for every link keep the structure fixed when an obstacle comes into
/// reach of a passive link, and do not change the optimum.
#[test]
fn all_links_keeps_structure_and_optimum() {
    let (nodes, checks) = (8, 2);
    let plan = CheckPlan::uniform(nodes - 1, checks);
    // (0, 0.5): out of reach of link 1 (its ellipse reaches 0.417 m), in reach of link 2.
    let far = ocp(&[(0.0, 0.5)]);
    assert!(
        !far.arm.link_can_reach(0, &far.obstacle_at(0, 0.0)) && far.arm.link_can_reach(1, &far.obstacle_at(0, 0.0))
    );
    let opts = |all_links| TranscribeOptions { node_rows: true, all_links };
    let mut some = transcribe_with(&far, Method::Trapezoidal, nodes, &plan, opts(false)).unwrap();
    let mut all = transcribe_with(&far, Method::Trapezoidal, nodes, &plan, opts(true)).unwrap();
    // Per link: every node but the (fixed) start, and the check points.
    let per_link = (nodes - 1) + (nodes - 1) * checks;
    assert_eq!(some.clearance_rows(), per_link);
    assert!(some.rows.clearance.iter().all(|c| c.link == 1));
    assert_eq!(all.clearance_rows(), 2 * per_link);
    assert!(all.all_links() && !some.all_links());

    // The same optimum.
    let cancel = AtomicBool::new(false);
    let solve = |tr: &mut Transcription| {
        let mut s = Solver::new(tr, Settings { tolerance: 1e-8, ..Default::default() }).unwrap();
        let info = s.solve(tr, &Start::Cold(&guess::straight_line(tr, &far)), &cancel);
        assert!(info.status.is_success(), "{:?}", info.status);
        (info.objective, s.solution().x.clone())
    };
    let (fa, xa) = solve(&mut some);
    let (fb, xb) = solve(&mut all);
    assert!((fa - fb).abs() <= 1e-6 * (1.0 + fa.abs()), "objective {fa} vs {fb}");
    let dx = xa.iter().zip(&xb).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(dx < 1e-4, "solutions differ by {dx}");

    // The obstacle moves into reach of link 1: only the all-links
    // transcription keeps its structure.
    let near = ocp(&[(0.0, 0.3)]);
    assert!(near.arm.link_can_reach(0, &near.obstacle_at(0, 0.0)));
    assert!(matches!(some.update(&near), Err(OcpError::StructureChanged(_))));
    all.update(&near).unwrap();
    assert!(all.rows.clearance.iter().all(|c| c.obstacle.at == Point::new(0.0, 0.3)));
    // A different obstacle count is a structure change either way.
    assert!(matches!(all.update(&ocp(&[(0.0, 0.5), (0.4, 0.4)])), Err(OcpError::StructureChanged(_))));
}

/// Switching a cost term with a Hessian block on or off (here the path
/// penalty, then the goal penalty as a whole) changes the Hessian's
/// structure: `update` refuses it, and the Hessian still has one value
/// per slot after an update it accepts.
#[test]
fn update_refuses_cost_terms_switched_on_or_off() {
    let base = ocp(&[(0.5, 0.5)]);
    let mut tr =
        transcribe_with(&base, Method::Trapezoidal, 8, &CheckPlan::nodes_only(7), TranscribeOptions::default())
            .unwrap();
    let mut no_path = base.clone();
    no_path.penalty.as_mut().unwrap().w_path = 0.0;
    assert!(matches!(tr.update(&no_path), Err(OcpError::StructureChanged(_))));
    let mut no_penalty = base.clone();
    no_penalty.penalty = None;
    assert!(matches!(tr.update(&no_penalty), Err(OcpError::StructureChanged(_))));
    // Another weight of the same terms is fine.
    let mut heavier = base.clone();
    heavier.penalty.as_mut().unwrap().w_path = 80.0;
    tr.update(&heavier).unwrap();
    let x: Vec<f64> = (0..tr.rows.x_lo.len()).map(|i| 0.1 * (i as f64).cos()).collect();
    let lambda = vec![0.5; tr.rows.g_lo.len()];
    let mut h = vec![0.0f64; tr.hessian_nnz()];
    horizon_nlp::NlpProblem::hessian_values(&mut tr, &x, 1.0, &lambda, &mut h);
    assert!(h.iter().all(|v| v.is_finite()));
}
