//! The header that starts every message: sequence number and the two stamps
//! from which a subscriber computes its input's age and the loop's end-to-end
//! latency.

use iceoryx2::prelude::*;

use crate::monotonic_ns;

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
