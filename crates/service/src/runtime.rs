//! The runtime that drives a service's task (copper-rs style): a `main`
//! builds its [`Task`] (its state and its ports) and hands it over with a
//! [`Pacing`]; the runtime runs the loop to the end of the run or the
//! first SIGINT/SIGTERM, then writes what every service writes, the same
//! way: the task's files and histograms under `--out`, its ports closed
//! before the summary line, so that a collector waiting for the line finds
//! the run's services already gone.
//!
//! Under systemd (`NOTIFY_SOCKET` set) the runtime also tells the service
//! manager that the loop runs (`READY=1` after its first tick) and kicks
//! its watchdog while the loop advances (horizon_rt's [`Notifier`], a
//! thread that is not real-time; the loop only bumps a [`Heartbeat`]).

use std::path::{Path, PathBuf};

use horizon_rt::{monotonic_ns, shutdown, DeadlineLoop, Heartbeat, Latency, LoopStats, Notifier, RtReport, Tick};
use serde::{Deserialize, Serialize};

use crate::output;
use crate::ports::Ports;
use crate::telemetry::{Identity, Link, StatusWindow};

/// How a run ended: the `exit` key of every summary.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Exit {
    /// The run's duration elapsed.
    Duration,
    /// SIGINT or SIGTERM arrived.
    Signal,
}

impl Exit {
    /// `duration` or `signal`.
    pub fn name(&self) -> &'static str {
        match self {
            Exit::Duration => "duration",
            Exit::Signal => "signal",
        }
    }
}

/// How the runtime calls a task.
// One value per process, built once and matched once: the size of the
// loop's inline histograms is no cost here, and a box would only add an
// indirection to the loop.
#[allow(clippy::large_enum_variant)]
pub enum Pacing {
    /// Once per deadline of this loop (absolute deadlines, sleep then spin).
    Deadlines(DeadlineLoop),
    /// Back to back, as fast as the task returns (a best-effort task that
    /// paces itself, like the planner).
    Free,
}

/// Where the run stands when the runtime calls [`Task::tick`].
#[derive(Clone, Copy, Debug)]
pub struct Step {
    /// The tick: its deadline and when it woke (for [`Pacing::Free`]
    /// both are the time of the call and the index counts the calls).
    pub tick: Tick,
    /// Ticks the loop skipped just before this one (its overrun policy).
    pub skipped: u64,
    /// Ticks finished before this one.
    pub ticks_done: u64,
}

/// What the runtime knows at the end of a run, for the task's summary.
pub struct End<'a> {
    /// How the run ended.
    pub exit: Exit,
    /// Seconds from the epoch to the end of the loop.
    pub run_s: f64,
    /// What the OS granted the service's thread.
    pub rt: &'a RtReport,
    /// The deadline loop's counters ([`Pacing::Deadlines`] only).
    pub stats: Option<&'a LoopStats>,
    /// The run id.
    pub run_id: &'a str,
}

/// A service's work, driven by the [`Runtime`].
pub trait Task {
    /// The summary the service prints at the end (one JSON line).
    type Summary: Serialize;
    /// One tick of work.
    fn tick(&mut self, step: &Step);
    /// Called once after the last tick, before the summary (stop helper
    /// threads, read final counters).
    fn stop(&mut self) {}
    /// The summary of the run.
    fn summary(&self, end: &End<'_>) -> Self::Summary;
    /// The histograms of the interval log `<out>/<service>.hlog`, in order
    /// (the loop's own are in `stats`).
    fn histograms<'a>(&'a self, stats: Option<&'a LoopStats>) -> Vec<&'a Latency>;
    /// Files beyond the summary and the histograms (e.g. the plant's
    /// trajectory), written under `--out` before them.
    fn write_files(&self, _dir: &Path) {}
    /// The live status ([`crate::telemetry`]): register each latency
    /// series with [`StatusWindow::series`] (the same ones, in the same
    /// order, every call) and set the counters. Called once before the
    /// first tick, then about once a second between ticks, on the loop
    /// thread: it must not allocate, lock or do I/O.
    fn status(&mut self, _w: &mut StatusWindow<'_>) {}
}

/// The run as the runtime sees it: its name, its clock and its outputs.
pub struct Runtime {
    /// The service's short name (`plant`, …): the summary's and the log's file name.
    pub service: &'static str,
    /// The run id (`--run-id`).
    pub run_id: String,
    /// `--out`.
    pub out: Option<PathBuf>,
    /// CLOCK_MONOTONIC ns of run time 0.
    pub epoch_ns: u64,
    /// CLOCK_MONOTONIC ns of the end of the run: no tick is released after
    /// it (`u64::MAX`: until SIGINT/SIGTERM).
    pub end_ns: u64,
    /// CLOCK_MONOTONIC ns when the process started.
    pub start_ns: u64,
    /// Publish the live status (`horizon/<run>/status/<service>`).
    pub telemetry: bool,
    /// `--status-log`: the directory of the live status's interval log.
    pub status_log: Option<PathBuf>,
}

impl Runtime {
    /// Runs `task` on `pacing` to the end of the run or a signal, then
    /// writes its files, its histograms and its summary; `ports` (the node)
    /// and the task (its ports) are dropped before the summary line.
    pub fn run<T: Task>(&self, ports: Ports, mut task: T, mut pacing: Pacing, rt: RtReport) {
        // Spawned before the loop (nothing of it runs in the tick); does
        // nothing without NOTIFY_SOCKET.
        let notifier = Notifier::from_env(Heartbeat::new());
        let hb = notifier.heartbeat().clone();
        let mut link = if self.telemetry { self.telemetry(&mut task, &mut pacing) } else { Link::off() };
        let exit = match &mut pacing {
            Pacing::Deadlines(lp) => drive_deadlines(lp, self.end_ns, &mut task, &mut link, &hb),
            Pacing::Free => drive_free(self.end_ns, &mut task, &mut link, &hb),
        };
        link.stop();
        notifier.stop();
        task.stop();
        let run_s = monotonic_ns().saturating_sub(self.epoch_ns) as f64 * 1e-9;
        let stats = match &pacing {
            Pacing::Deadlines(lp) => Some(&lp.stats),
            Pacing::Free => None,
        };
        let end = End { exit, run_s, rt: &rt, stats, run_id: &self.run_id };
        let summary = serde_json::to_value(task.summary(&end)).unwrap_or_default();
        if let Some(dir) = &self.out {
            let _ = std::fs::create_dir_all(dir);
            task.write_files(dir);
            output::write_histograms(dir, self.service, run_s, &task.histograms(stats));
        }
        drop(task);
        drop(ports);
        output::emit_summary(self.service, self.out.as_deref(), &summary);
    }
}

impl Runtime {
    /// Setup of the live status: the loop's lateness (a deadline loop's)
    /// and the task's series registered, the telemetry thread started.
    fn telemetry<T: Task>(&self, task: &mut T, pacing: &mut Pacing) -> Link {
        let loop_core = match horizon_rt::current_affinity().as_slice() {
            [core] => Some(*core),
            _ => None,
        };
        let Ok(names) = horizon_messages::ServiceNames::new(&self.run_id) else { return Link::off() };
        let id = Identity {
            service: self.service,
            names,
            start_ns: self.start_ns,
            epoch_ns: self.epoch_ns,
            loop_core,
            status_log: self.status_log.clone(),
        };
        Link::register(id, monotonic_ns(), |w| {
            if let Pacing::Deadlines(lp) = pacing {
                w.series(&mut lp.stats.lateness);
            }
            task.status(w);
        })
    }
}

/// The deadline loop: wait, stop on a signal or past the end, tick, finish,
/// once a window hand the live status over, and beat the heartbeat the
/// systemd watchdog's notifier watches.
fn drive_deadlines<T: Task>(lp: &mut DeadlineLoop, end_ns: u64, task: &mut T, link: &mut Link, hb: &Heartbeat) -> Exit {
    let mut skipped = 0;
    loop {
        let tick = lp.wait();
        if shutdown::requested() {
            return Exit::Signal;
        }
        if tick.deadline_ns > end_ns {
            return Exit::Duration;
        }
        task.tick(&Step { tick, skipped, ticks_done: lp.stats.ticks });
        skipped = lp.finish(&tick);
        if link.due(tick.deadline_ns) {
            let (ticks, misses) = (lp.stats.ticks, lp.stats.overruns);
            link.hand_over(tick.deadline_ns, ticks, misses, |w| {
                w.series(&mut lp.stats.lateness);
                task.status(w);
            });
        }
        hb.beat();
    }
}

/// The free loop: stop on a signal or past the end, else tick; once a
/// window hand the live status over.
fn drive_free<T: Task>(end_ns: u64, task: &mut T, link: &mut Link, hb: &Heartbeat) -> Exit {
    let mut index = 0;
    loop {
        if shutdown::requested() {
            return Exit::Signal;
        }
        let now = monotonic_ns();
        if now > end_ns {
            return Exit::Duration;
        }
        if link.due(now) {
            link.hand_over(now, index, 0, |w| task.status(w));
        }
        task.tick(&Step { tick: Tick { index, deadline_ns: now, woke_ns: now }, skipped: 0, ticks_done: index });
        index += 1;
        hb.beat();
    }
}
