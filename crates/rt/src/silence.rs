//! Silence, for fault injection: a service that keeps running but publishes
//! nothing. SIGUSR1 silences the process, SIGUSR2 lets it speak again
//! (`horizon run --fault silence:SERVICE@T:MS` sends the pair MS apart);
//! each service checks [`active`] before it publishes. A lock-free flag: the
//! check is one relaxed load on the hot path.

use core::sync::atomic::{AtomicBool, AtomicU64, Ordering};

static SILENT: AtomicBool = AtomicBool::new(false);
static WITHHELD: AtomicU64 = AtomicU64::new(0);

extern "C" fn on_signal(sig: libc::c_int) {
    SILENT.store(sig == libc::SIGUSR1, Ordering::SeqCst);
}

/// Installs the handlers for SIGUSR1 (silence) and SIGUSR2 (speak again),
/// with SA_RESTART: a silence must not interrupt a sleep or a read.
pub fn install() {
    // SAFETY: the handler only stores to an atomic (async-signal-safe).
    unsafe {
        let mut sa: libc::sigaction = core::mem::zeroed();
        sa.sa_sigaction = on_signal as *const () as libc::sighandler_t;
        sa.sa_flags = libc::SA_RESTART;
        libc::sigemptyset(&mut sa.sa_mask);
        libc::sigaction(libc::SIGUSR1, &sa, core::ptr::null_mut());
        libc::sigaction(libc::SIGUSR2, &sa, core::ptr::null_mut());
    }
}

/// Whether the process is silenced now.
#[inline]
pub fn active() -> bool {
    SILENT.load(Ordering::Relaxed)
}

/// Whether to withhold a publish now (the process is silenced), counting
/// each one withheld ([`withheld`]): a service calls it instead of
/// publishing when it returns true. One relaxed load, and one relaxed add
/// while silenced.
#[inline]
pub fn withhold() -> bool {
    let silent = active();
    if silent {
        WITHHELD.fetch_add(1, Ordering::Relaxed);
    }
    silent
}

/// Publishes withheld so far ([`withhold`]), for the service's summary.
pub fn withheld() -> u64 {
    WITHHELD.load(Ordering::Relaxed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_signals_toggle_the_flag() {
        install();
        assert!(!active());
        // SAFETY: raise(3) to this process, whose handler was just installed.
        unsafe { libc::raise(libc::SIGUSR1) };
        assert!(active());
        let before = withheld();
        assert!(withhold() && withhold());
        assert_eq!(withheld(), before + 2);
        unsafe { libc::raise(libc::SIGUSR2) };
        assert!(!active());
        assert!(!withhold());
        assert_eq!(withheld(), before + 2);
    }
}
