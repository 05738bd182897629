//! The clock of every loop: `CLOCK_MONOTONIC` in nanoseconds, an absolute
//! sleep on it, and the grid of deadlines the services of one run share.

use crate::shutdown;

pub use horizon_messages::monotonic_ns;

/// 1 ms in ns.
pub const MS: u64 = 1_000_000;
/// 1 µs in ns.
pub const US: u64 = 1_000;

/// Sleeps until the absolute `CLOCK_MONOTONIC` time `deadline_ns` (returns
/// early only if a signal arrives and [`shutdown::requested`] is set).
pub fn sleep_until(deadline_ns: u64) {
    let ts = libc::timespec {
        tv_sec: (deadline_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (deadline_ns % 1_000_000_000) as libc::c_long,
    };
    loop {
        // SAFETY: valid timespec, null remainder is allowed with TIMER_ABSTIME.
        let rc =
            unsafe { libc::clock_nanosleep(libc::CLOCK_MONOTONIC, libc::TIMER_ABSTIME, &ts, core::ptr::null_mut()) };
        if rc == libc::EINTR && !shutdown::requested() {
            continue;
        }
        return;
    }
}

/// The first deadline on the grid `origin + k·period` (k ≥ 0) that is not
/// before `not_before`: services of one run share the epoch as grid origin
/// (plus a per-service phase), so their ticks keep a fixed phase relation.
pub fn first_deadline_on_grid(origin_ns: u64, period_ns: u64, not_before_ns: u64) -> u64 {
    if not_before_ns <= origin_ns {
        return origin_ns;
    }
    let k = (not_before_ns - origin_ns).div_ceil(period_ns);
    origin_ns + k * period_ns
}
