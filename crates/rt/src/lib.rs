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

use std::io::Write;
use std::path::Path;

use hdrhistogram::Histogram;
use serde_json::{json, Value};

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

/// What to do when a tick's work ends after the next deadline.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OverrunPolicy {
    /// Re-phase to the next deadline in the future; the missed ticks are
    /// skipped and counted (`LoopStats::skipped`).
    SkipMissed,
    /// Keep the schedule: missed ticks run back to back until caught up.
    CatchUp,
}

impl OverrunPolicy {
    pub fn name(&self) -> &'static str {
        match self {
            OverrunPolicy::SkipMissed => "skip-missed",
            OverrunPolicy::CatchUp => "catch-up",
        }
    }
    pub fn from_name(s: &str) -> Option<OverrunPolicy> {
        match s {
            "skip-missed" | "skip" => Some(OverrunPolicy::SkipMissed),
            "catch-up" | "catchup" => Some(OverrunPolicy::CatchUp),
            _ => None,
        }
    }
}

/// A fixed-range latency histogram in ns. Allocated at construction; recording
/// never allocates.
pub struct Latency {
    pub name: &'static str,
    pub hist: Histogram<u64>,
}

impl Latency {
    /// Highest trackable value: 60 s.
    pub const HIGH_NS: u64 = 60_000_000_000;

    pub fn new(name: &'static str) -> Latency {
        Latency { name, hist: Histogram::new_with_bounds(1, Self::HIGH_NS, 3).expect("static bounds are valid") }
    }
    /// Records one value (clamped into range; never allocates).
    #[inline]
    pub fn record(&mut self, ns: u64) {
        self.hist.saturating_record(ns);
    }
    /// Records `now − stamp` (0 if the stamp is in the future or missing).
    #[inline]
    pub fn record_since(&mut self, stamp_ns: u64, now_ns: u64) {
        if stamp_ns != 0 {
            self.record(now_ns.saturating_sub(stamp_ns));
        }
    }
    pub fn count(&self) -> u64 {
        self.hist.len()
    }
    /// `{count, p50, p99, p999, max, mean}` in µs.
    pub fn summary_us(&self) -> Value {
        let h = &self.hist;
        if h.is_empty() {
            return json!({ "count": 0 });
        }
        let us = |v: u64| (v as f64 / 1e3 * 1000.0).round() / 1000.0;
        json!({
            "count": h.len(),
            "p50": us(h.value_at_quantile(0.50)),
            "p99": us(h.value_at_quantile(0.99)),
            "p999": us(h.value_at_quantile(0.999)),
            "max": us(h.max()),
            "mean": (h.mean() / 1e3 * 1000.0).round() / 1000.0,
        })
    }
}

/// Writes histograms as one HdrHistogram interval log (V2 + deflate, base64),
/// one tagged interval per histogram, values in ns. `duration_s` is the run's
/// length. Setup/teardown only (allocates, does I/O).
pub fn write_hlog(path: &Path, duration_s: f64, hists: &[&Latency]) -> std::io::Result<()> {
    use hdrhistogram::serialization::interval_log::{IntervalLogWriterBuilder, Tag};
    use hdrhistogram::serialization::V2DeflateSerializer;
    let mut file = std::io::BufWriter::new(std::fs::File::create(path)?);
    let mut ser = V2DeflateSerializer::new();
    let mut builder = IntervalLogWriterBuilder::new();
    builder.add_comment("horizon latency histograms, values in ns");
    let mut w = builder.begin_log_with(&mut file, &mut ser)?;
    for l in hists {
        w.write_histogram(
            &l.hist,
            std::time::Duration::ZERO,
            std::time::Duration::from_secs_f64(duration_s.max(0.0)),
            Tag::new(l.name),
        )
        .map_err(|e| std::io::Error::other(format!("{e:?}")))?;
    }
    drop(w);
    file.flush()
}

/// Counters and histograms of a [`DeadlineLoop`].
pub struct LoopStats {
    /// Ticks run.
    pub ticks: u64,
    /// Ticks whose work ended after the following deadline (deadline misses).
    pub overruns: u64,
    /// Ticks skipped by [`OverrunPolicy::SkipMissed`].
    pub skipped: u64,
    /// Wake-up lateness: woke − deadline (after the sleep and the spin).
    pub lateness: Latency,
    /// Lateness of the `clock_nanosleep` alone: return from the sleep − the
    /// time slept to (deadline − spin margin), for ticks that slept. This is
    /// the bare-sleep figure (what a 1 kHz `clock_nanosleep` loop without a
    /// spin would see); the spin exists to hide it.
    pub sleep_lateness: Latency,
    /// Compute time: end of work − wake-up.
    pub compute: Latency,
}

impl LoopStats {
    fn new() -> LoopStats {
        LoopStats {
            ticks: 0,
            overruns: 0,
            skipped: 0,
            lateness: Latency::new("lateness"),
            sleep_lateness: Latency::new("sleep_lateness"),
            compute: Latency::new("compute"),
        }
    }
    pub fn to_json(&self) -> Value {
        json!({
            "ticks": self.ticks,
            "overruns": self.overruns,
            "deadline_misses": self.overruns,
            "skipped": self.skipped,
            "lateness_us": self.lateness.summary_us(),
            "sleep_lateness_us": self.sleep_lateness.summary_us(),
            "compute_us": self.compute.summary_us(),
        })
    }
}

/// One tick of a [`DeadlineLoop`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tick {
    /// 0-based index on the schedule (skipped ticks count).
    pub index: u64,
    /// The deadline this tick was released at.
    pub deadline_ns: u64,
    /// When it actually started.
    pub woke_ns: u64,
}

/// A periodic loop on absolute deadlines (see the crate docs).
pub struct DeadlineLoop {
    period_ns: u64,
    spin_margin_ns: u64,
    policy: OverrunPolicy,
    first_ns: u64,
    next_ns: u64,
    pub stats: LoopStats,
}

impl DeadlineLoop {
    /// Default spin margin: 80 µs.
    pub const DEFAULT_SPIN_NS: u64 = 80 * US;

    /// A loop with `period_ns`, whose first deadline is `first_deadline_ns`.
    /// Allocates its histograms here, never later.
    pub fn new(period_ns: u64, spin_margin_ns: u64, policy: OverrunPolicy, first_deadline_ns: u64) -> DeadlineLoop {
        assert!(period_ns > 0, "period must be > 0");
        DeadlineLoop {
            period_ns,
            spin_margin_ns: spin_margin_ns.min(period_ns),
            policy,
            first_ns: first_deadline_ns,
            next_ns: first_deadline_ns,
            stats: LoopStats::new(),
        }
    }
    pub fn period_ns(&self) -> u64 {
        self.period_ns
    }
    pub fn policy(&self) -> OverrunPolicy {
        self.policy
    }
    /// The next deadline.
    pub fn next_deadline_ns(&self) -> u64 {
        self.next_ns
    }

    /// Waits for the next deadline (sleep, then spin) and records the
    /// wake-up lateness. Returns early (unrecorded tick) if shutdown was
    /// requested during the sleep; check [`shutdown::requested`].
    #[inline]
    pub fn wait(&mut self) -> Tick {
        let deadline = self.next_ns;
        let wake = deadline.saturating_sub(self.spin_margin_ns);
        let mut now = monotonic_ns();
        if now < wake {
            sleep_until(wake);
            now = monotonic_ns();
            if !shutdown::requested() {
                self.stats.sleep_lateness.record(now.saturating_sub(wake));
            }
        }
        while now < deadline {
            if shutdown::requested() {
                break;
            }
            core::hint::spin_loop();
            now = monotonic_ns();
        }
        self.stats.lateness.record(now.saturating_sub(deadline));
        Tick { index: (deadline - self.first_ns) / self.period_ns, deadline_ns: deadline, woke_ns: now }
    }

    /// Ends a tick: records its compute time, counts an overrun if the work
    /// ended after the following deadline and applies the overrun policy.
    /// Returns the number of ticks skipped.
    #[inline]
    pub fn finish(&mut self, tick: &Tick) -> u64 {
        let now = monotonic_ns();
        self.stats.ticks += 1;
        self.stats.compute.record(now.saturating_sub(tick.woke_ns));
        let mut next = tick.deadline_ns + self.period_ns;
        let mut skipped = 0;
        if now > next {
            self.stats.overruns += 1;
            if self.policy == OverrunPolicy::SkipMissed {
                skipped = (now - next) / self.period_ns + 1;
                next += skipped * self.period_ns;
                self.stats.skipped += skipped;
            }
        }
        self.next_ns = next;
        skipped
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

/// A lowest-priority (`SCHED_IDLE`) busy thread pinned to the real-time
/// loop's core, so that the core never goes idle. Why: on this VM a vCPU
/// that idles executes HLT and the host deschedules it; its next timer
/// wake-up then waits for the host to run the vCPU again, which is where
/// the 0.3–3 ms lateness tails come from. With the core kept busy the timer
/// interrupt preempts a running vCPU instead (measured Dec 14, 06:07: the
/// controller's lateness p99 0.1 µs in 4 of 4 runs against 267–1839 µs
/// without, the bare nanosleep p99 beside it 15–31 µs against 252–2138 µs).
/// The cost: the core is 100 % busy, and the host sees a vCPU that never
/// idles. Under sustained use this VM's host throttles for it: 3 × 3 runs of
/// `bench/service_latency.sh` back to back with it on gave lateness p99
/// 9.5–14 ms and lost 20–50 % of the ticks (06:17), so it is off by default
/// and experimental (the controller's `--keep-awake`); on a machine whose
/// cores are the controller's own (no CPU quota) it is the classic
/// idle=poll trade. A SCHED_FIFO thread still preempts the spinner at once.
/// The spin is a plain loop without the `PAUSE` instruction, which would
/// hand the host a pause-loop exit.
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

/// Busy-polls `poll` until it returns `Some` or the clock reaches `until_ns`
/// (or shutdown is requested): the bounded "spin for an expected arrival"
/// that follows a [`DeadlineLoop::wait`]. `poll` is called at least once, so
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

/// What a service asks of the OS for its real-time thread.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct RtConfig {
    /// Pin the calling thread to this CPU.
    pub core: Option<usize>,
    /// SCHED_FIFO with this priority (1-99).
    pub priority: Option<i32>,
    /// mlockall(MCL_CURRENT | MCL_FUTURE).
    pub lock_memory: bool,
    /// Bytes of stack to touch so that they are resident (0: none).
    pub prefault_stack: usize,
}

/// One requested item and what the kernel granted.
#[derive(Clone, Debug, PartialEq)]
pub struct Grant {
    pub requested: Value,
    pub granted: bool,
    /// What the kernel reports now (e.g. the affinity mask) or the error.
    pub detail: String,
}

impl Grant {
    fn not_requested() -> Grant {
        Grant { requested: Value::Null, granted: false, detail: "not requested".into() }
    }
    pub fn to_json(&self) -> Value {
        json!({ "requested": self.requested, "granted": self.granted, "detail": self.detail })
    }
}

/// What was requested and what was granted. Never a reason to abort.
#[derive(Clone, Debug, PartialEq)]
pub struct RtReport {
    pub euid: u32,
    pub cpus_online: usize,
    pub affinity: Grant,
    pub sched_fifo: Grant,
    pub mlockall: Grant,
    pub timer_slack: Grant,
    pub prefault_stack: Grant,
}

impl RtReport {
    pub fn to_json(&self) -> Value {
        json!({
            "euid": self.euid,
            "cpus_online": self.cpus_online,
            "affinity": self.affinity.to_json(),
            "sched_fifo": self.sched_fifo.to_json(),
            "mlockall": self.mlockall.to_json(),
            "timer_slack": self.timer_slack.to_json(),
            "prefault_stack": self.prefault_stack.to_json(),
        })
    }
    /// Whether everything requested was granted.
    pub fn all_granted(&self) -> bool {
        [&self.affinity, &self.sched_fifo, &self.mlockall, &self.timer_slack, &self.prefault_stack]
            .iter()
            .all(|g| g.requested.is_null() || g.granted)
    }
}

fn errno_string() -> String {
    std::io::Error::last_os_error().to_string()
}

/// The CPUs the calling thread may run on.
pub fn current_affinity() -> Vec<usize> {
    // SAFETY: cpu_set_t is plain data; sched_getaffinity fills it.
    unsafe {
        let mut set: libc::cpu_set_t = core::mem::zeroed();
        if libc::sched_getaffinity(0, core::mem::size_of::<libc::cpu_set_t>(), &mut set) != 0 {
            return Vec::new();
        }
        (0..libc::CPU_SETSIZE as usize).filter(|&c| libc::CPU_ISSET(c, &set)).collect()
    }
}

/// The calling thread's scheduling policy name and priority.
pub fn current_scheduler() -> (String, i32) {
    // SAFETY: plain syscalls on the calling thread.
    unsafe {
        let policy = libc::sched_getscheduler(0);
        let mut p: libc::sched_param = core::mem::zeroed();
        libc::sched_getparam(0, &mut p);
        let name = match policy {
            libc::SCHED_OTHER => "SCHED_OTHER",
            libc::SCHED_FIFO => "SCHED_FIFO",
            libc::SCHED_RR => "SCHED_RR",
            libc::SCHED_BATCH => "SCHED_BATCH",
            libc::SCHED_IDLE => "SCHED_IDLE",
            _ => "other",
        };
        (name.to_string(), p.sched_priority)
    }
}

#[inline(never)]
fn touch_stack(bytes: usize) {
    const CHUNK: usize = 16 * 1024;
    fn rec(left: usize) {
        let mut buf = [0u8; CHUNK];
        // SAFETY: volatile write to a local buffer so it is not optimised out.
        unsafe { core::ptr::write_volatile(buf.as_mut_ptr(), 1) };
        if left > CHUNK {
            rec(left - CHUNK);
        }
        core::hint::black_box(&buf);
    }
    rec(bytes)
}

/// Applies `cfg` to the calling thread and reports what was granted.
pub fn apply(cfg: &RtConfig) -> RtReport {
    // SAFETY: plain syscalls; every pointer passed is to a valid local.
    let euid = unsafe { libc::geteuid() };
    let cpus_online = unsafe { libc::sysconf(libc::_SC_NPROCESSORS_ONLN) }.max(1) as usize;

    let affinity = match cfg.core {
        None => Grant { detail: format!("not requested; allowed {:?}", current_affinity()), ..Grant::not_requested() },
        Some(core) => {
            // Pin with core_affinity, then read the mask back from the kernel.
            let ok = core_affinity::set_for_current(core_affinity::CoreId { id: core });
            let now = current_affinity();
            let granted = ok && now == vec![core];
            let detail =
                if ok { format!("allowed cpus {now:?}") } else { format!("{} (allowed {now:?})", errno_string()) };
            Grant { requested: json!(core), granted, detail }
        }
    };

    // A normal thread's sleeps may be deferred by up to its timer slack
    // (50 µs by default): ask for 1 ns (a SCHED_FIFO thread then has 0).
    let timer_slack = {
        let rc = unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, 1 as libc::c_ulong, 0, 0, 0) };
        let now = unsafe { libc::prctl(libc::PR_GET_TIMERSLACK, 0, 0, 0, 0) };
        Grant { requested: json!(1), granted: rc == 0 && now <= 1, detail: format!("timer slack {now} ns") }
    };

    let sched_fifo = match cfg.priority {
        None => {
            let (p, prio) = current_scheduler();
            Grant { detail: format!("not requested; running {p} {prio}"), ..Grant::not_requested() }
        }
        Some(prio) => {
            // SCHED_FIFO through thread-priority (a realtime policy takes the
            // cross-platform value 1..=99 as the POSIX priority as is).
            use thread_priority::{
                set_thread_priority_and_policy, thread_native_id, RealtimeThreadSchedulePolicy, ThreadPriority,
                ThreadPriorityValue, ThreadSchedulePolicy,
            };
            let err = match u8::try_from(prio).ok().and_then(|p| ThreadPriorityValue::try_from(p).ok()) {
                None => Some(format!("priority {prio} outside 1..=99")),
                Some(v) => set_thread_priority_and_policy(
                    thread_native_id(),
                    ThreadPriority::Crossplatform(v),
                    ThreadSchedulePolicy::Realtime(RealtimeThreadSchedulePolicy::Fifo),
                )
                .err()
                .map(|e| format!("{e:?}")),
            };
            let (p, got) = current_scheduler();
            let granted = p == "SCHED_FIFO" && got == prio;
            let detail = match err {
                Some(e) => format!("{e} (running {p} {got})"),
                None => format!("running {p} {got}"),
            };
            Grant { requested: json!(prio), granted, detail }
        }
    };

    let mlockall = if cfg.lock_memory {
        let rc = unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) };
        if rc == 0 {
            Grant { requested: json!(true), granted: true, detail: "MCL_CURRENT|MCL_FUTURE".into() }
        } else {
            Grant { requested: json!(true), granted: false, detail: errno_string() }
        }
    } else {
        Grant::not_requested()
    };

    let prefault_stack = if cfg.prefault_stack > 0 {
        touch_stack(cfg.prefault_stack);
        Grant { requested: json!(cfg.prefault_stack), granted: true, detail: "touched".into() }
    } else {
        Grant::not_requested()
    };

    RtReport { euid, cpus_online, affinity, sched_fifo, mlockall, timer_slack, prefault_stack }
}

/// A SIGINT/SIGTERM flag.
pub mod shutdown {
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
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn skip_missed_rephases_and_counts() {
        let p = MS;
        let mut lp = DeadlineLoop::new(p, 50 * US, OverrunPolicy::SkipMissed, monotonic_ns() + p);
        let t = lp.wait();
        assert!(t.woke_ns >= t.deadline_ns);
        // Work for 3.5 periods: the next three deadlines are missed.
        while monotonic_ns() < t.deadline_ns + 3 * p + p / 2 {}
        let skipped = lp.finish(&t);
        assert!(skipped >= 3, "skipped {skipped}");
        assert_eq!(lp.stats.overruns, 1);
        assert!(lp.next_deadline_ns() > monotonic_ns());
        assert_eq!((lp.next_deadline_ns() - t.deadline_ns) % p, 0, "stays on the grid");
    }

    #[test]
    fn catch_up_keeps_the_schedule() {
        let p = MS;
        let mut lp = DeadlineLoop::new(p, 50 * US, OverrunPolicy::CatchUp, monotonic_ns() + p);
        let t = lp.wait();
        while monotonic_ns() < t.deadline_ns + 2 * p + p / 2 {}
        assert_eq!(lp.finish(&t), 0);
        assert_eq!(lp.next_deadline_ns(), t.deadline_ns + p);
        let t2 = lp.wait();
        assert_eq!(t2.index, t.index + 1);
        assert_eq!(lp.stats.skipped, 0);
    }

    #[test]
    fn floor_loop_runs_every_tick() {
        let s = floor_loop(MS, 50 * US, 50);
        assert!(s.ticks >= 1 && s.ticks <= 50);
        assert_eq!(s.lateness.count(), s.ticks);
        // Every tick that slept has a bare-sleep lateness; with no work the
        // loop sleeps in every tick unless a stall ate the whole period.
        assert!(
            s.sleep_lateness.count() >= 1 && s.sleep_lateness.count() <= s.ticks,
            "{} of {}",
            s.sleep_lateness.count(),
            s.ticks
        );
    }

    #[test]
    fn floor_companion_runs_beside_and_stops() {
        let t0 = monotonic_ns();
        let c = FloorCompanion::spawn(RtConfig::default(), MS, 50 * US, t0 + MS / 2).unwrap();
        std::thread::sleep(std::time::Duration::from_millis(200));
        let (s, _report) = c.stop().expect("companion thread panicked");
        let elapsed_ms = (monotonic_ns() - t0) / MS;
        assert!(s.ticks >= 1, "the companion never ticked in 200 ms");
        assert!(s.ticks + s.skipped <= elapsed_ms + 2, "{} ticks + {} skipped in {elapsed_ms} ms", s.ticks, s.skipped);
        assert_eq!(s.lateness.count(), s.ticks);
    }

    #[test]
    fn keep_awake_starts_and_stops() {
        let k = KeepAwake::spawn(None).unwrap();
        std::thread::sleep(std::time::Duration::from_millis(20));
        let g = k.stop().expect("keep-awake thread panicked");
        assert_eq!(g.requested["policy"], "SCHED_IDLE");
        assert!(!g.detail.is_empty());
    }

    #[test]
    fn grid_deadlines() {
        assert_eq!(first_deadline_on_grid(1000, 10, 500), 1000);
        assert_eq!(first_deadline_on_grid(1000, 10, 1000), 1000);
        assert_eq!(first_deadline_on_grid(1000, 10, 1001), 1010);
        assert_eq!(first_deadline_on_grid(1000, 10, 1010), 1010);
    }

    #[test]
    fn report_never_aborts() {
        // Request things that may or may not be granted here; it must not panic.
        let r = apply(&RtConfig { core: Some(0), priority: None, lock_memory: false, prefault_stack: 64 * 1024 });
        let j = r.to_json();
        assert!(j["affinity"]["detail"].is_string());
        assert!(r.prefault_stack.granted);
    }

    #[test]
    fn hlog_round_trips() {
        use hdrhistogram::serialization::interval_log::{IntervalLogIterator, LogEntry};
        let mut a = Latency::new("hop_state");
        for v in [1_000u64, 2_000, 3_000] {
            a.record(v);
        }
        let dir = std::env::temp_dir().join(format!("horizon-rt-hlog-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("x.hlog");
        write_hlog(&path, 1.0, &[&a]).unwrap();
        let text = std::fs::read(&path).unwrap();
        let n = IntervalLogIterator::new(&text)
            .filter(|e| matches!(e, Ok(LogEntry::Interval(h)) if h.tag().map(|t| t.as_str()) == Some("hop_state")))
            .count();
        assert_eq!(n, 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }
    #[test]
    fn spin_poll_is_bounded_and_takes_early_values() {
        let t0 = monotonic_ns();
        let (v, now) = spin_poll::<u32>(t0 + 200 * US, || None);
        assert!(v.is_none());
        assert!(now >= t0 + 200 * US);
        // A value already there is taken even with a deadline in the past.
        let (v, _) = spin_poll(0, || Some(7));
        assert_eq!(v, Some(7));
        let mut calls = 0;
        let (v, _) = spin_poll(monotonic_ns() + 50 * MS, || {
            calls += 1;
            if calls == 3 {
                Some(calls)
            } else {
                None
            }
        });
        assert_eq!(v, Some(3));
    }
}

/// Command-line arguments every service takes (flatten into a clap parser).
pub mod cli {
    use super::*;
    use horizon_messages as msg;

    // ------------------------------------------------------------ bounds

    /// The longest run a service (and `horizon run --duration`) accepts: 24 h
    /// (s). A run records at most 2 M plant rows (33 min at 1 kHz) and keeps
    /// fixed-size histograms, so its memory does not grow with the length;
    /// past a day a run is a soak, not an experiment.
    pub const MAX_DURATION_S: f64 = 86_400.0;
    /// `--epoch-ns` may lie at most this far in the future (ns): `horizon
    /// run` sets it 2 s ahead; an epoch an hour away would only hang.
    pub const MAX_EPOCH_AHEAD_NS: u64 = 60 * 1_000 * MS;
    /// The largest spin margin (µs): one period at 1 kHz.
    pub const MAX_SPIN_US: u64 = 1_000;
    /// The largest CPU number accepted by the parser; the machine's own count
    /// ([`online_cpus`]) is checked at setup.
    pub const MAX_CORE: u64 = 4_095;

    /// A number in the flag's messages and `--help`: 86400, 0.5, 1e-12.
    pub fn show_number(x: f64) -> String {
        if x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e7) {
            format!("{x:e}")
        } else {
            format!("{x}")
        }
    }

    /// A clap `value_parser` for a real-valued flag: a finite number in
    /// `[min, max]` (`(min, max]` with `min_open`); anything else is refused
    /// with `expected WHAT in RANGE`, which clap prints after the flag's name
    /// (exit 2). Pair it with `allow_hyphen_values = true` so that a negative
    /// value reaches this message instead of clap's "unexpected argument".
    pub fn real(
        min: f64,
        min_open: bool,
        max: f64,
        what: &'static str,
    ) -> impl Fn(&str) -> Result<f64, String> + Clone + Send + Sync + 'static {
        move |s: &str| {
            let range = format!("{}{}, {}]", if min_open { "(" } else { "[" }, show_number(min), show_number(max));
            let bad = || format!("expected {what} in {range}");
            let x: f64 = s.trim().parse().map_err(|_| bad())?;
            if !x.is_finite() || x < min || (min_open && x <= min) || x > max {
                return Err(bad());
            }
            Ok(x)
        }
    }

    /// A clap `value_parser` for a whole-number flag in `min..=max`; anything
    /// else (a sign, a fraction, too large) is refused with `expected WHAT
    /// from MIN to MAX` (exit 2). Pair it with `allow_hyphen_values = true`.
    pub fn whole<T>(
        min: u64,
        max: u64,
        what: &'static str,
    ) -> impl Fn(&str) -> Result<T, String> + Clone + Send + Sync + 'static
    where
        T: TryFrom<u64> + Clone + Send + Sync + 'static,
    {
        move |s: &str| {
            let bad = || format!("expected {what} from {min} to {max}");
            let x: i128 = s.trim().parse().map_err(|_| bad())?;
            if x < min as i128 || x > max as i128 {
                return Err(bad());
            }
            T::try_from(x as u64).map_err(|_| bad())
        }
    }

    /// The number of online CPUs (`sysconf(_SC_NPROCESSORS_ONLN)`, at least 1).
    pub fn online_cpus() -> usize {
        // SAFETY: sysconf has no preconditions.
        let n = unsafe { libc::sysconf(libc::_SC_NPROCESSORS_ONLN) };
        if n >= 1 {
            n as usize
        } else {
            std::thread::available_parallelism().map_or(1, |n| n.get())
        }
    }

    /// The SCHED_FIFO priority range of this machine
    /// (`sched_get_priority_min/max`; 1..=99 on Linux, the POSIX range if
    /// the calls fail).
    pub fn fifo_priorities() -> (i32, i32) {
        // SAFETY: plain queries with no preconditions.
        let (lo, hi) =
            unsafe { (libc::sched_get_priority_min(libc::SCHED_FIFO), libc::sched_get_priority_max(libc::SCHED_FIFO)) };
        if lo >= 1 && hi >= lo {
            (lo, hi)
        } else {
            (1, 99)
        }
    }

    /// Whether `core` names an online CPU of this machine.
    pub fn check_core(core: usize) -> Result<(), String> {
        let n = online_cpus();
        if core >= n {
            return Err(format!("expected a CPU from 0 to {} (this machine has {n} online CPUs), got {core}", n - 1));
        }
        Ok(())
    }

    /// Whether `priority` is a SCHED_FIFO priority of this machine.
    pub fn check_priority(priority: i32) -> Result<(), String> {
        let (lo, hi) = fifo_priorities();
        if !(lo..=hi).contains(&priority) {
            return Err(format!("expected a SCHED_FIFO priority from {lo} to {hi}, got {priority}"));
        }
        Ok(())
    }

    #[derive(clap::Args, Debug, Clone)]
    pub struct CommonArgs {
        /// Experiment: a TOML file, or `builtin:safe`.
        #[arg(long, default_value = "builtin:safe")]
        pub experiment: String,
        /// Run id: the namespace of this run's services (`horizon/<id>/…`).
        #[arg(long, default_value = "default")]
        pub run_id: String,
        /// Run length (s) after the epoch, in (0, 86400] (24 h); default: the
        /// experiment's `[run] duration`.
        #[arg(long, value_name = "S", allow_hyphen_values = true, value_parser = real(0.0, true, MAX_DURATION_S, "a run length in seconds"))]
        pub duration: Option<f64>,
        /// CLOCK_MONOTONIC ns of run time 0, shared by every service of a run,
        /// at most 60 s ahead; default: 200 ms after this process starts.
        #[arg(long, value_name = "NS", allow_hyphen_values = true, value_parser = whole::<u64>(0, u64::MAX, "a CLOCK_MONOTONIC time in ns"))]
        pub epoch_ns: Option<u64>,
        /// Pin the loop thread to this CPU (0 to the number of online CPUs − 1).
        #[arg(long, value_name = "CPU", allow_hyphen_values = true, value_parser = whole::<usize>(0, MAX_CORE, "a CPU number"))]
        pub core: Option<usize>,
        /// SCHED_FIFO priority of the loop thread (1-99: sched_get_priority_min/max).
        #[arg(long, value_name = "P", allow_hyphen_values = true, value_parser = whole::<i32>(1, 99, "a SCHED_FIFO priority"))]
        pub priority: Option<i32>,
        /// mlockall(MCL_CURRENT|MCL_FUTURE).
        #[arg(long)]
        pub lock_memory: bool,
        /// Spin margin before each deadline (µs, 0-1000).
        #[arg(long, default_value_t = 80, allow_hyphen_values = true, value_parser = whole::<u64>(0, MAX_SPIN_US, "a spin margin in µs"))]
        pub spin_us: u64,
        /// Overrun policy: skip-missed | catch-up.
        #[arg(long, default_value = "skip-missed")]
        pub overrun: String,
        /// Directory for histograms (HdrHistogram log), CSV and the JSON summary.
        #[arg(long)]
        pub out: Option<std::path::PathBuf>,
    }

    impl CommonArgs {
        pub fn rt_config(&self) -> RtConfig {
            RtConfig {
                core: self.core,
                priority: self.priority,
                lock_memory: self.lock_memory,
                prefault_stack: 256 * 1024,
            }
        }
        pub fn epoch(&self, start_ns: u64) -> u64 {
            self.epoch_ns.unwrap_or(start_ns + 200 * MS)
        }
        /// The checks that need the machine or the clock: `--core` is an
        /// online CPU, `--priority` a SCHED_FIFO priority of this kernel,
        /// `--epoch-ns` at most 60 s ahead of `start_ns`. (The ranges that
        /// need neither are checked by the parser.)
        pub fn check(&self, start_ns: u64) -> Result<(), String> {
            if let Some(core) = self.core {
                check_core(core).map_err(|e| format!("--core: {e}"))?;
            }
            if let Some(p) = self.priority {
                check_priority(p).map_err(|e| format!("--priority: {e}"))?;
            }
            if let Some(e) = self.epoch_ns {
                if e > start_ns.saturating_add(MAX_EPOCH_AHEAD_NS) {
                    return Err(format!(
                        "--epoch-ns: expected a CLOCK_MONOTONIC time at most {} s ahead (now {start_ns}), got {e}",
                        MAX_EPOCH_AHEAD_NS / (1_000 * MS)
                    ));
                }
            }
            Ok(())
        }
        pub fn policy(&self) -> Result<OverrunPolicy, String> {
            OverrunPolicy::from_name(&self.overrun)
                .ok_or_else(|| format!("--overrun: expected skip-missed or catch-up, got {:?}", self.overrun))
        }
        /// The run length: `--duration`, else the experiment's, else `fallback`.
        pub fn run_duration(&self, experiment: Option<f64>, fallback: f64) -> f64 {
            self.duration.or(experiment).unwrap_or(fallback)
        }
    }

    /// Prints the one-line JSON summary on stdout and, with `--out`, writes it
    /// to `<out>/<service>.json`.
    pub fn emit_summary(service: &str, out: Option<&Path>, summary: &Value) {
        let line = summary.to_string();
        println!("{line}");
        if let Some(dir) = out {
            let _ = std::fs::create_dir_all(dir);
            let _ = std::fs::write(dir.join(format!("{service}.json")), format!("{line}\n"));
        }
    }

    /// Reports a fatal setup error on stderr and exits non-zero.
    pub fn fail(service: &str, msg: impl std::fmt::Display) -> ! {
        eprintln!("horizon-{service}: {msg}");
        std::process::exit(2)
    }

    /// The first line of every service `main`: takes the start stamp (for the
    /// default epoch) and installs the SIGINT/SIGTERM handler, before the
    /// arguments are parsed.
    pub fn begin() -> u64 {
        let start_ns = monotonic_ns();
        shutdown::install();
        start_ns
    }

    /// What every service sets up from its [`CommonArgs`] before it touches
    /// shared memory: the run's service names, the overrun policy and the
    /// loaded experiment. Every failure exits through [`fail`] with a message
    /// naming the option or the file (and, for an experiment file, the key).
    pub struct Setup<E> {
        pub service: &'static str,
        pub start_ns: u64,
        pub names: msg::ServiceNames,
        pub policy: OverrunPolicy,
        pub experiment: E,
    }

    /// [`Setup`] for `service` (e.g. `"plant"`): checks `--core`,
    /// `--priority` and `--epoch-ns` ([`CommonArgs::check`]), `--run-id` and
    /// `--overrun` and loads `--experiment` with `load` (the services pass
    /// `horizon_world::experiment::load`, which knows the built-ins).
    pub fn setup<E, X: std::fmt::Display>(
        service: &'static str,
        common: &CommonArgs,
        start_ns: u64,
        load: impl FnOnce(&str) -> Result<E, X>,
    ) -> Setup<E> {
        common.check(start_ns).unwrap_or_else(|e| fail(service, e));
        let policy = common.policy().unwrap_or_else(|e| fail(service, e));
        let names = msg::ServiceNames::new(&common.run_id).unwrap_or_else(|e| fail(service, e));
        let experiment = load(&common.experiment).unwrap_or_else(|e| fail(service, e));
        Setup { service, start_ns, names, policy, experiment }
    }

    impl<E> Setup<E> {
        /// Exits with a setup error of this service.
        pub fn fail(&self, m: impl std::fmt::Display) -> ! {
            fail(self.service, m)
        }
        /// Creates this process's iceoryx2 node (the first touch of shared memory).
        pub fn connect(&self) -> Ports {
            Ports::new(self.service, &self.names)
        }
    }

    /// A service's iceoryx2 node, and opening its ports on the run's services
    /// with [`msg::Qos::LATEST_VALUE`] (exits through [`fail`] on any error).
    /// Keep the returned service factories alive as long as their ports; drop
    /// ports, then factories, then this.
    pub struct Ports {
        pub service: &'static str,
        pub names: msg::ServiceNames,
        pub node: msg::iceoryx2::node::Node<msg::Ipc>,
    }

    /// The factory of an opened publish-subscribe service of message `M`.
    pub type Factory<M> = msg::iceoryx2::service::port_factory::publish_subscribe::PortFactory<msg::Ipc, M, ()>;

    impl Ports {
        /// The node `<service>@<run id>` (see [`msg::node`]).
        pub fn new(service: &'static str, names: &msg::ServiceNames) -> Ports {
            let node = msg::node(service, names).unwrap_or_else(|e| fail(service, e));
            Ports { service, names: names.clone(), node }
        }
        /// Opens (or creates) the service of `M`.
        pub fn open<M: msg::Message>(&self) -> Factory<M> {
            msg::open_service::<M>(&self.node, &self.names, msg::Qos::LATEST_VALUE)
                .unwrap_or_else(|e| fail(self.service, e))
        }
        /// Opens the service of `M` and a publisher on it.
        pub fn publisher<M: msg::Message>(
            &self,
        ) -> (Factory<M>, msg::iceoryx2::port::publisher::Publisher<msg::Ipc, M, ()>) {
            let svc = self.open::<M>();
            let port = msg::publisher(&svc).unwrap_or_else(|e| fail(self.service, e));
            (svc, port)
        }
        /// Opens the service of `M` and a subscriber on it.
        pub fn subscriber<M: msg::Message>(
            &self,
        ) -> (Factory<M>, msg::iceoryx2::port::subscriber::Subscriber<msg::Ipc, M, ()>) {
            let svc = self.open::<M>();
            let port = msg::subscriber(&svc, msg::Qos::LATEST_VALUE).unwrap_or_else(|e| fail(self.service, e));
            (svc, port)
        }
    }
}
