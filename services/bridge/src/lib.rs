//! # horizon-bridge — the topics that cross hosts, over zenoh
//!
//! A set split over two hosts runs one `horizon-bridge` per host, each in
//! that host's iceoryx2 domain (`HORIZON_IOX2_CONFIG`, see
//! `horizon_messages::domain`), the two joined only by a zenoh session in
//! peer mode over TCP with explicit endpoints. The side names what crosses
//! ([`topics`]): the robot's side sends `arm/state`, `world/obstacles` and
//! `plan/goal` and receives `plan/horizon` and `plan/goal_status`; the
//! planner's side the reverse.
//!
//! Messages are horizon's fixed-size `#[repr(C)]` types and travel as their
//! bytes, unchanged ([`wire`]): the header (sequence number, publish and
//! origin stamps, on the sender's clock) arrives as it was sent, so the
//! receiver can judge a message by its sequence number and its own receive
//! time without a shared clock. A payload of the wrong size, or one with
//! sequence number 0 (never published), is counted and dropped.
//!
//! | module | concept |
//! |---|---|
//! | [`topics`] | which topic crosses which way, per side |
//! | [`wire`] | a message as bytes and back, with the receiver's checks |
//! | [`link`] | the zenoh session: peer mode, endpoints, scouting, no shared memory |
//! | [`egress`] | iceoryx2 → zenoh: the polled subscribers and their zenoh publishers |
//! | [`ingress`] | zenoh → iceoryx2: the zenoh subscribers that publish into the domain |
//! | [`summary`] | the counters and latencies of a run, per topic |
#![warn(missing_docs)]

pub mod egress;
pub mod ingress;
pub mod link;
pub mod summary;
pub mod topics;
pub mod wire;

/// The iceoryx2 service type of the bridge's ports: the ingress ports are
/// used from zenoh's receive threads, so they must be `Send + Sync`. The
/// shared memory is the same as `horizon_messages::Ipc`'s (the other
/// processes of the domain see no difference).
pub type Shared = horizon_messages::iceoryx2::prelude::ipc_threadsafe::Service;
