//! The machine's own wake-up lateness floor: the deadline loop doing no
//! work, before a run ([`floor_loop`]) or beside it on its own thread
//! ([`FloorCompanion`]).

use crate::clock::monotonic_ns;
use crate::deadline::{DeadlineLoop, LoopStats, OverrunPolicy};
use crate::os::{apply, RtConfig, RtReport};
use crate::shutdown;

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
        let handle = std::thread::Builder::new().name("floor".into()).spawn(move || {
            let report = apply(&RtConfig { lock_memory: false, ..rt });
            let mut lp = DeadlineLoop::new(period_ns, spin_margin_ns, OverrunPolicy::SkipMissed, first_deadline_ns);
            lp.stats.lateness.name = "floor_concurrent_lateness";
            lp.stats.sleep_lateness.name = "floor_concurrent_sleep_lateness";
            lp.stats.compute.name = "floor_concurrent_compute";
            while !flag.load(std::sync::atomic::Ordering::Relaxed) && !shutdown::requested() {
                let t = lp.wait();
                lp.finish(&t);
            }
            (lp.stats, report)
        })?;
        Ok(FloorCompanion { stop, handle })
    }

    /// Stops the companion (within one period) and returns its figures and
    /// what its thread was granted.
    pub fn stop(self) -> Option<(LoopStats, RtReport)> {
        self.stop.store(true, std::sync::atomic::Ordering::Relaxed);
        self.handle.join().ok()
    }
}
