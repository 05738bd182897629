//! MCAP recordings of a set: what `horizon record` and `horizon run
//! --record` write and `horizon report FILE.mcap` reads.
//!
//! | module | concept |
//! |---|---|
//! | [`topics`] | each topic's JSON schema and each message type as JSON |
//! | [`recorder`] | the [`Recorder`]: an observer of every topic, off the critical path, writing MCAP |
//! | [`reader`] | reading a recording back ([`read`]) |
//! | [`summary`] | the summary remade from a recording (counts, latencies, clearance) |
//!
//! A recording has one channel per topic (`arm/state`, `arm/torque`,
//! `world/obstacles`, `plan/horizon`, `plan/goal`, `plan/goal_status`,
//! `status/<service>`), JSON messages (encoding `json`) with a JSON schema
//! each (encoding `jsonschema`), so Foxglove plots them without plugins.
//! Each message's MCAP log time is its publish stamp (`header.publish_ns`)
//! and its publish time the recorder's receive stamp (also the message's
//! `receive_ns` field): both CLOCK_MONOTONIC ns. Metadata records:
//! `horizon` (run id, set, start), `experiment` (path and text, when known),
//! `recording` (per-topic counts, dropped, missed) and `report` (the run's
//! report, for `horizon run --record`).

pub mod reader;
pub mod recorder;
pub mod summary;
pub mod topics;

pub use reader::{read, Recording};
pub use recorder::{metadata, RecordSummary, Recorder};
