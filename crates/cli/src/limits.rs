//! The bounds of the command line's counts, durations and rates, checked by
//! clap's value parsers (so before anything is loaded or started) or right
//! after the files are loaded when a bound depends on them, and refused with
//! exit 2 naming the flag and the bound.
//!
//! The solver bounds are the ones the scenario files' `[solver]` keys get
//! (horizon-scenario's `limits` module and `docs/limits.md`: `--nodes` is
//! `solver.nodes`, and so on), chosen from what the program does on the
//! machine class it targets, 2 cores and 24 GiB, measured with the release
//! build on S1 (two links):
//!
//! - `--nodes` ≤ 5000 with a sparse method (trapezoidal: 1000 nodes 0.4 s,
//!   5000 nodes 4.9 s and 130 MB, 10 000 nodes 15 s; DMOC 5000: 11 s; six
//!   links cost several times more), ≤ 200 with LGL, which is dense over
//!   the nodes (150: 9 s, 200: 22 s, 500: more than 5 minutes).
//! - `--clearance-points` ≤ 32 per interval (the adaptive mode uses at most
//!   24) and (N − 1)·K ≤ 100 000 check points in all (10 000 nodes × 16
//!   points: 8 s, 0.5 GB; × 64: more than 5 minutes at 1.5 GB).
//! - `--tolerance` in [1e-12, 0.1]: S1–S6 all reach `solved` at 1e-12; at
//!   1e-14 two end in `numerical_error` (the scaled KKT error is at rounding
//!   level); above 0.1 a tolerance accepts nonsense.
//! - `--max-iterations` ≤ 10 000: 20× the default 500; an interior-point
//!   solve that has not converged by then will not.
//! - `horizon compare --nodes` ≤ 2500 (half the solver's bound: the default
//!   reference solves on twice the largest count), at most 32 counts.
//! - `horizon run --duration` ≤ 24 h: a run's memory does not grow with its
//!   length (fixed histograms; the plant records at most 2 M rows), and the
//!   services take the same bound (`horizon_service::MAX_DURATION_S`).
//! - `--stall SERVICE@T:MS`: T within the run, MS ≤ 10 000 (a 10 s freeze is
//!   already past every timeout of the set), at most 64 stalls.

use horizon_ocp::Method;

// The solver bounds are the files' (`solver.nodes`, `solver.clearance_points`,
// `solver.max_iterations`, `solver.tolerance`): one source of truth.
pub use horizon_scenario::limits::{
    MAX_CHECK_POINTS, MAX_CLEARANCE_POINTS, MAX_ITERATIONS, MAX_LGL_NODES, MAX_SOLVER_NODES, MAX_TOLERANCE, MIN_NODES,
    MIN_TOLERANCE,
};
/// Largest node count of `horizon compare --nodes` (the default reference
/// solves on twice the largest).
pub const MAX_COMPARE_NODES: usize = MAX_SOLVER_NODES / 2;
// compare's default reference (twice the largest count) stays within the
// solver's bound.
const _: () = assert!(2 * MAX_COMPARE_NODES <= MAX_SOLVER_NODES);
/// Most node counts in `horizon compare --nodes`.
pub const MAX_COMPARE_COUNTS: usize = 32;
/// Longest run (s): `horizon run --duration`, the services' `--duration`.
pub const MAX_RUN_S: f64 = horizon_service::MAX_DURATION_S;
/// Longest injected stall (ms).
pub const MAX_STALL_MS: f64 = 10_000.0;
/// Most `--stall` flags.
pub const MAX_STALLS: usize = 64;

/// Most nodes `method` takes.
pub fn max_nodes(method: Method) -> usize {
    match method {
        Method::Lgl => MAX_LGL_NODES,
        _ => MAX_SOLVER_NODES,
    }
}

pub use horizon_service::{real, show_number, whole};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_command_line_and_the_files_share_their_bounds() {
        // `horizon run --duration` and the services' `--duration` are `[run] duration`'s bound.
        assert_eq!(MAX_RUN_S, horizon_scenario::limits::MAX_RUN_S);
        // LGL's cap is the files' per-method cap.
        assert_eq!(max_nodes(Method::Lgl), horizon_scenario::limits::max_nodes(horizon_scenario::Method::Lgl));
        assert_eq!(
            max_nodes(Method::Trapezoidal),
            horizon_scenario::limits::max_nodes(horizon_scenario::Method::Trapezoidal)
        );
    }

    #[test]
    fn the_file_bounds_are_the_messages_capacities() {
        // A horizon or an obstacle set the loader accepts fits in its message.
        assert_eq!(horizon_scenario::limits::MAX_RHC_NODES, horizon_messages::MAX_NODES);
        assert_eq!(horizon_scenario::limits::MAX_OBSTACLES, horizon_messages::MAX_OBSTACLES);
    }
}
