//! systemd readiness and watchdog kicks for a real-time loop, sent from a
//! thread that is not real-time and only while the loop is alive.
//!
//! The loop owns a [`Heartbeat`] and calls [`Heartbeat::beat`] once per
//! tick: one relaxed load and store of an atomic counter (single writer, no
//! read-modify-write), no system call, no lock, no allocation. A
//! [`Notifier`] thread looks at the counter every so often and talks to the
//! service manager through the `sd-notify` crate: `READY=1` the first time
//! the counter has advanced (the loop runs), then `WATCHDOG=1` at each look
//! that finds it advanced since the look before, nothing while it stands
//! still, so a loop that hangs, spins forever in one tick or is starved
//! stops the kicks and systemd's `WatchdogSec=` fires; `STOPPING=1` when the
//! loop ends ([`Notifier::stop`]).
//!
//! The thread demotes itself to `SCHED_OTHER` and moves off the loop's
//! cores: it is spawned by a thread that may already run at `SCHED_FIFO`
//! pinned to the real-time core (or systemd started the whole process so,
//! `CPUSchedulingPolicy=` / `CPUAffinity=`), and threads inherit both; a
//! notifier at the loop's priority on its core would compete with it.
//!
//! Without `NOTIFY_SOCKET` in the environment (not started by systemd as
//! `Type=notify` or with `NotifyAccess=`) nothing is spawned and nothing is
//! sent. The look period is half of `WATCHDOG_USEC` (sd_watchdog_enabled(3)
//! recommends kicking at half the timeout), 10 ms until the first `READY=1`.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use sd_notify::NotifyState;

/// The loop's side: a counter bumped once per tick.
#[derive(Clone, Debug, Default)]
pub struct Heartbeat(Arc<AtomicU64>);

impl Heartbeat {
    /// A counter at 0.
    pub fn new() -> Heartbeat {
        Heartbeat::default()
    }
    /// One tick done. A plain relaxed store (only the loop writes): the
    /// notifier needs to see a change, not every value.
    #[inline]
    pub fn beat(&self) {
        let v = self.0.load(Ordering::Relaxed);
        self.0.store(v.wrapping_add(1), Ordering::Relaxed);
    }
    /// Ticks counted so far.
    pub fn count(&self) -> u64 {
        self.0.load(Ordering::Relaxed)
    }
}

/// What one look at the counter sends (the notifier's decision, without
/// the socket).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kick {
    /// The loop runs for the first time: `READY=1`.
    Ready,
    /// The loop advanced since the last look: `WATCHDOG=1`.
    Watchdog,
}

/// The notifier's memory between looks.
#[derive(Clone, Copy, Debug, Default)]
pub struct Watch {
    last: u64,
    ready: bool,
}

impl Watch {
    /// A look at the counter's value `count`: `Ready` the first time it is
    /// past 0, `Watchdog` when it advanced since the last look, else nothing.
    pub fn look(&mut self, count: u64) -> Option<Kick> {
        let advanced = count != self.last;
        self.last = count;
        match (advanced, self.ready) {
            (false, _) => None,
            (true, false) => {
                self.ready = true;
                Some(Kick::Ready)
            }
            (true, true) => Some(Kick::Watchdog),
        }
    }
    /// Whether `READY=1` has been sent.
    pub fn is_ready(&self) -> bool {
        self.ready
    }
}

/// Look period before the loop has started.
const READY_LOOK: Duration = Duration::from_millis(10);
/// Look period after `READY=1` without a watchdog: only `STOPPING=1` is left to send.
const IDLE_LOOK: Duration = Duration::from_millis(500);

/// How long [`Notifier::stop`] waits for the thread's last message.
const STOP_PATIENCE: Duration = Duration::from_secs(1);

/// The notifier thread (none when `NOTIFY_SOCKET` is unset).
pub struct Notifier {
    heartbeat: Heartbeat,
    running: Option<Running>,
}

struct Running {
    stop: Arc<AtomicBool>,
    looks: Arc<AtomicU64>,
    thread: JoinHandle<()>,
}

impl Notifier {
    /// A notifier for `heartbeat`: a thread when `NOTIFY_SOCKET` is set
    /// (the watchdog's period from `WATCHDOG_USEC`, for this process only
    /// when `WATCHDOG_PID` says so), else nothing at all.
    pub fn from_env(heartbeat: Heartbeat) -> Notifier {
        if std::env::var_os("NOTIFY_SOCKET").is_none() {
            return Notifier { heartbeat, running: None };
        }
        let look = sd_notify::watchdog_enabled().map(|w| (w / 2).max(Duration::from_millis(1)));
        let stop = Arc::new(AtomicBool::new(false));
        let looks = Arc::new(AtomicU64::new(0));
        let (hb, s, l) = (heartbeat.clone(), stop.clone(), looks.clone());
        let thread = std::thread::Builder::new().name("sd-notify".into()).spawn(move || notify_loop(&hb, look, &s, &l));
        match thread {
            Ok(thread) => Notifier { heartbeat, running: Some(Running { stop, looks, thread }) },
            Err(e) => {
                eprintln!("sd-notify: notifier thread not started ({e}): no readiness or watchdog kicks");
                Notifier { heartbeat, running: None }
            }
        }
    }
    /// The loop's counter.
    pub fn heartbeat(&self) -> &Heartbeat {
        &self.heartbeat
    }
    /// Whether a thread runs (`NOTIFY_SOCKET` was set).
    pub fn is_active(&self) -> bool {
        self.running.is_some()
    }
    /// Looks the thread has made so far (each after its message, if any,
    /// was sent): lets a test wait for looks instead of guessing times.
    pub fn looks(&self) -> u64 {
        self.running.as_ref().map_or(0, |r| r.looks.load(Ordering::Acquire))
    }
    /// Ends the thread: `STOPPING=1` if it had sent `READY=1`, then no more
    /// messages. Call after the loop, off the critical path.
    pub fn stop(mut self) {
        self.halt();
    }
    fn halt(&mut self) {
        if let Some(r) = self.running.take() {
            r.stop.store(true, Ordering::Release);
            r.thread.thread().unpark();
            // A datagram send blocks while the manager's queue is full (it
            // is not reading): wait for the thread a bounded time, then
            // leave it to the process's exit rather than hang the service.
            let until = std::time::Instant::now() + STOP_PATIENCE;
            while !r.thread.is_finished() && std::time::Instant::now() < until {
                std::thread::sleep(Duration::from_millis(5));
            }
            if r.thread.is_finished() {
                let _ = r.thread.join();
            } else {
                eprintln!("sd-notify: the service manager is not reading its socket; STOPPING=1 not sent");
            }
        }
    }
}

impl Drop for Notifier {
    fn drop(&mut self) {
        self.halt();
    }
}

/// Not real-time: `SCHED_OTHER`, and on the online CPUs the spawning thread
/// was not pinned to (where there are any), so the kicks never take the
/// loop's core. Best effort: a refusal leaves the inherited settings.
fn demote_this_thread() {
    // SAFETY: plain system calls on the calling thread with initialised
    // plain-data arguments.
    unsafe {
        let param = libc::sched_param { sched_priority: 0 };
        libc::sched_setscheduler(0, libc::SCHED_OTHER, &param);
        let mine = crate::os::current_affinity();
        let others: Vec<usize> = (0..crate::os::online_cpus()).filter(|c| !mine.contains(c)).collect();
        if !others.is_empty() {
            let mut set: libc::cpu_set_t = core::mem::zeroed();
            for c in others {
                libc::CPU_SET(c, &mut set);
            }
            libc::sched_setaffinity(0, core::mem::size_of::<libc::cpu_set_t>(), &set);
        }
    }
}

fn notify_loop(hb: &Heartbeat, watchdog_look: Option<Duration>, stop: &AtomicBool, looks: &AtomicU64) {
    demote_this_thread();
    let mut watch = Watch::default();
    while !stop.load(Ordering::Acquire) {
        let period = match (watch.is_ready(), watchdog_look) {
            (false, _) => READY_LOOK,
            (true, Some(p)) => p,
            (true, None) => IDLE_LOOK,
        };
        std::thread::park_timeout(period);
        if stop.load(Ordering::Acquire) {
            break;
        }
        let kick = watch.look(hb.count());
        let state = match kick {
            Some(Kick::Ready) => Some(NotifyState::Ready),
            Some(Kick::Watchdog) if watchdog_look.is_some() => Some(NotifyState::Watchdog),
            _ => None,
        };
        if let Some(state) = state {
            // A lost datagram is the service manager's to notice (a missed
            // kick); nothing here may stop the loop.
            let _ = sd_notify::notify(&[state]);
        }
        looks.fetch_add(1, Ordering::Release);
    }
    if watch.is_ready() {
        let _ = sd_notify::notify(&[NotifyState::Stopping]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ready_once_then_watchdog_only_while_advancing() {
        let mut w = Watch::default();
        assert_eq!(w.look(0), None, "no tick yet: not ready");
        assert_eq!(w.look(3), Some(Kick::Ready));
        assert_eq!(w.look(7), Some(Kick::Watchdog));
        assert_eq!(w.look(7), None, "stalled loop: no kick");
        assert_eq!(w.look(7), None);
        assert_eq!(w.look(8), Some(Kick::Watchdog), "resumed");
    }

    #[test]
    fn heartbeat_counts() {
        let h = Heartbeat::new();
        let seen = h.clone();
        h.beat();
        h.beat();
        assert_eq!(seen.count(), 2);
    }
}
