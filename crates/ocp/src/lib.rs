//! horizon-ocp
pub mod clearance;
pub mod dmoc;
pub mod guess;
pub(crate) mod hermite_simpson;
pub(crate) mod kernels;
pub mod layout;
pub mod lgl;
pub mod problem;
pub mod report;
pub mod solve;
pub(crate) mod trapezoidal;
pub mod transcription;

pub use clearance::{CheckPlan, ClearanceMode, ClearanceOptions};
pub use horizon_scenario::Method;
pub use layout::{Combo, Layout, PointVars};
pub use problem::{GoalPenalty, Ocp};
pub use report::{Replay, Report, Sample};
pub use solve::{solve_ocp, solve_scenario, SolveOptions};
pub use transcription::Transcription;

/// Errors of this crate.
#[derive(Debug, thiserror::Error)]
pub enum OcpError {
    /// The problem cannot be posed (bad duration, start inside an obstacle, …).
    #[error("invalid problem: {0}")]
    Invalid(String),
    /// The solver could not be set up.
    #[error("solver setup failed: {0}")]
    Setup(String),
}

/// Smallest number of nodes a method accepts.
pub fn min_nodes(method: Method) -> usize {
    match method {
        Method::Dmoc | Method::Lgl => 3,
        _ => 2,
    }
}

/// Transcribes `ocp` with `method` on `nodes` nodes, with clearance rows at
/// the nodes (unless `node_rows` is false) and at the check points of `plan`.
pub fn transcribe(ocp: &Ocp, method: Method, nodes: usize, plan: &CheckPlan, node_rows: bool) -> Result<Transcription, OcpError> {
    if nodes < min_nodes(method) {
        return Err(OcpError::Invalid(format!("{} needs at least {} nodes, got {nodes}", method.name(), min_nodes(method))));
    }
    if !(ocp.duration.is_finite() && ocp.duration > 0.0) {
        return Err(OcpError::Invalid(format!("duration must be a positive number, got {}", ocp.duration)));
    }
    let mut tr = match method {
        Method::Trapezoidal => trapezoidal::build(ocp, nodes),
        Method::HermiteSimpson => hermite_simpson::build(ocp, nodes),
        Method::Lgl => lgl::build(ocp, nodes),
        Method::Dmoc => dmoc::build(ocp, nodes),
    };
    if plan.fractions.len() != tr.num_intervals() {
        return Err(OcpError::Invalid(format!(
            "check plan has {} intervals, the transcription {}",
            plan.fractions.len(),
            tr.num_intervals()
        )));
    }
    clearance::add_rows(&mut tr, ocp, plan, node_rows);
    tr.finalize();
    Ok(tr)
}
