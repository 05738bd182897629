//! The soak's windows: every status message of every service (a
//! persistent subscriber per status topic, drained every pass of the
//! soak's loop, so no ~1 s status window is missed), folded into one
//! record per soak window (default 10 s) with each process's memory and
//! CPU time from /proc at the window's end; and the records as CSV.
//!
//! While the soak runs, a window's percentiles come from the services' ~1 s
//! windows (after it, [`super::exact`] replaces them with the exact ones
//! from the interval logs): its
//! count is their sum, its max their max (exact), and its p50/p99/p99.9
//! the largest of theirs: an upper bound of the window's own (a quantile
//! of a union never exceeds the largest quantile of its parts), so a
//! degradation can only be overstated, never hidden. Counters are window
//! deltas (a new pid, a restart, starts again from zero).

use std::collections::BTreeMap;

use horizon_messages::service_status::name_str;
use horizon_messages::{self as msg, ServiceNames, ServiceStatus};
use horizon_service::telemetry::{proc_stats, ProcStats};

use super::goals::Counts;
use crate::graph::SERVICES;

type Sub = msg::iceoryx2::port::subscriber::Subscriber<msg::Ipc, ServiceStatus, ()>;
type Svc = msg::iceoryx2::service::port_factory::publish_subscribe::PortFactory<msg::Ipc, ServiceStatus, ()>;

/// The soak's own subscribers to the set's status topics.
pub struct StatusTap {
    names: ServiceNames,
    // Ports before their services, before the node: dropped in this order.
    ports: Vec<Option<(Sub, Svc)>>,
    node: msg::iceoryx2::node::Node<msg::Ipc>,
}

impl StatusTap {
    /// A node `soak@SET`; the topics are opened as they appear.
    pub fn new(names: &ServiceNames) -> Result<StatusTap, String> {
        let node = msg::node("soak", names).map_err(|e| e.to_string())?;
        Ok(StatusTap { names: names.clone(), ports: SERVICES.iter().map(|_| None).collect(), node })
    }

    /// Every status message that arrived since the last call, per service (in [`SERVICES`] order).
    pub fn drain(&mut self, into: &mut Accumulator) {
        for (i, port) in self.ports.iter_mut().enumerate() {
            if port.is_none() {
                *port = msg::open_existing::<ServiceStatus>(&self.node, &self.names.status(SERVICES[i]))
                    .ok()
                    .and_then(|svc| msg::subscriber(&svc, msg::Qos::LATEST_VALUE).ok().map(|sub| (sub, svc)));
            }
            if let Some((sub, _)) = port {
                while let Ok(Some(s)) = sub.receive() {
                    into.add(i, &s);
                }
            }
        }
    }
}

/// One latency series of one window.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SeriesWindow {
    /// Values recorded.
    pub count: u64,
    /// Upper bounds of the percentiles (µs; see the module's note), and the max.
    pub p50_us: f64,
    /// p99 (µs).
    pub p99_us: f64,
    /// p99.9 (µs).
    pub p999_us: f64,
    /// Largest (µs).
    pub max_us: f64,
    /// The percentiles are exact (merged from the interval logs,
    /// [`super::exact`]), not the upper bounds of the status messages.
    pub exact: bool,
}

/// One service in one window.
#[derive(Clone, Debug, Default)]
pub struct ServiceWindow {
    /// Its pid at the window's end (0: it published nothing yet).
    pub pid: u32,
    /// /proc at the window's end.
    pub process: Option<ProcStats>,
    /// Counter deltas over the window: ticks, deadline misses, published,
    /// received, rejected, lost, collisions.
    pub deltas: [u64; 7],
    /// Its series.
    pub series: BTreeMap<String, SeriesWindow>,
}

/// The counter names, in [`ServiceWindow::deltas`] order.
pub const COUNTERS: [&str; 7] = ["ticks", "deadline_misses", "published", "received", "rejected", "lost", "collisions"];

fn counters(s: &ServiceStatus) -> [u64; 7] {
    let c = &s.counters;
    [c.ticks, c.deadline_misses, c.published, c.received, c.rejected, c.lost, c.collisions]
}

/// One soak window.
#[derive(Clone, Debug, Default)]
pub struct Window {
    /// Its index, from 0.
    pub index: usize,
    /// Run time of its start and end (s).
    pub t0: f64,
    /// End (s).
    pub t1: f64,
    /// Per service, in [`SERVICES`] order.
    pub services: Vec<ServiceWindow>,
    /// Goal counts at its end (cumulative).
    pub goals: Counts,
    /// Time to goal (s) of the goals reached that were sent in the window: median and max.
    pub goal_time: Option<(f64, f64)>,
    /// Faults injected so far.
    pub faults: u64,
    /// Restarts so far (all services).
    pub restarts: u64,
}

impl Window {
    /// The service's record.
    pub fn service(&self, name: &str) -> &ServiceWindow {
        &self.services[SERVICES.iter().position(|s| *s == name).expect("a service of the set")]
    }
    /// A counter's delta of `service` in this window.
    pub fn delta(&self, service: &str, counter: &str) -> u64 {
        self.service(service).deltas[COUNTERS.iter().position(|c| *c == counter).expect("a counter")]
    }
}

/// Folds status messages into the current window.
#[derive(Default)]
pub struct Accumulator {
    /// Per service: the newest message of the window.
    newest: Vec<Option<ServiceStatus>>,
    /// The counters at the previous window's end, per service (with the pid).
    before: Vec<Option<(u32, [u64; 7])>>,
    /// The window's series, per service.
    series: Vec<BTreeMap<String, SeriesWindow>>,
}

impl Accumulator {
    /// An empty one for the set's services.
    pub fn new() -> Accumulator {
        let n = SERVICES.len();
        Accumulator { newest: vec![None; n], before: vec![None; n], series: vec![BTreeMap::new(); n] }
    }

    fn add(&mut self, i: usize, s: &ServiceStatus) {
        self.newest[i] = Some(*s);
        let us = |ns: u64| ns as f64 / 1e3;
        for x in s.series() {
            let w = &x.window;
            if w.count == 0 {
                continue;
            }
            let e = self.series[i].entry(name_str(&x.name)).or_default();
            e.count += w.count;
            e.p50_us = e.p50_us.max(us(w.p50_ns));
            e.p99_us = e.p99_us.max(us(w.p99_ns));
            e.p999_us = e.p999_us.max(us(w.p999_ns));
            e.max_us = e.max_us.max(us(w.max_ns));
        }
    }

    /// Closes the window `[t0, t1)`: the services' records, and starts the next.
    pub fn close(&mut self, index: usize, t0: f64, t1: f64) -> Window {
        let mut services = Vec::with_capacity(SERVICES.len());
        for i in 0..SERVICES.len() {
            let mut w = ServiceWindow { series: std::mem::take(&mut self.series[i]), ..Default::default() };
            if let Some(s) = &self.newest[i] {
                let now = counters(s);
                let base = match self.before[i] {
                    Some((pid, c)) if pid == s.pid => c,
                    _ => [0; 7],
                };
                for (d, (a, b)) in w.deltas.iter_mut().zip(now.iter().zip(base)) {
                    *d = a.saturating_sub(b);
                }
                w.pid = s.pid;
                w.process = proc_stats(s.pid);
                self.before[i] = Some((s.pid, now));
            }
            services.push(w);
        }
        Window { index, t0, t1, services, ..Default::default() }
    }
}

/// The series every window's CSV row has, per service: the ones seen in
/// any window (fixed for the file: a series missing in a window is empty).
pub fn series_columns(windows: &[Window]) -> Vec<(usize, String)> {
    let mut cols: Vec<(usize, String)> = Vec::new();
    for w in windows {
        for (i, s) in w.services.iter().enumerate() {
            for name in s.series.keys() {
                if !cols.iter().any(|(j, n)| *j == i && n == name) {
                    cols.push((i, name.clone()));
                }
            }
        }
    }
    cols.sort();
    cols
}

/// The CSV: a header and a row per window.
pub fn csv(windows: &[Window]) -> String {
    let cols = series_columns(windows);
    let mut head = vec!["window".to_string(), "t_start_s".into(), "t_end_s".into()];
    for s in SERVICES {
        head.extend(["pid", "rss_kib", "hwm_kib", "cpu_s"].iter().map(|c| format!("{s}_{c}")));
        head.extend(COUNTERS.iter().map(|c| format!("{s}_{c}")));
    }
    for (i, name) in &cols {
        head.extend(
            ["count", "p50_us", "p99_us", "p999_us", "max_us"].iter().map(|c| format!("{}_{name}_{c}", SERVICES[*i])),
        );
    }
    head.extend(
        [
            "goals_sent",
            "goals_reached",
            "goals_refused",
            "goals_failed",
            "goals_pending",
            "goal_time_p50_s",
            "goal_time_max_s",
            "faults",
            "restarts",
        ]
        .iter()
        .map(|c| c.to_string()),
    );
    let mut out = head.join(",") + "\n";
    for w in windows {
        let mut row = vec![w.index.to_string(), format!("{:.3}", w.t0), format!("{:.3}", w.t1)];
        for s in &w.services {
            row.push(s.pid.to_string());
            match s.process {
                Some(p) => row.extend([p.rss_kib.to_string(), p.hwm_kib.to_string(), format!("{:.2}", p.cpu_s)]),
                None => row.extend(["".into(), "".into(), "".into()]),
            }
            row.extend(s.deltas.iter().map(u64::to_string));
        }
        for (i, name) in &cols {
            match w.services[*i].series.get(name) {
                Some(x) => row.extend([
                    x.count.to_string(),
                    format!("{:.1}", x.p50_us),
                    format!("{:.1}", x.p99_us),
                    format!("{:.1}", x.p999_us),
                    format!("{:.1}", x.max_us),
                ]),
                None => row.extend(std::iter::repeat_n(String::new(), 5)),
            }
        }
        let g = &w.goals;
        row.extend([g.sent, g.reached, g.refused, g.failed, g.pending].iter().map(u64::to_string));
        match w.goal_time {
            Some((m, x)) => row.extend([format!("{m:.3}"), format!("{x:.3}")]),
            None => row.extend(["".into(), "".into()]),
        }
        row.extend([w.faults.to_string(), w.restarts.to_string()]);
        out += &(row.join(",") + "\n");
    }
    out
}
