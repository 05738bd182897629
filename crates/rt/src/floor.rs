//! The machine's own wake-up lateness floor: the deadline loop doing no
//! work, before a run ([`floor_loop`]) or beside it on its own thread
//! ([`FloorCompanion`]).

use crate::clock::monotonic_ns;
use crate::deadline::{DeadlineLoop, LoopStats, OverrunPolicy};
use crate::os::{apply, RtConfig, RtReport};
use crate::shutdown;
use crate::Latency;
use hdrhistogram::Histogram;

/// Runs the bare deadline loop (no work) for `ticks` ticks and returns its
/// wake-up lateness: the floor this machine, kernel and load allow.
pub fn floor_loop(period_ns: u64, spin_margin_ns: u64, ticks: u64) -> LoopStats {
    let mut lp = DeadlineLoop::new(period_ns, spin_margin_ns, OverrunPolicy::SkipMissed, monotonic_ns() + period_ns);
    lp.stats.lateness.name = "floor_lateness";
    lp.stats.sleep_lateness.name = "floor_sleep_lateness";
    lp.stats.compute.name = "floor_compute";
    for _ in 0..ticks {
        let t = lp.wait();
        if shutdown::requested() {
            break;
        }
        lp.finish(&t);
    }
    lp.stats
}

/// A bare deadline loop on its own thread, running *beside* a service's loop
/// for the whole run: the floor measured under the same host stalls, load
/// and duration as the loop it is compared with (a floor measured before the
/// run sees a shorter, quieter stretch of time and flatters or shames the
/// real loop by chance). Same core and priority as asked for in `rt`, same
/// period and spin margin, deadlines offset by half a period so the two
/// loops never want the CPU at the same instant.
pub struct FloorCompanion {
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    handle: std::thread::JoinHandle<(LoopStats, RtReport)>,
    windows: Option<FloorWindows>,
}

/// Length of the companion's lateness windows (ns): the live status's.
pub const FLOOR_WINDOW_NS: u64 = 1_000_000_000;

/// The owning loop's side of the companion's lateness windows: the
/// companion cuts its lateness into [`FLOOR_WINDOW_NS`] windows (a swap
/// with an empty histogram, no allocation) and queues the full ones; the
/// owner hands it empty histograms and takes the full ones
/// ([`FloorWindows::exchange`]), e.g. into its live status, so the floor
/// of every window can be set beside the loop's own lateness.
pub struct FloorWindows {
    full: rtrb::Consumer<Histogram<u64>>,
    spares: rtrb::Producer<Histogram<u64>>,
}

impl FloorWindows {
    /// Gives the companion the empty histogram `fresh` and takes its
    /// oldest full window, if one is queued. Wait-free and allocation-free:
    /// when the companion has spares enough, `fresh` comes straight back
    /// (as an empty window) rather than being dropped here.
    pub fn exchange(&mut self, fresh: Histogram<u64>) -> Option<Histogram<u64>> {
        if self.spares.slots() == 0 {
            return Some(self.full.pop().unwrap_or(fresh));
        }
        let _ = self.spares.push(fresh);
        self.full.pop().ok()
    }
}

impl FloorCompanion {
    /// Starts the companion; its first deadline is `first_deadline_ns`.
    /// Memory locking is left to the owning service (it is per process).
    pub fn spawn(
        rt: RtConfig,
        period_ns: u64,
        spin_margin_ns: u64,
        first_deadline_ns: u64,
    ) -> std::io::Result<FloorCompanion> {
        let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let flag = stop.clone();
        // Two full windows may wait; two spares are ready at the start.
        let (mut full_tx, full_rx) = rtrb::RingBuffer::<Histogram<u64>>::new(2);
        let (mut spares_tx, mut spares_rx) = rtrb::RingBuffer::<Histogram<u64>>::new(4);
        for _ in 0..2 {
            let _ = spares_tx.push(Latency::histogram());
        }
        let handle = std::thread::Builder::new().name("floor".into()).spawn(move || {
            let report = apply(&RtConfig { lock_memory: false, ..rt });
            let mut lp = DeadlineLoop::new(period_ns, spin_margin_ns, OverrunPolicy::SkipMissed, first_deadline_ns);
            lp.stats.lateness.name = "floor_concurrent_lateness";
            lp.stats.sleep_lateness.name = "floor_concurrent_sleep_lateness";
            lp.stats.compute.name = "floor_concurrent_compute";
            lp.stats.lateness.enable_window();
            let mut cut_ns = first_deadline_ns + FLOOR_WINDOW_NS;
            while !flag.load(std::sync::atomic::Ordering::Relaxed) && !shutdown::requested() {
                let t = lp.wait();
                lp.finish(&t);
                // A window is cut only when it can be queued and a spare
                // is there, so nothing is dropped (freed) on this thread;
                // otherwise the window runs on.
                if t.deadline_ns >= cut_ns && full_tx.slots() > 0 {
                    if let Ok(fresh) = spares_rx.pop() {
                        if let Some(w) = lp.stats.lateness.swap_window(fresh) {
                            let _ = full_tx.push(w);
                        }
                        cut_ns = t.deadline_ns + FLOOR_WINDOW_NS;
                    }
                }
            }
            (lp.stats, report)
        })?;
        Ok(FloorCompanion { stop, handle, windows: Some(FloorWindows { full: full_rx, spares: spares_tx }) })
    }

    /// The owner's side of the companion's lateness windows (once).
    pub fn take_windows(&mut self) -> Option<FloorWindows> {
        self.windows.take()
    }

    /// Stops the companion (within one period) and returns its figures and
    /// what its thread was granted.
    pub fn stop(self) -> Option<(LoopStats, RtReport)> {
        self.stop.store(true, std::sync::atomic::Ordering::Relaxed);
        self.handle.join().ok()
    }
}
