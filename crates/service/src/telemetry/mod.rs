//! The live status every service publishes (`horizon/<set>/status/<service>`,
//! a [`ServiceStatus`] about once a second; its window semantics are in
//! [`horizon_messages::service_status`]) and the one way to read a set's
//! ([`read`]).
//!
//! Real time first: the loop thread only records (each `Latency` a task
//! registers also records into a window histogram, allocated at setup)
//! and, once a window, moves the full window histograms to a best-effort
//! telemetry thread through a wait-free SPSC queue (rtrb), taking empty
//! ones back from a second queue in exchange: no allocation, no lock, no
//! I/O, no copy of the counts. The telemetry thread (SCHED_OTHER, off the
//! loop's core) merges each window into the run's histograms, takes the
//! percentiles, publishes the message on its own iceoryx2 node
//! (`<service>.status@<set>`), resets the window histograms and hands them
//! back. When it falls behind and no empty histogram is back, the loop
//! keeps recording into the same window, which then spans longer.
//!
//! A [`Task`](crate::Task) takes part through [`Task::status`](crate::Task::status):
//! called once at setup (registering its series) and once per window (the
//! runtime's loop lateness is always the first series of a deadline loop).

mod link;
pub mod procfs;
pub mod read;
mod thread;

pub use link::{Link, StatusWindow};
pub use procfs::{proc_stats, ProcStats};
pub use read::{read, SetStatus, StatusEntry};
pub(crate) use thread::Identity;

/// How long a window is (ns): about a second.
pub const WINDOW_NS: u64 = 1_000_000_000;

#[cfg(test)]
mod tests;
