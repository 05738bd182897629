//! A SIGINT/SIGTERM flag (no `SA_RESTART`, so a sleeping loop wakes up and
//! sees it).

use core::sync::atomic::{AtomicBool, AtomicI32, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);
static SIGNAL: AtomicI32 = AtomicI32::new(0);

extern "C" fn on_signal(sig: libc::c_int) {
    SIGNAL.store(sig, Ordering::SeqCst);
    REQUESTED.store(true, Ordering::SeqCst);
}

/// Installs the handler for SIGINT and SIGTERM (without SA_RESTART, so a
/// blocking sleep returns with EINTR and the loop sees the flag).
pub fn install() {
    // SAFETY: the handler only stores to atomics (async-signal-safe).
    unsafe {
        let mut sa: libc::sigaction = core::mem::zeroed();
        sa.sa_sigaction = on_signal as *const () as libc::sighandler_t;
        sa.sa_flags = 0;
        libc::sigemptyset(&mut sa.sa_mask);
        libc::sigaction(libc::SIGINT, &sa, core::ptr::null_mut());
        libc::sigaction(libc::SIGTERM, &sa, core::ptr::null_mut());
    }
}
/// Whether a termination signal has arrived (or [`request`] was called).
#[inline]
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}
/// The signal number received (0: none).
pub fn signal() -> i32 {
    SIGNAL.load(Ordering::Relaxed)
}
/// Requests shutdown from inside the process.
pub fn request() {
    REQUESTED.store(true, Ordering::SeqCst);
}
