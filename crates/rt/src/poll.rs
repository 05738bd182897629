//! The bounded busy-poll for an expected arrival after a loop's wake-up.

use crate::clock::monotonic_ns;
use crate::shutdown;

/// Busy-polls `poll` until it returns `Some` or the clock reaches `until_ns`
/// (or shutdown is requested): the bounded "spin for an expected arrival"
/// that follows a [`DeadlineLoop::wait`](crate::DeadlineLoop::wait). `poll` is called at least once, so
/// a value that is already there is always taken. Returns the value, if any,
/// and the clock at the last poll. Never sleeps and never allocates (unless
/// `poll` does); the caller bounds `until_ns` so that the thread still sleeps
/// most of each period (a SCHED_FIFO thread that never sleeps is stopped by RT
/// throttling).
#[inline]
pub fn spin_poll<T>(until_ns: u64, mut poll: impl FnMut() -> Option<T>) -> (Option<T>, u64) {
    loop {
        let got = poll();
        let now = monotonic_ns();
        if got.is_some() || now >= until_ns || shutdown::requested() {
            return (got, now);
        }
        core::hint::spin_loop();
    }
}
