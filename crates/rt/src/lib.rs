//! # horizon-rt — the real-time plumbing of horizon's services
//!
//! * [`DeadlineLoop`]: a periodic loop on absolute `CLOCK_MONOTONIC`
//!   deadlines. Each tick sleeps with `clock_nanosleep(TIMER_ABSTIME)` until
//!   `spin_margin` before the deadline, then spins on the clock to the
//!   deadline itself. Absolute deadlines never drift (a relative sleep adds the
//!   compute time and the wake-up latency to every period); the short spin
//!   hides the kernel's wake-up latency and timer slack, at the cost of
//!   burning at most `spin_margin` of CPU per tick. 80 µs is the default: on
//!   a stock (non-PREEMPT_RT) kernel the wake-up latency of a SCHED_FIFO
//!   thread is typically 5-60 µs, so the spin absorbs most wake-ups while
//!   costing < 10% of a 1 ms period.
//! * [`OverrunPolicy`]: what happens when a tick's work ends after the next
//!   deadline. `SkipMissed` (default) re-phases to the next deadline still in
//!   the future and counts the ticks that were skipped: a controller must act
//!   on the newest state, and a burst of back-to-back catch-up ticks would
//!   only compute stale commands. `CatchUp` runs the missed ticks back to back
//!   (for a simulation that must keep its tick count).
//! * [`RtConfig`] / [`apply`] / [`RtReport`]: core pinning
//!   (`sched_setaffinity`), `SCHED_FIFO` with a priority
//!   (`sched_setscheduler`), `mlockall(MCL_CURRENT|MCL_FUTURE)`, stack
//!   prefaulting and a 1 ns timer slack. Each can fail without root or
//!   `CAP_SYS_NICE`/`CAP_IPC_LOCK`; the report says what was requested and what
//!   was granted (read back from the kernel), and nothing aborts.
//! * [`Latency`]: an HdrHistogram of nanoseconds with a fixed range
//!   (1 ns … 60 s, 3 significant digits), allocated once at setup. Recording
//!   clamps into the range and never allocates (tested with a counting
//!   allocator in `tests/no_alloc.rs`), so it is safe inside the loop.
//!   Percentiles and HdrHistogram interval logs are produced at the end, off
//!   the critical path.
//! * [`floor_loop`]: the same deadline loop doing nothing, to measure the
//!   machine's own wake-up lateness floor in the same run; [`FloorCompanion`]
//!   runs it on its own thread beside the real loop for the whole run.
//! * [`shutdown`]: a SIGINT/SIGTERM flag (no `SA_RESTART`, so a sleeping loop
//!   wakes up and sees it).
//! * [`watchdog`]: systemd readiness and watchdog kicks (`sd-notify`) from a
//!   non-real-time thread, only while the loop's [`Heartbeat`] advances.
//!
//! One concept per module: [`clock`], [`deadline`], [`floor`], [`poll`],
//! [`latency`], [`os`] (the OS settings and their report), [`keep_awake`]
//! [`shutdown`] and [`watchdog`]; everything public is re-exported here. The services'
//! command line, ports and summaries are in `horizon-service`.
#![warn(missing_docs)]

pub mod clock;
pub mod deadline;
pub mod floor;
pub mod keep_awake;
pub mod latency;
pub mod os;
pub mod poll;
pub mod shutdown;
pub mod silence;
pub mod watchdog;

pub use clock::{first_deadline_on_grid, monotonic_ns, sleep_until, MS, US};
pub use deadline::{DeadlineLoop, LoopStats, LoopSummary, OverrunPolicy, Tick};
pub use floor::{floor_loop, FloorCompanion, FloorWindows, FLOOR_WINDOW_NS};
pub use hdrhistogram;
pub use keep_awake::KeepAwake;
pub use latency::{
    for_each_interval, percentile_curve, read_hlog, read_hlog_intervals, write_hlog, Latency, LatencySummary,
    LogInterval,
};
pub use os::{
    apply, best_effort_thread, current_affinity, current_scheduler, fifo_priorities, online_cpus, Grant, RtConfig,
    RtReport,
};
pub use poll::spin_poll;
pub use watchdog::{Heartbeat, Notifier};
