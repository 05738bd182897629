//! What a replan produces.

use horizon_arm::{ArmState, Joints};
use horizon_messages::{horizon_flags, status, Horizon};
use horizon_nlp::Status;

/// A solved horizon: node times and states, ready to publish.
#[derive(Clone, Debug)]
pub struct Plan {
    /// Absolute (run) time of the plan's first node.
    pub t0: f64,
    /// Node times relative to `t0`.
    pub t: Vec<f64>,
    /// Joint angles per node (rad).
    pub q: Vec<Joints>,
    /// Joint velocities per node (rad/s).
    pub qd: Vec<Joints>,
    /// Joint torques per node (N m).
    pub tau: Vec<Joints>,
    /// The measured state it was planned from.
    pub from: ArmState,
    /// The solver's status for this plan (a success or `SolvedElastic`).
    pub status: Status,
    /// Solved in elastic mode to escape an obstacle inside an ellipse.
    pub escape: bool,
    /// The problem as posed failed and this is the elastic retry's result
    /// ([`crate::PlannerSettings::retry_share`]): `status` is the retry's —
    /// `Solved`/`AlmostSolved` if its point violates no row (a solution of
    /// the problem as posed), else `SolvedElastic` (least-violating plan,
    /// not a success; `violation` says by how much).
    pub retried: bool,
    /// Largest constraint violation of the plan (clearance rows, in the
    /// normalised clearance h of the margin-inflated ellipses); within the
    /// solver's tolerance unless `status` is `SolvedElastic`.
    pub violation: f64,
    /// Along its densely sampled trajectory (8 points per interval) every
    /// link is clear of every predicted obstacle's own radius: the plan cuts
    /// at most into the planner's safety margin
    /// ([`crate::PlannerSettings::clearance_margin`]). Always true for a
    /// solved plan; for a `SolvedElastic` one it decides whether a controller
    /// may execute it (`horizon_flags::CLEAR_OF_OBSTACLES`).
    pub clear_of_obstacles: bool,
    /// The window's objective value at the plan.
    pub objective: f64,
    /// Solver iterations (of the retry too, if there was one).
    pub iterations: usize,
    /// Wall time of the solve (s).
    pub solve_time: f64,
}

impl Plan {
    /// Writes this plan into a [`Horizon`] message: joint count, nodes (at
    /// most [`horizon_messages::MAX_NODES`]), node times, start state, q, q̇
    /// and τ per node, `t0_ns` and `t0_ns + validity_ns`, the `HAS_TORQUE`
    /// flag, `CLEAR_OF_OBSTACLES` when [`Plan::clear_of_obstacles`], and the feedback gains with `HAS_GAINS` when `gains` were
    /// computed for this plan (same node count). The caller fills the header,
    /// status, sequence numbers and solver figures. No allocation.
    pub fn write_horizon(&self, h: &mut Horizon, n: usize, gains: Option<&crate::TvLqr>, t0_ns: u64, validity_ns: u64) {
        let nodes = self.t.len().min(horizon_messages::MAX_NODES);
        h.n = n as u32;
        h.nodes = nodes as u32;
        h.flags = horizon_flags::HAS_TORQUE;
        if self.clear_of_obstacles {
            h.flags |= horizon_flags::CLEAR_OF_OBSTACLES;
        }
        h.t0_ns = t0_ns;
        h.valid_until_ns = t0_ns + validity_ns;
        for i in 0..n {
            h.q0[i] = self.from.q[i];
            h.qd0[i] = self.from.qd[i];
        }
        for k in 0..nodes {
            h.t[k] = self.t[k];
            for i in 0..n {
                h.q[k][i] = self.q[k][i];
                h.qd[k][i] = self.qd[k][i];
                h.tau[k][i] = self.tau[k][i];
            }
        }
        if let Some(g) = gains.filter(|g| g.nodes() == nodes) {
            for k in 0..nodes {
                let gk = g.gain(k);
                h.gains[k][..gk.len()].copy_from_slice(gk);
            }
            h.flags |= horizon_flags::HAS_GAINS;
        }
    }
}

/// The result of one call to [`crate::RecedingHorizon::plan`].
// One outcome per replan, returned by value once: the size of `Planned` costs
// nothing measurable, and boxing it would change every caller's match
// (planner service, simulation, examples).
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum PlanOutcome {
    /// A plan to publish: solved, or an escape or retry plan with status
    /// `SolvedElastic` (least-violating, not a success).
    Planned(Plan),
    /// The cancellation flag was raised: the caller restarts with fresh data.
    Preempted {
        /// Solver iterations before the flag was seen (of both solves).
        iterations: usize,
    },
    /// The solver did not succeed (nor its elastic retry); nothing should be
    /// published. `status` is that of the first solve; `iterations` count both.
    Failed {
        /// The first solve's status.
        status: Status,
        /// Iterations of both solves.
        iterations: usize,
    },
}

/// Counters over a planner's life.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PlanStats {
    /// Calls to [`crate::RecedingHorizon::plan`].
    pub replans: u64,
    /// Replans that produced a plan to publish.
    pub planned: u64,
    /// Of the planned: escape plans (an obstacle inside an ellipse at the start).
    pub escapes: u64,
    /// Elastic retries after a failed solve ([`crate::PlannerSettings::retry_share`]).
    pub retries: u64,
    /// Of the planned: least-violating (`SolvedElastic`) plans from a retry.
    pub relaxed: u64,
    /// Replans cancelled by newer obstacle data.
    pub preempted: u64,
    /// Replans with nothing to publish.
    pub failed: u64,
    /// Solves started from the straight-line guess.
    pub cold_starts: u64,
    /// Solves started from the last good plan's shifted primal point, after
    /// a rebuild (new rows) or a failed solve (multipliers not trusted).
    pub primal_warm_starts: u64,
    /// Transcription + solver rebuilds (passive-link set or shape changed).
    pub rebuilds: u64,
    /// Whole-task guides solved ([`crate::PlannerSettings::guide`]), and of
    /// them those not solved or not clear (the windows then aim at the goal).
    pub guides: u64,
    /// Of the guides: those not solved or not clear.
    pub guide_failed: u64,
    /// Of the guides: those solved after a stall (at rest away from the goal
    /// past the deadline), each moving the deadline on, or because the
    /// obstacle data moved on from what the last one was planned with.
    pub reguides: u64,
    /// Guides solved elsewhere that arrived too far from the arm and were
    /// dropped (`GUIDE_ACCEPT`).
    pub guide_dropped: u64,
}

/// The [`Horizon::status`] code of a solver status: what `write_horizon`'s
/// caller puts in the message beside it.
pub fn status_code(s: Status) -> i32 {
    match s {
        Status::Unsolved => status::UNSOLVED,
        Status::Solved => status::SOLVED,
        Status::AlmostSolved => status::ALMOST_SOLVED,
        Status::SolvedElastic => status::SOLVED_ELASTIC,
        Status::Infeasible => status::INFEASIBLE,
        Status::RestorationFailed => status::RESTORATION_FAILED,
        Status::MaxIterations => status::MAX_ITERATIONS,
        Status::MaxTime => status::MAX_TIME,
        Status::Cancelled => status::CANCELLED,
        Status::NumericalError => status::NUMERICAL_ERROR,
        // The planner never sets `pause_at_central_point`.
        Status::Paused => status::UNSOLVED,
    }
}
