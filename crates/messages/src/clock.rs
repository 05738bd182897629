//! The clock of every stamp in every message: `CLOCK_MONOTONIC`, one clock
//! for every process on the machine, so stamps taken in different processes
//! can be subtracted.

use core::time::Duration;

/// `CLOCK_MONOTONIC` in nanoseconds: the clock of every stamp in every message.
#[inline]
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid out pointer; CLOCK_MONOTONIC always exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// Sleeps without iceoryx2 (setup helper for tests and tools).
pub fn sleep(d: Duration) {
    std::thread::sleep(d)
}

/// How far ahead of a receiver's clock a publish stamp may be (ns) before
/// the message counts as a lie ("a stamp from the future"): every process of
/// a set reads this one CLOCK_MONOTONIC, and a receiver reads it after the
/// sample arrived, so an honest stamp is never ahead; 1 ms is a margin only.
/// The controller, the plant and the planner all judge by it.
pub const FUTURE_TOLERANCE_NS: u64 = 1_000_000;

/// Whether a message published at `publish_ns` is stamped from the future
/// at the receiver's `now_ns`, beyond [`FUTURE_TOLERANCE_NS`]: a lie.
#[inline]
pub fn from_the_future(publish_ns: u64, now_ns: u64) -> bool {
    publish_ns > now_ns.saturating_add(FUTURE_TOLERANCE_NS)
}
