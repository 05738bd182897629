//! # horizon-messages — what travels between horizon's processes
//!
//! The plant, the obstacle source, the planner and the controller are separate
//! processes that talk through iceoryx2 zero-copy publish-subscribe. This crate
//! is the one place that defines
//!
//! * the message types ([`JointState`], [`TorqueCommand`], [`ObstacleSet`],
//!   [`Horizon`]), each starting with a [`Header`];
//! * the service names ([`services`]) and the per-run namespace
//!   ([`ServiceNames`]) that keeps parallel runs (and parallel tests) apart;
//! * the quality-of-service presets ([`Qos`], [`Qos::LATEST_VALUE`]) and the
//!   helpers that open a service, a publisher or a subscriber with them
//!   ([`open_service`], [`publisher`], [`subscriber`], [`drain_latest`]);
//! * the clock every stamp uses ([`monotonic_ns`]).
//!
//! ## Layout rules
//!
//! Every message is `#[repr(C)]`, fixed capacity (no pointers, no heap), made
//! only of `u32`/`i32`/`u64`/`f64` fields and arrays of them, with explicit
//! padding fields so that the layout has no implicit holes. An all-zero bit
//! pattern is a valid value of every message, and it means "nothing": a zeroed
//! [`Horizon`] has status [`status::UNSOLVED`] and zero nodes, and is rejected.
//! The types derive iceoryx2's `ZeroCopySend` with a stable `#[type_name]`
//! (`"horizon::JointState"`, …), so that bindings in other languages can open
//! the same services by name and type name; the layout tests at the bottom pin
//! the sizes and offsets other bindings rely on.
//!
//! ## Writing messages in place
//!
//! Publishers loan a sample from shared memory and write into it, so nothing is
//! copied on the way to the subscriber:
//!
//! * small messages (≤ ~1 KiB: [`JointState`], [`TorqueCommand`],
//!   [`ObstacleSet`]) are built on the stack and moved in with
//!   `publisher.loan_uninit()?.write_payload(msg).send()?` — the move is a
//!   memcpy straight into the shared-memory slot;
//! * the [`Horizon`] (156 888 bytes, with its feedback gains) is never built on the stack: [`loan_horizon`]
//!   loans an uninitialised sample, zeroes it in place (all-zero is a valid
//!   `Horizon`) and hands out `&mut Horizon` to fill before `send()`.
//!
//! ## Time
//!
//! All `*_ns` stamps are `CLOCK_MONOTONIC` nanoseconds ([`monotonic_ns`]),
//! which is one clock for every process on the machine. `publish_ns` is taken
//! just before `send`; `origin_ns` is the `publish_ns` of the oldest input the
//! message depends on (the plant's state stamp, carried through planner and
//! controller), so `receive − origin_ns` is the end-to-end latency of the loop.
//! Horizon node times are seconds relative to [`Horizon::t0_ns`]: node k
//! applies at `t0_ns + t[k]·1e9`. Simulation ("run") time in [`JointState`]
//! and [`ObstacleSet`] is seconds since the run's epoch (a monotonic stamp
//! every service of a run is given).

use core::fmt::Debug;
use core::time::Duration;

use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;
use iceoryx2::sample_mut::SampleMut;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSubFactory;

pub use iceoryx2;

/// Maximum number of joints in a message (= `horizon_arm::MAX_LINKS`).
pub const MAX_JOINTS: usize = 8;
/// Maximum number of obstacles in an [`ObstacleSet`].
pub const MAX_OBSTACLES: usize = 16;
/// Maximum number of nodes in a [`Horizon`].
pub const MAX_NODES: usize = 128;
/// Capacity of one node's feedback gain matrix in a [`Horizon`]: an
/// n × 2n matrix for n ≤ [`MAX_JOINTS`] (row-major, the first n·2n entries used).
pub const MAX_GAINS: usize = 2 * MAX_JOINTS * MAX_JOINTS;

/// The service type every horizon process uses (inter-process, shared memory).
pub type Ipc = ipc::Service;

/// `CLOCK_MONOTONIC` in nanoseconds: the clock of every stamp in every message.
#[inline]
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid out pointer; CLOCK_MONOTONIC always exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// The header that starts every message.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, ZeroCopySend)]
#[type_name("horizon::Header")]
pub struct Header {
    /// Per-publisher sequence number, starting at 1 (0: never published).
    pub seq: u64,
    /// `CLOCK_MONOTONIC` ns just before `send`.
    pub publish_ns: u64,
    /// `CLOCK_MONOTONIC` ns of the oldest input this message derives from
    /// (for end-to-end latency); the publisher's own stamp for a source.
    pub origin_ns: u64,
}

impl Header {
    /// A header stamped now, whose origin is now (a source message).
    pub fn source(seq: u64) -> Header {
        let now = monotonic_ns();
        Header { seq, publish_ns: now, origin_ns: now }
    }
    /// A header stamped now that derives from an input with `origin_ns`.
    pub fn derived(seq: u64, origin_ns: u64) -> Header {
        Header { seq, publish_ns: monotonic_ns(), origin_ns }
    }
}

/// The arm's measured (or simulated) joint state, published by the plant.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("horizon::JointState")]
pub struct JointState {
    pub header: Header,
    /// Number of joints in use (entries past `n` are zero).
    pub n: u32,
    pub _pad: u32,
    /// Run time (s since the run's epoch) of this state.
    pub t: f64,
    /// Sequence number of the torque command applied over the step that led
    /// here (0: none / zero torque because the command was stale).
    pub applied_torque_seq: u64,
    pub q: [f64; MAX_JOINTS],
    pub qd: [f64; MAX_JOINTS],
    /// The torque actually applied over that step (after saturation).
    pub tau: [f64; MAX_JOINTS],
}

/// Mode bits of a [`TorqueCommand`].
pub mod mode {
    /// Tracking a valid horizon.
    pub const TRACKING: u32 = 1;
    /// No valid horizon: braking to rest.
    pub const BRAKING: u32 = 2;
    /// No valid horizon, at rest: holding position.
    pub const HOLDING: u32 = 4;
    /// At least one joint torque was clipped to its limit.
    pub const SATURATED: u32 = 8;
    /// No fresh joint state: the command is gravity compensation only.
    pub const NO_STATE: u32 = 16;
    /// Workspace (tip) computed-torque law rather than joint space.
    pub const WORKSPACE: u32 = 32;
    /// The planner's feedback gains were applied (τ = τ_plan + K·e), not PD.
    pub const GAINS: u32 = 64;
}

/// The controller's torque output.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("horizon::TorqueCommand")]
pub struct TorqueCommand {
    pub header: Header,
    pub n: u32,
    /// [`mode`] bits.
    pub mode: u32,
    /// Seq of the [`JointState`] this command was computed from.
    pub state_seq: u64,
    /// Seq of the [`Horizon`] being tracked (0: none).
    pub horizon_seq: u64,
    /// Seq of the newest [`Horizon`] the controller has seen (accepted or not).
    pub seen_horizon_seq: u64,
    pub tau: [f64; MAX_JOINTS],
}

/// One obstacle: position, velocity (for constant-velocity prediction), radius.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("horizon::ObstacleState")]
pub struct ObstacleState {
    pub x: f64,
    pub y: f64,
    pub vx: f64,
    pub vy: f64,
    pub radius: f64,
}

/// The obstacles as they are at run time `t`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend)]
#[type_name("horizon::ObstacleSet")]
pub struct ObstacleSet {
    pub header: Header,
    /// Number of obstacles in use.
    pub count: u32,
    pub _pad: u32,
    /// Run time (s since the run's epoch).
    pub t: f64,
    pub obstacles: [ObstacleState; MAX_OBSTACLES],
}

impl ObstacleSet {
    /// The obstacles in use.
    pub fn active(&self) -> &[ObstacleState] {
        &self.obstacles[..(self.count as usize).min(MAX_OBSTACLES)]
    }
}

/// Solver status codes in a [`Horizon`] (mirroring `horizon_nlp::Status`).
/// Zero means "unsolved", so a zeroed message is never a success.
pub mod status {
    pub const UNSOLVED: i32 = 0;
    pub const SOLVED: i32 = 1;
    pub const ALMOST_SOLVED: i32 = 2;
    pub const SOLVED_ELASTIC: i32 = 3;
    pub const INFEASIBLE: i32 = 4;
    pub const RESTORATION_FAILED: i32 = 5;
    pub const MAX_ITERATIONS: i32 = 6;
    pub const MAX_TIME: i32 = 7;
    pub const CANCELLED: i32 = 8;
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
    pub header: Header,
    /// Number of joints.
    pub n: u32,
    /// Number of nodes in use (≥ 2 to be valid).
    pub nodes: u32,
    /// [`status`] code of the solve.
    pub status: i32,
    /// [`horizon_flags`] bits.
    pub flags: u32,
    /// Seq of the [`JointState`] the plan started from.
    pub state_seq: u64,
    /// Seq of the [`ObstacleSet`] the plan avoided.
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
    pub _pad: u32,
    /// The measured state the plan was planned from.
    pub q0: [f64; MAX_JOINTS],
    pub qd0: [f64; MAX_JOINTS],
    /// Node times (s after `t0_ns`), strictly increasing.
    pub t: [f64; MAX_NODES],
    pub q: [[f64; MAX_JOINTS]; MAX_NODES],
    pub qd: [[f64; MAX_JOINTS]; MAX_NODES],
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
    /// An all-zero horizon (status UNSOLVED, no nodes), boxed: ~25 KiB is too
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

/// Service names (relative to a run's namespace, see [`ServiceNames`]).
pub mod services {
    /// [`JointState`](crate::JointState), plant → controller, planner.
    pub const ARM_STATE: &str = "arm/state";
    /// [`TorqueCommand`](crate::TorqueCommand), controller → plant.
    pub const ARM_TORQUE: &str = "arm/torque";
    /// [`ObstacleSet`](crate::ObstacleSet), obstacles → planner.
    pub const WORLD_OBSTACLES: &str = "world/obstacles";
    /// [`Horizon`](crate::Horizon), planner → controller.
    pub const PLAN_HORIZON: &str = "plan/horizon";
    /// The root of every horizon service name.
    pub const ROOT: &str = "horizon";
    /// Every relative name above.
    pub const ALL: [&str; 4] = [ARM_STATE, ARM_TORQUE, WORLD_OBSTACLES, PLAN_HORIZON];
}

/// The service names of one run: `horizon/<run id>/<name>`. Processes of the
/// same run must be given the same run id; different runs (and tests running
/// in parallel) never see each other's messages.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ServiceNames {
    run_id: String,
}

/// Why a run id was refused.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BadRunId(pub String);

impl core::fmt::Display for BadRunId {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "run id {:?} must be 1-64 characters of [A-Za-z0-9_.-]", self.0)
    }
}
impl std::error::Error for BadRunId {}

impl ServiceNames {
    /// The names of run `run_id` (1-64 chars of `[A-Za-z0-9_.-]`).
    pub fn new(run_id: &str) -> Result<ServiceNames, BadRunId> {
        let ok = !run_id.is_empty()
            && run_id.len() <= 64
            && run_id.chars().all(|c| c.is_ascii_alphanumeric() || "_.-".contains(c));
        if ok {
            Ok(ServiceNames { run_id: run_id.to_owned() })
        } else {
            Err(BadRunId(run_id.to_owned()))
        }
    }
    /// A fresh, unique run id (pid + monotonic time), for tests and ad-hoc runs.
    pub fn unique_run_id(tag: &str) -> String {
        format!("{tag}-{}-{}", std::process::id(), monotonic_ns() % 1_000_000_000_000)
    }
    pub fn run_id(&self) -> &str {
        &self.run_id
    }
    /// The namespace prefix `horizon/<run id>/`.
    pub fn prefix(&self) -> String {
        format!("{}/{}/", services::ROOT, self.run_id)
    }
    /// The full name of a relative service name.
    pub fn full(&self, name: &str) -> String {
        format!("{}{}", self.prefix(), name)
    }
    pub fn arm_state(&self) -> String {
        self.full(services::ARM_STATE)
    }
    pub fn arm_torque(&self) -> String {
        self.full(services::ARM_TORQUE)
    }
    pub fn world_obstacles(&self) -> String {
        self.full(services::WORLD_OBSTACLES)
    }
    pub fn plan_horizon(&self) -> String {
        self.full(services::PLAN_HORIZON)
    }
}

/// Quality of service of a publish-subscribe service.
///
/// Every service of the loop is opened with [`Qos::LATEST_VALUE`]: a consumer
/// only ever wants the newest state, torque, obstacle set or horizon, never a
/// backlog. History 1 lets a late subscriber get the current value at once;
/// buffer 1 with safe overflow means a publisher never blocks on a slow
/// subscriber (the oldest unread sample is overwritten), so the 1 kHz plant
/// and controller can never be stalled by the planner.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Qos {
    pub history: usize,
    pub buffer: usize,
    pub safe_overflow: bool,
    pub max_publishers: usize,
    pub max_subscribers: usize,
    pub max_nodes: usize,
    /// Samples a subscriber may hold at once.
    pub max_borrowed: usize,
}

impl Qos {
    /// Newest value only: history 1, buffer 1, overwrite on overflow.
    pub const LATEST_VALUE: Qos = Qos {
        history: 1,
        buffer: 1,
        safe_overflow: true,
        max_publishers: 2,
        max_subscribers: 8,
        max_nodes: 12,
        max_borrowed: 4,
    };
}

/// A message type that travels on a horizon service.
pub trait Message: Debug + ZeroCopySend + Copy + 'static {
    /// The relative service name it travels on.
    const SERVICE: &'static str;
    fn header(&self) -> &Header;
}
impl Message for JointState {
    const SERVICE: &'static str = services::ARM_STATE;
    fn header(&self) -> &Header {
        &self.header
    }
}
impl Message for TorqueCommand {
    const SERVICE: &'static str = services::ARM_TORQUE;
    fn header(&self) -> &Header {
        &self.header
    }
}
impl Message for ObstacleSet {
    const SERVICE: &'static str = services::WORLD_OBSTACLES;
    fn header(&self) -> &Header {
        &self.header
    }
}
impl Message for Horizon {
    const SERVICE: &'static str = services::PLAN_HORIZON;
    fn header(&self) -> &Header {
        &self.header
    }
}

/// Any failure of the iceoryx2 plumbing, as text (setup-time only).
#[derive(Debug, Clone)]
pub struct IpcError(pub String);
impl core::fmt::Display for IpcError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for IpcError {}

fn err(what: &str, e: impl Debug) -> IpcError {
    IpcError(format!("{what}: {e:?}"))
}

/// Creates the node of one process of run `names`, named `<service>@<run id>`
/// (so that [`leftover_nodes`] can find it). Signal handling is left to the
/// caller (`horizon_rt::shutdown`), so the node installs no handler of its own.
pub fn node(service: &str, names: &ServiceNames) -> Result<Node<Ipc>, IpcError> {
    // iceoryx2 logs to the console; keep it to errors unless IOX2_LOG_LEVEL says otherwise.
    set_log_level_from_env_or(LogLevel::Error);
    let node_name = NodeName::new(&format!("{service}@{}", names.run_id())).map_err(|e| err("node name", e))?;
    NodeBuilder::new()
        .name(&node_name)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<Ipc>()
        .map_err(|e| err("create node", e))
}

/// Opens (or creates) the service of message type `M` in run `names` with `qos`.
pub fn open_service<M: Message>(
    node: &Node<Ipc>,
    names: &ServiceNames,
    qos: Qos,
) -> Result<PubSubFactory<Ipc, M, ()>, IpcError> {
    let full = names.full(M::SERVICE);
    let name = ServiceName::new(&full).map_err(|e| err("service name", e))?;
    node.service_builder(&name)
        .publish_subscribe::<M>()
        .history_size(qos.history)
        .subscriber_max_buffer_size(qos.buffer)
        .enable_safe_overflow(qos.safe_overflow)
        .max_publishers(qos.max_publishers)
        .max_subscribers(qos.max_subscribers)
        .max_nodes(qos.max_nodes)
        .subscriber_max_borrowed_samples(qos.max_borrowed)
        .open_or_create()
        .map_err(|e| err(&format!("open service {full}"), e))
}

/// A publisher on an opened service.
pub fn publisher<M: Message>(service: &PubSubFactory<Ipc, M, ()>) -> Result<Publisher<Ipc, M, ()>, IpcError> {
    service.publisher_builder().max_loaned_samples(2).create().map_err(|e| err("create publisher", e))
}

/// A subscriber on an opened service with the preset's buffer.
pub fn subscriber<M: Message>(
    service: &PubSubFactory<Ipc, M, ()>,
    qos: Qos,
) -> Result<Subscriber<Ipc, M, ()>, IpcError> {
    service.subscriber_builder().buffer_size(qos.buffer).create().map_err(|e| err("create subscriber", e))
}

/// Publishes a small message by moving it into a loaned slot
/// (`loan_uninit` + `write_payload`). Returns whether it was sent.
pub fn publish<M: Message>(publisher: &Publisher<Ipc, M, ()>, msg: M) -> bool {
    match publisher.loan_uninit() {
        Ok(sample) => sample.write_payload(msg).send().is_ok(),
        Err(_) => false,
    }
}

/// Loans a [`Horizon`] sample, zeroed in place; fill it through
/// `payload_mut()` and `send()` it. Never builds a `Horizon` on the stack.
pub fn loan_horizon(publisher: &Publisher<Ipc, Horizon, ()>) -> Result<SampleMut<Ipc, Horizon, ()>, IpcError> {
    let mut sample = publisher.loan_uninit().map_err(|e| err("loan horizon", e))?;
    // SAFETY: the all-zero bit pattern is a valid Horizon (integers, floats
    // and arrays of them only); after write_bytes the payload is initialised.
    unsafe {
        core::ptr::write_bytes(sample.payload_mut().as_mut_ptr(), 0, 1);
        Ok(sample.assume_init())
    }
}

/// Receives everything queued and keeps only the newest sample ("drain to
/// newest"). Never blocks. With [`Qos::LATEST_VALUE`] at most one sample is
/// queued, but the drain makes the result independent of the buffer size.
/// Returns `(newest, number of samples received)`.
pub fn drain_latest<M: Message>(subscriber: &Subscriber<Ipc, M, ()>) -> (Option<Sample<Ipc, M, ()>>, usize) {
    let mut newest = None;
    let mut count = 0;
    while let Ok(Some(sample)) = subscriber.receive() {
        count += 1;
        newest = Some(sample);
    }
    (newest, count)
}

/// Whether any service of run `names` still exists (resources left behind).
/// Returns the full names of those that do.
pub fn leftover_services(names: &ServiceNames) -> Vec<String> {
    let prefix = names.prefix();
    let mut found = Vec::new();
    let _ = <Ipc as iceoryx2::service::Service>::list(Config::global_config(), |details| {
        let name = details.static_details.name().as_str().to_owned();
        if name.starts_with(&prefix) {
            found.push(name);
        }
        CallbackProgression::Continue
    });
    found
}

/// The nodes of run `names` that still exist, alive or dead, as
/// `(name, alive)`. Empty after a clean run.
pub fn leftover_nodes(names: &ServiceNames) -> Vec<(String, bool)> {
    use iceoryx2::node::NodeView;
    let suffix = format!("@{}", names.run_id());
    let mut found = Vec::new();
    let _ = Node::<Ipc>::list(Config::global_config(), |state| {
        let (details, alive) = match &state {
            NodeState::Alive(v) => (v.details().clone(), true),
            NodeState::Dead(v) => (v.details().clone(), false),
            _ => (None, false),
        };
        if let Some(d) = details {
            let name = d.name().as_str().to_owned();
            if name.ends_with(&suffix) {
                found.push((name, alive));
            }
        }
        CallbackProgression::Continue
    });
    found
}

/// Removes the resources of dead nodes (e.g. of a process killed with
/// SIGKILL), so that their services can be recreated. Returns how many.
pub fn cleanup_dead_nodes() -> usize {
    let mut dead = Vec::new();
    let _ = Node::<Ipc>::list(Config::global_config(), |state| {
        if let NodeState::Dead(view) = state {
            dead.push(view);
        }
        CallbackProgression::Continue
    });
    let count = dead.len();
    for view in dead {
        let _ = view.try_remove_stale_resources();
    }
    count
}

/// Sleeps without iceoryx2 (setup helper for tests and tools).
pub fn sleep(d: Duration) {
    std::thread::sleep(d)
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::mem::{align_of, offset_of, size_of};

    #[test]
    fn layouts_are_pinned() {
        assert_eq!(size_of::<Header>(), 24);
        assert_eq!(size_of::<JointState>(), 24 + 8 + 8 + 8 + 3 * 64);
        assert_eq!(offset_of!(JointState, q), 48);
        assert_eq!(size_of::<TorqueCommand>(), 24 + 8 + 24 + 64);
        assert_eq!(offset_of!(TorqueCommand, tau), 56);
        assert_eq!(size_of::<ObstacleState>(), 40);
        assert_eq!(size_of::<ObstacleSet>(), 24 + 16 + 16 * 40);
        assert_eq!(offset_of!(Horizon, q0), 88);
        assert_eq!(offset_of!(Horizon, t), 88 + 128);
        assert_eq!(offset_of!(Horizon, q), 88 + 128 + 8 * MAX_NODES);
        assert_eq!(offset_of!(Horizon, gains), 88 + 128 + 8 * MAX_NODES + 3 * 64 * MAX_NODES);
        assert_eq!(offset_of!(Horizon, gains), 25_816);
        assert_eq!(MAX_GAINS, 128);
        assert_eq!(size_of::<Horizon>(), 25_816 + 8 * MAX_GAINS * MAX_NODES);
        assert_eq!(size_of::<Horizon>(), 156_888);
        assert_eq!(size_of::<JointState>(), 240);
        assert_eq!(size_of::<TorqueCommand>(), 120);
        assert_eq!(size_of::<ObstacleSet>(), 680);
        for a in [align_of::<JointState>(), align_of::<Horizon>(), align_of::<ObstacleSet>()] {
            assert_eq!(a, 8);
        }
    }

    #[test]
    fn stable_type_names() {
        unsafe {
            assert_eq!(<JointState as ZeroCopySend>::type_name(), "horizon::JointState");
            assert_eq!(<TorqueCommand as ZeroCopySend>::type_name(), "horizon::TorqueCommand");
            assert_eq!(<ObstacleSet as ZeroCopySend>::type_name(), "horizon::ObstacleSet");
            assert_eq!(<Horizon as ZeroCopySend>::type_name(), "horizon::Horizon");
        }
    }

    #[test]
    fn zeroed_horizon_is_not_a_success() {
        let h = Horizon::boxed_zeroed();
        assert!(!status::is_success(h.status));
        assert_eq!(h.nodes, 0);
    }

    #[test]
    fn copy_used_from_copies_the_used_rows_and_gains_only_when_flagged() {
        let mut src = Horizon::boxed_zeroed();
        src.header.seq = 7;
        src.n = 2;
        src.nodes = 3;
        src.status = status::SOLVED;
        src.flags = horizon_flags::HAS_TORQUE | horizon_flags::HAS_GAINS;
        for k in 0..4 {
            src.t[k] = k as f64;
            src.q[k][1] = 10.0 + k as f64;
            src.tau[k][0] = 20.0 + k as f64;
            src.gains[k][3] = 30.0 + k as f64;
        }
        let mut dst = Horizon::boxed_zeroed();
        dst.copy_used_from(&src);
        assert_eq!((dst.header.seq, dst.n, dst.nodes, dst.flags), (7, 2, 3, src.flags));
        assert_eq!(dst.q[2][1], 12.0);
        assert_eq!(dst.tau[2][0], 22.0);
        assert_eq!(dst.gains[2][3], 32.0);
        assert_eq!(dst.gain(2, 2, 0, 3), 32.0);
        assert_eq!(dst.q[3][1], 0.0, "rows past `nodes` are not copied");
        assert_eq!(dst.gains[3][3], 0.0);
        // Without HAS_GAINS the gains are not copied.
        src.flags = horizon_flags::HAS_TORQUE;
        src.gains[0][0] = 99.0;
        dst.copy_used_from(&src);
        assert_eq!(dst.gains[0][0], 0.0);
        assert_eq!(dst.flags, horizon_flags::HAS_TORQUE);
    }

    #[test]
    fn names_are_namespaced_and_checked() {
        let n = ServiceNames::new("t-1").unwrap();
        assert_eq!(n.arm_state(), "horizon/t-1/arm/state");
        assert_eq!(n.plan_horizon(), "horizon/t-1/plan/horizon");
        assert!(ServiceNames::new("a/b").is_err());
        assert!(ServiceNames::new("").is_err());
        assert_ne!(ServiceNames::unique_run_id("x"), "");
    }

    #[test]
    fn clock_is_monotonic() {
        let a = monotonic_ns();
        let b = monotonic_ns();
        assert!(b >= a && a > 0);
    }

    #[test]
    fn in_process_round_trip_and_cleanup() {
        let names = ServiceNames::new(&ServiceNames::unique_run_id("msgtest")).unwrap();
        {
            let node = node("msgtest", &names).unwrap();
            let svc = open_service::<Horizon>(&node, &names, Qos::LATEST_VALUE).unwrap();
            let publ = publisher(&svc).unwrap();
            let sub = subscriber(&svc, Qos::LATEST_VALUE).unwrap();
            for k in 1..=3u64 {
                let mut s = loan_horizon(&publ).unwrap();
                let h = s.payload_mut();
                h.header = Header::source(k);
                h.nodes = 2;
                h.q[1][0] = k as f64;
                s.send().unwrap();
            }
            let (newest, _) = drain_latest(&sub);
            let newest = newest.expect("a sample");
            assert_eq!(newest.header.seq, 3, "latest value wins");
            assert_eq!(newest.q[1][0], 3.0);
            assert_eq!(leftover_services(&names).len(), 1);
            assert_eq!(leftover_nodes(&names).len(), 1);
        }
        assert!(leftover_services(&names).is_empty(), "service removed with its last node");
        assert!(leftover_nodes(&names).is_empty());
    }
}
