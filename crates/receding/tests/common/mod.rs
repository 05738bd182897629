//! Helpers the closed-loop tests of the planner share: the data folder,
//! the obstacle estimates of a scenario and a plan's reference.
#![allow(dead_code)]

use std::path::PathBuf;

use horizon_arm::{hermite, Joints};
use horizon_receding::{ObstacleEstimate, Plan};
use horizon_scenario::Scenario;

/// A file under the repository's `data/`.
pub fn data(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../data").join(path)
}

/// The scenario's obstacles as the planner's estimates at time `t`.
pub fn estimates(s: &Scenario, t: f64) -> Vec<ObstacleEstimate> {
    s.obstacles.iter().map(|o| ObstacleEstimate::sampled(o, t, 0.01)).collect()
}

/// Reference (q, q̇, τ) of a plan at absolute time t: cubic Hermite on q.
pub fn reference(plan: &Plan, t: f64) -> (Joints, Joints, Joints) {
    let s = (t - plan.t0).clamp(0.0, *plan.t.last().unwrap());
    let k = plan.t.partition_point(|&tk| tk <= s).clamp(1, plan.t.len() - 1) - 1;
    let h = plan.t[k + 1] - plan.t[k];
    let u = (s - plan.t[k]) / h;
    let [h00, h10, h01, h11] = hermite::basis(u);
    let q = plan.q[k] * h00 + plan.qd[k] * (h10 * h) + plan.q[k + 1] * h01 + plan.qd[k + 1] * (h11 * h);
    let qd = plan.qd[k] * (1.0 - u) + plan.qd[k + 1] * u;
    let tau = plan.tau[k] * (1.0 - u) + plan.tau[k + 1] * u;
    (q, qd, tau)
}
