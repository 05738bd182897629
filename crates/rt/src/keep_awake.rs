//! An experimental busy thread that keeps the real-time loop's core from
//! idling (see [`KeepAwake`] for why and at what cost).

use serde_json::json;

use crate::os::{current_affinity, errno_string, Grant};
use crate::shutdown;

/// A lowest-priority (`SCHED_IDLE`) busy thread pinned to the real-time
/// loop's core, so that the core never goes idle. Why: on a VM a vCPU
/// that idles executes HLT and the host deschedules it; its next timer
/// wake-up then waits for the host to run the vCPU again, which is where
/// the millisecond lateness tails come from. With the core kept busy the
/// timer interrupt preempts a running vCPU instead, and the controller's
/// lateness p99 drops to about a tenth of a microsecond. The cost: the core
/// is 100 % busy, and the host sees a vCPU that never idles; under
/// sustained use a host with a CPU quota throttles the whole VM for it
/// (lateness p99 of many milliseconds, ticks lost), so it is off by default
/// and experimental (the controller's `--keep-awake`); on a machine whose
/// cores are the controller's own (no CPU quota) it is the classic
/// idle=poll trade. A SCHED_FIFO thread still preempts the spinner at once.
/// The spin is a plain loop without the `PAUSE` instruction, which would
/// hand the host a pause-loop exit. (The measurements behind these figures:
/// `bench/log/2026-12-18-structure-svc.md`.)
pub struct KeepAwake {
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    handle: std::thread::JoinHandle<Grant>,
}

impl KeepAwake {
    /// Starts the spinner on `core` (not pinned when None). What the kernel
    /// granted (pinning, SCHED_IDLE) comes back from [`KeepAwake::stop`].
    pub fn spawn(core: Option<usize>) -> std::io::Result<KeepAwake> {
        let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let flag = stop.clone();
        let handle = std::thread::Builder::new().name("keep-awake".into()).spawn(move || {
            let pinned = core.is_none_or(|c| core_affinity::set_for_current(core_affinity::CoreId { id: c }));
            let param = libc::sched_param { sched_priority: 0 };
            // SAFETY: plain syscall on the calling thread (pid 0) with a valid param.
            let idle = unsafe { libc::sched_setscheduler(0, libc::SCHED_IDLE, &param) } == 0;
            let detail = format!(
                "{}; {}",
                if pinned {
                    format!("allowed cpus {:?}", current_affinity())
                } else {
                    format!("pinning failed: {}", errno_string())
                },
                if idle { "SCHED_IDLE".to_string() } else { format!("SCHED_IDLE refused: {}", errno_string()) }
            );
            while !flag.load(std::sync::atomic::Ordering::Relaxed) && !shutdown::requested() {
                // A few hundred loads between flag checks; no PAUSE (see above).
                for _ in 0..256 {
                    std::hint::black_box(&flag);
                }
            }
            Grant { requested: json!({ "core": core, "policy": "SCHED_IDLE" }), granted: pinned && idle, detail }
        })?;
        Ok(KeepAwake { stop, handle })
    }

    /// Stops the spinner and returns what it was granted.
    pub fn stop(self) -> Option<Grant> {
        self.stop.store(true, std::sync::atomic::Ordering::Relaxed);
        self.handle.join().ok()
    }
}
