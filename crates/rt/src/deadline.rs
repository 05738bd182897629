//! The periodic loop on absolute `CLOCK_MONOTONIC` deadlines, its overrun
//! policy and its counters (see the crate docs for why sleep, then spin).

use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::clock::{monotonic_ns, sleep_until, US};
use crate::latency::{Latency, LatencySummary};
use crate::shutdown;

/// What to do when a tick's work ends after the next deadline. A clap
/// value enum, so that a service's `--overrun` lists and checks the
/// spellings (`skip-missed` or `skip`, `catch-up` or `catchup`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum OverrunPolicy {
    /// Re-phase to the next deadline in the future; the missed ticks are
    /// skipped and counted (the loop's `skipped`).
    #[value(name = "skip-missed", alias = "skip")]
    SkipMissed,
    /// Keep the schedule: missed ticks run back to back until caught up.
    #[value(name = "catch-up", alias = "catchup")]
    CatchUp,
}

impl OverrunPolicy {
    /// The canonical spelling (`skip-missed`, `catch-up`), as summaries write it.
    pub fn name(&self) -> &'static str {
        match self {
            OverrunPolicy::SkipMissed => "skip-missed",
            OverrunPolicy::CatchUp => "catch-up",
        }
    }
    /// The policy a spelling names (the aliases `skip` and `catchup` included).
    pub fn from_name(s: &str) -> Option<OverrunPolicy> {
        match s {
            "skip-missed" | "skip" => Some(OverrunPolicy::SkipMissed),
            "catch-up" | "catchup" => Some(OverrunPolicy::CatchUp),
            _ => None,
        }
    }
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
    /// The counters and percentiles, as a service's summary writes them.
    pub fn summary(&self) -> LoopSummary {
        LoopSummary {
            ticks: self.ticks,
            overruns: self.overruns,
            deadline_misses: self.overruns,
            skipped: self.skipped,
            lateness_us: self.lateness.summary(),
            sleep_lateness_us: self.sleep_lateness.summary(),
            compute_us: self.compute.summary(),
        }
    }
    /// [`LoopStats::summary`] as JSON.
    pub fn to_json(&self) -> Value {
        serde_json::to_value(self.summary()).expect("a summary of numbers serialises")
    }
}

/// The summary of a [`DeadlineLoop`]'s run (the `loop` and `floor` objects
/// of the services' summaries).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LoopSummary {
    /// Ticks run.
    pub ticks: u64,
    /// Ticks whose work ended after the following deadline.
    pub overruns: u64,
    /// The same count under the name the reports use.
    pub deadline_misses: u64,
    /// Ticks skipped by [`OverrunPolicy::SkipMissed`].
    pub skipped: u64,
    /// Wake-up lateness after the sleep and the spin (µs).
    pub lateness_us: LatencySummary,
    /// Lateness of the bare `clock_nanosleep` (µs).
    pub sleep_lateness_us: LatencySummary,
    /// Compute time of the ticks (µs).
    pub compute_us: LatencySummary,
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
    /// What the loop has counted and recorded so far.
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
    /// The period (ns).
    pub fn period_ns(&self) -> u64 {
        self.period_ns
    }
    /// What the loop does on an overrun.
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
