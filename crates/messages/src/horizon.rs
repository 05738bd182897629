//! [`Horizon`]: the planner's trajectory for the controller — nodes of
//! (t, q, q̇, τ) and optional feedback gains — with the solver's [`status`]
//! code and the [`horizon_flags`] that say what the plan carries and whether
//! it may be executed.

use iceoryx2::prelude::*;

use crate::{Header, MAX_GAINS, MAX_JOINTS, MAX_NODES};

/// Solver status codes in a [`Horizon`] (mirroring `horizon_nlp::Status`).
/// Zero means "unsolved", so a zeroed message is never a success.
pub mod status {
    /// Not solved (also: a zeroed message).
    pub const UNSOLVED: i32 = 0;
    /// Converged within the solver's tolerance.
    pub const SOLVED: i32 = 1;
    /// Converged to the solver's acceptable tolerance only.
    pub const ALMOST_SOLVED: i32 = 2;
    /// A least-violating plan from the solver's elastic mode: it violates
    /// some constraint of the problem as posed (see [`is_executable`]).
    pub const SOLVED_ELASTIC: i32 = 3;
    /// The problem was found (locally) infeasible.
    pub const INFEASIBLE: i32 = 4;
    /// The feasibility restoration phase made no progress.
    pub const RESTORATION_FAILED: i32 = 5;
    /// The iteration limit was reached without convergence.
    pub const MAX_ITERATIONS: i32 = 6;
    /// The solve's time budget ran out.
    pub const MAX_TIME: i32 = 7;
    /// The solve was cancelled (preempted by newer obstacle data).
    pub const CANCELLED: i32 = 8;
    /// Non-finite values or a KKT system that could not be regularised.
    pub const NUMERICAL_ERROR: i32 = 9;
    /// Whether the solve succeeded on the problem as posed.
    pub fn is_success(code: i32) -> bool {
        code == SOLVED || code == ALMOST_SOLVED
    }
    /// Whether a horizon with this status and these
    /// [`horizon_flags`](crate::horizon_flags) may be executed: a success, or
    /// a least-violating (`SOLVED_ELASTIC`) plan that the planner found clear
    /// of the obstacles themselves (`CLEAR_OF_OBSTACLES`: it cuts only into
    /// the planner's safety margin). Braking in the path of a moving obstacle
    /// is worse than such a plan; a plan that enters an obstacle is never run.
    pub fn is_executable(code: i32, flags: u32) -> bool {
        is_success(code) || (code == SOLVED_ELASTIC && flags & crate::horizon_flags::CLEAR_OF_OBSTACLES != 0)
    }
}

/// Flag bits of a [`Horizon`].
pub mod horizon_flags {
    /// The planner also sent time-varying feedback gains ([`Horizon::gains`]):
    /// per node an n × 2n matrix K_k, row-major, acting on the error
    /// [q_ref − q; q̇_ref − q̇] (τ = τ_ref + K·e). Without this bit the gains
    /// are meaningless (zero) and a controller uses its own PD law.
    ///
    /// [`Horizon::gains`]: crate::Horizon::gains
    pub const HAS_GAINS: u32 = 1;
    /// The node torques are a valid feed-forward (dynamically consistent).
    pub const HAS_TORQUE: u32 = 2;
    /// Along the plan's densely sampled trajectory every link is clear of
    /// every predicted obstacle's own radius (the planner checked it; a
    /// solved plan always has it). On a `SOLVED_ELASTIC` horizon it means the
    /// violation is within the planner's safety margin, and the horizon may
    /// be executed ([`crate::status::is_executable`]).
    pub const CLEAR_OF_OBSTACLES: u32 = 4;
}

/// A planned trajectory: `nodes` nodes of (t, q, q̇, τ) for `n` joints.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("horizon::Horizon")]
pub struct Horizon {
    /// Sequence number and stamps; the origin is that of the joint state the
    /// plan started from.
    pub header: Header,
    /// Number of joints.
    pub n: u32,
    /// Number of nodes in use (≥ 2 to be valid).
    pub nodes: u32,
    /// [`status`] code of the solve.
    pub status: i32,
    /// [`horizon_flags`] bits.
    pub flags: u32,
    /// Seq of the [`JointState`](crate::JointState) the plan started from.
    pub state_seq: u64,
    /// Seq of the [`ObstacleSet`](crate::ObstacleSet) the plan avoided.
    pub obstacle_seq: u64,
    /// `CLOCK_MONOTONIC` ns of node time 0.
    pub t0_ns: u64,
    /// `CLOCK_MONOTONIC` ns after which the plan must not be executed
    /// (0: the controller's default validity after `t0_ns`).
    pub valid_until_ns: u64,
    /// Wall time of the solve (ns).
    pub solve_ns: u64,
    /// Solver iterations.
    pub iterations: u32,
    /// Explicit padding (always 0), so the layout has no implicit hole.
    pub _pad: u32,
    /// The measured joint angles the plan was planned from (rad).
    pub q0: [f64; MAX_JOINTS],
    /// The measured joint velocities the plan was planned from (rad/s).
    pub qd0: [f64; MAX_JOINTS],
    /// Node times (s after `t0_ns`), strictly increasing.
    pub t: [f64; MAX_NODES],
    /// Joint angles per node (rad).
    pub q: [[f64; MAX_JOINTS]; MAX_NODES],
    /// Joint velocities per node (rad/s): the slopes of the controller's
    /// cubic Hermite interpolation of q.
    pub qd: [[f64; MAX_JOINTS]; MAX_NODES],
    /// Joint torques per node (N m), a feed-forward with [`horizon_flags::HAS_TORQUE`].
    pub tau: [[f64; MAX_JOINTS]; MAX_NODES],
    /// Feedback gains per node (valid with [`horizon_flags::HAS_GAINS`]):
    /// `gains[k][r * 2n + c]` is row r (joint torque r), column c of the
    /// n × 2n matrix K_k; columns 0..n act on q_ref − q, n..2n on q̇_ref − q̇
    /// (N m/rad, N m s/rad). Entries past n·2n are zero.
    pub gains: [[f64; MAX_GAINS]; MAX_NODES],
}

impl Horizon {
    /// Entry (row `r`, column `c`) of node `k`'s gain matrix for `n` joints.
    #[inline]
    pub fn gain(&self, k: usize, n: usize, r: usize, c: usize) -> f64 {
        self.gains[k][r * 2 * n + c]
    }
    /// Copies `src` into `self` without touching the unused tail of the node
    /// arrays: the fixed fields, then rows `..nodes` of `t`, `q`, `qd`, `tau`,
    /// and of `gains` only if `src` has [`horizon_flags::HAS_GAINS`]. Rows past
    /// `nodes` keep whatever they held (every reader stops at `nodes`). The
    /// whole message is ~150 KiB, so this keeps the controller's copy of a
    /// 16-node plan to a few KiB. No allocation.
    pub fn copy_used_from(&mut self, src: &Horizon) {
        let m = (src.nodes as usize).min(MAX_NODES);
        self.header = src.header;
        self.n = src.n;
        self.nodes = src.nodes;
        self.status = src.status;
        self.flags = src.flags;
        self.state_seq = src.state_seq;
        self.obstacle_seq = src.obstacle_seq;
        self.t0_ns = src.t0_ns;
        self.valid_until_ns = src.valid_until_ns;
        self.solve_ns = src.solve_ns;
        self.iterations = src.iterations;
        self._pad = src._pad;
        self.q0 = src.q0;
        self.qd0 = src.qd0;
        self.t[..m].copy_from_slice(&src.t[..m]);
        self.q[..m].copy_from_slice(&src.q[..m]);
        self.qd[..m].copy_from_slice(&src.qd[..m]);
        self.tau[..m].copy_from_slice(&src.tau[..m]);
        if src.flags & horizon_flags::HAS_GAINS != 0 {
            self.gains[..m].copy_from_slice(&src.gains[..m]);
        }
    }
    /// An all-zero horizon (status UNSOLVED, no nodes), boxed: ~150 KiB is too
    /// big to pass around on the stack. Setup-time only (it allocates).
    pub fn boxed_zeroed() -> Box<Horizon> {
        // SAFETY: every field is an integer, a float or an array of them, for
        // which the all-zero bit pattern is a valid value.
        unsafe {
            let layout = std::alloc::Layout::new::<Horizon>();
            let p = std::alloc::alloc_zeroed(layout) as *mut Horizon;
            if p.is_null() {
                std::alloc::handle_alloc_error(layout);
            }
            Box::from_raw(p)
        }
    }
    /// Sets every field to zero, in place.
    pub fn clear(&mut self) {
        // SAFETY: as in `boxed_zeroed`.
        unsafe { core::ptr::write_bytes(self as *mut Horizon, 0, 1) }
    }
    /// Absolute (monotonic ns) time of node k.
    pub fn node_ns(&self, k: usize) -> u64 {
        self.t0_ns.saturating_add((self.t[k] * 1e9) as u64)
    }
    /// Monotonic ns of the last node.
    pub fn end_ns(&self) -> u64 {
        let m = (self.nodes as usize).clamp(1, MAX_NODES);
        self.node_ns(m - 1)
    }
}
