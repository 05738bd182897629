//! # horizon-messages — what travels between horizon's processes
//!
//! The plant, the obstacle source, the planner and the controller are separate
//! processes that talk through iceoryx2 zero-copy publish-subscribe. This crate
//! is the one place that defines what they exchange and how:
//!
//! | module | concept |
//! |---|---|
//! | [`capacity`] | the fixed capacities every message is sized by ([`MAX_JOINTS`], …) |
//! | [`clock`] | the clock of every stamp ([`monotonic_ns`]) |
//! | [`header`] | the [`Header`] that starts every message |
//! | [`joint_state`] | [`JointState`], plant → controller, planner |
//! | [`torque_command`] | [`TorqueCommand`] and its [`mode`] bits, controller → plant |
//! | [`obstacle_set`] | [`ObstacleSet`] of [`ObstacleState`]s, obstacles → planner |
//! | [`horizon`] | [`Horizon`], its [`status`] codes and [`horizon_flags`], planner → controller |
//! | [`goal`] | [`Goal`] and its [`goal_flags`], `horizon run` / `horizon goal` → planner (`plan/goal`) |
//! | [`goal_status`] | [`GoalStatus`] and its [`goal_state`] codes, planner → whoever sent the goal (`plan/goal_status`) |
//! | [`services`] | the service names and the per-run namespace ([`ServiceNames`]) |
//! | [`qos`] | the quality-of-service presets ([`Qos::LATEST_VALUE`]; [`Qos::GOAL`], [`Qos::GOAL_STATUS`]) |
//! | [`message`] | the [`Message`] trait: which type travels on which service |
//! | [`port`] | opening nodes, services, publishers and subscribers ([`open_service`], [`drain_latest`], …) |
//! | [`service_status`] | [`ServiceStatus`], every service → `horizon status` (live telemetry, ~1 Hz) |
//! | [`catalog`] | every message type's type name, size, alignment, field offsets and service, for other languages ([`catalog::catalog`]) |
//! | [`domain`] | which iceoryx2 domain a process joins (`HORIZON_IOX2_CONFIG`, [`domain::config`]) |
//! | [`resources`] | finding and removing what a run left behind ([`leftover_nodes`], …) |
//!
//! ## Layout rules
//!
//! Every message is `#[repr(C)]`, fixed capacity (no pointers, no heap), made
//! only of `u32`/`i32`/`u64`/`f64` fields and arrays of them (and, in
//! [`ServiceStatus`], NUL-padded ASCII names as `u8` arrays), with explicit
//! padding fields so that the layout has no implicit holes. An all-zero bit
//! pattern is a valid value of every message, and it means "nothing": a zeroed
//! [`Horizon`] has status [`status::UNSOLVED`] and zero nodes, and is rejected.
//! The types derive iceoryx2's `ZeroCopySend` with a stable `#[type_name]`
//! (`"horizon::JointState"`, …), so that bindings in other languages can open
//! the same services by name and type name; compile-time assertions (module
//! `layout`) pin the sizes and offsets those bindings rely on.
//!
//! ## Writing messages in place
//!
//! Publishers loan a sample from shared memory and write into it, so nothing is
//! copied on the way to the subscriber:
//!
//! * small messages (≤ ~1 KiB: [`JointState`], [`TorqueCommand`],
//!   [`ObstacleSet`], [`Goal`], [`GoalStatus`]) are built on the stack and moved in with [`publish`]
//!   (`loan_uninit` + `write_payload` + `send`): the move is a memcpy straight
//!   into the shared-memory slot;
//! * the [`Horizon`] (156 888 bytes, with its feedback gains) is never built on
//!   the stack: [`loan_horizon`] loans an uninitialised sample, zeroes it in
//!   place (all-zero is a valid `Horizon`) and hands out `&mut Horizon` to fill
//!   before `send()`.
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
#![warn(missing_docs)]

pub mod capacity;
pub mod catalog;
pub mod clock;
pub mod domain;
pub mod goal;
pub mod goal_status;
pub mod header;
pub mod horizon;
pub mod joint_state;
mod layout;
pub mod message;
pub mod obstacle_set;
pub mod port;
pub mod qos;
pub mod resources;
pub mod service_status;
pub mod services;
pub mod torque_command;

pub use iceoryx2;

pub use capacity::{MAX_GAINS, MAX_JOINTS, MAX_NODES, MAX_OBSTACLES};
pub use clock::{from_the_future, monotonic_ns, sleep, FUTURE_TOLERANCE_NS};
pub use goal::{goal_flags, Goal};
pub use goal_status::{goal_state, GoalStatus};
pub use header::Header;
pub use horizon::{horizon_flags, status, Horizon};
pub use joint_state::JointState;
pub use message::Message;
pub use obstacle_set::{ObstacleSet, ObstacleState};
pub use port::{
    drain_each, drain_latest, drain_latest_kept, loan_horizon, node, node_in, open_existing, open_named, open_named_on,
    open_service, open_service_on, publish, publisher, subscriber, Ipc, IpcError,
};
pub use qos::{Qos, CONTROL_PATH_BUFFER};
pub use resources::{
    cleanup_dead_nodes, cleanup_dead_nodes_in, dead_nodes, dead_nodes_in, leftover_nodes, leftover_nodes_in,
    leftover_services, leftover_services_in,
};
pub use service_status::{SeriesStatus, ServiceStatus, StatusCounters, StatusPercentiles, MAX_SERIES};
pub use services::{BadRunId, ServiceNames};
pub use torque_command::{mode, TorqueCommand};
