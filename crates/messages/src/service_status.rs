//! [`ServiceStatus`]: the live telemetry every service publishes about once
//! a second on `horizon/<set>/status/<service>` ([`crate::ServiceNames::status`]),
//! read by `horizon status` (and a soak's per-window poll).
//!
//! ## Window semantics
//!
//! Each message covers one *window*: the run time from `window_start_ns`
//! to `window_end_ns` (CLOCK_MONOTONIC). For every latency series,
//! `window` holds the values recorded in that window only and `run` every
//! value since the process started (the merge of all its windows). Windows
//! follow each other without gap or overlap within one process (pid); a
//! window is about a second long, longer when the service's telemetry
//! thread fell behind (then one window spans what would have been several).
//! The counters are totals since the process started: a reader wanting a
//! window's count subtracts the previous message's (same `pid`), and a new
//! `pid` (a restart) starts again from zero. `header.seq` counts the
//! messages of one process from 1.

use iceoryx2::prelude::*;

use crate::Header;

/// Latency series a status can carry.
pub const MAX_SERIES: usize = 8;
/// Bytes of a series or service name (NUL-padded ASCII).
pub const NAME_BYTES: usize = 24;

/// Count and percentiles of one histogram, in ns (all 0 when empty).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, ZeroCopySend)]
#[type_name("horizon::StatusPercentiles")]
pub struct StatusPercentiles {
    /// Values recorded.
    pub count: u64,
    /// Median (ns).
    pub p50_ns: u64,
    /// 99th percentile (ns).
    pub p99_ns: u64,
    /// 99.9th percentile (ns).
    pub p999_ns: u64,
    /// Largest value (ns).
    pub max_ns: u64,
}

/// One latency series (a hop, the controller's lateness, the planner's
/// solve time): this window's figures and the whole run's.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, ZeroCopySend)]
#[type_name("horizon::SeriesStatus")]
pub struct SeriesStatus {
    /// The series' name, NUL-padded ASCII (`lateness`, `hop_state`, …).
    pub name: [u8; NAME_BYTES],
    /// The values of this window.
    pub window: StatusPercentiles,
    /// Every value since the process started.
    pub run: StatusPercentiles,
}

/// A service's counters, totals since its process started.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, ZeroCopySend)]
#[type_name("horizon::StatusCounters")]
pub struct StatusCounters {
    /// Loop ticks run (replans for the planner).
    pub ticks: u64,
    /// Ticks whose work ended after the next deadline (deadline loops only).
    pub deadline_misses: u64,
    /// Messages published on the service's main output.
    pub published: u64,
    /// Messages received on its inputs.
    pub received: u64,
    /// Inputs refused (lying or stale states, horizons, commands).
    pub rejected: u64,
    /// Input messages lost: gaps in the sequence numbers of the control
    /// path's inputs (the state into the controller, the torque into the
    /// plant); 0 for the other services.
    pub lost: u64,
    /// Collisions of the executed motion with the true obstacles (the
    /// plant's count of collision episodes); 0 for the other services.
    pub collisions: u64,
}

/// The live status of one service process, published about once a second.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, ZeroCopySend)]
#[type_name("horizon::ServiceStatus")]
pub struct ServiceStatus {
    /// Sequence number (per process, from 1) and stamps.
    pub header: Header,
    /// The process id.
    pub pid: u32,
    /// The supervisor's start count of this service (`HORIZON_INCARNATION`, 0 when unsupervised).
    pub incarnation: u32,
    /// The service's name, NUL-padded ASCII (`plant`, `controller`, …).
    pub service: [u8; NAME_BYTES],
    /// CLOCK_MONOTONIC ns when the process started.
    pub start_ns: u64,
    /// CLOCK_MONOTONIC ns of the set's run time 0.
    pub epoch_ns: u64,
    /// CLOCK_MONOTONIC ns of the start of this window.
    pub window_start_ns: u64,
    /// CLOCK_MONOTONIC ns of its end.
    pub window_end_ns: u64,
    /// The counters (totals).
    pub counters: StatusCounters,
    /// Entries of `series` in use.
    pub n_series: u32,
    /// Explicit padding (always 0).
    pub _pad: u32,
    /// The latency series (entries past `n_series` are zero).
    pub series: [SeriesStatus; MAX_SERIES],
}

/// `s` as a NUL-padded name (cut at [`NAME_BYTES`]).
pub fn name_bytes(s: &str) -> [u8; NAME_BYTES] {
    let mut b = [0u8; NAME_BYTES];
    for (d, c) in b.iter_mut().zip(s.bytes()) {
        *d = c;
    }
    b
}

/// A NUL-padded name as text (lossy for non-UTF-8).
pub fn name_str(b: &[u8; NAME_BYTES]) -> String {
    let end = b.iter().position(|&c| c == 0).unwrap_or(NAME_BYTES);
    String::from_utf8_lossy(&b[..end]).into_owned()
}

impl ServiceStatus {
    /// The service's name.
    pub fn service_name(&self) -> String {
        name_str(&self.service)
    }
    /// The series in use.
    pub fn series(&self) -> &[SeriesStatus] {
        &self.series[..(self.n_series as usize).min(MAX_SERIES)]
    }
}
