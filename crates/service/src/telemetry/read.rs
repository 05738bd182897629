//! Reading a running set's live status: the newest [`ServiceStatus`] of
//! each service, with what the kernel says about its process. A library
//! function (not only `horizon status`) so that a soak can poll the same
//! figures every window.

use std::time::{Duration, Instant};

use horizon_messages::{self as msg, ServiceNames, ServiceStatus, StatusPercentiles};
use serde_json::{json, Value};

use super::procfs::{proc_stats, ProcStats};

/// One service of the set as read.
#[derive(Clone, Debug)]
pub struct StatusEntry {
    /// The service's name (`plant`, …).
    pub service: &'static str,
    /// Its newest status, `None` when none arrived before the timeout (not
    /// running, or its status topic does not exist).
    pub status: Option<ServiceStatus>,
    /// Its process's memory and CPU time when the process exists.
    pub process: Option<ProcStats>,
}

/// A set's status: one entry per service asked for, in that order.
#[derive(Clone, Debug)]
pub struct SetStatus {
    /// The set's name.
    pub set: String,
    /// CLOCK_MONOTONIC ns when it was read.
    pub read_ns: u64,
    /// The services.
    pub services: Vec<StatusEntry>,
}

/// Reads the newest status of each of `services` of set `set`, waiting at
/// most `timeout` for each to publish (one does about once a second; a
/// reader that connects late gets the newest at its next publish, and a
/// service still starting is looked for again until the timeout, so a
/// missing one costs the whole timeout). Never creates a service. Err only
/// for a bad set name or no iceoryx2 node.
pub fn read(set: &str, services: &[&'static str], timeout: Duration) -> Result<SetStatus, String> {
    let names = ServiceNames::new(set).map_err(|e| e.to_string())?;
    let node = msg::node(&format!("status-reader-{}", std::process::id()), &names).map_err(|e| e.to_string())?;
    let open = |s: &str| {
        msg::open_existing::<ServiceStatus>(&node, &names.status(s))
            .and_then(|svc| msg::subscriber(&svc, msg::Qos::LATEST_VALUE).map(|sub| (svc, sub)))
            .ok()
    };
    let mut ports: Vec<_> = services.iter().map(|s| open(s)).collect();
    let mut newest: Vec<Option<ServiceStatus>> = vec![None; services.len()];
    let until = Instant::now() + timeout;
    let mut round = 0u64;
    loop {
        for (i, port) in ports.iter_mut().enumerate() {
            match port {
                Some((_, sub)) => {
                    if let (Some(s), _) = msg::drain_latest(sub) {
                        newest[i] = Some(*s);
                    }
                }
                // A service still starting has no status topic yet: try
                // again now and then until the timeout.
                None if round % 5 == 4 => *port = open(services[i]),
                None => {}
            }
        }
        round += 1;
        if newest.iter().all(Option::is_some) || Instant::now() >= until {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    drop(ports);
    drop(node);
    let entries = services
        .iter()
        .zip(newest)
        .map(|(service, status)| StatusEntry { service, process: status.and_then(|s| proc_stats(s.pid)), status })
        .collect();
    Ok(SetStatus { set: set.to_string(), read_ns: msg::monotonic_ns(), services: entries })
}

fn percentiles_us(p: &StatusPercentiles) -> Value {
    let us = |ns: u64| (ns as f64 / 1e3 * 1000.0).round() / 1000.0;
    if p.count == 0 {
        return json!({ "count": 0, "p50_us": null, "p99_us": null, "p999_us": null, "max_us": null });
    }
    json!({
        "count": p.count,
        "p50_us": us(p.p50_ns),
        "p99_us": us(p.p99_ns),
        "p999_us": us(p.p999_ns),
        "max_us": us(p.max_ns),
    })
}

impl StatusEntry {
    /// As JSON: `null` without a status, else its pid, times, counters,
    /// series (window and run percentiles in µs) and process figures.
    pub fn to_json(&self, read_ns: u64) -> Value {
        let Some(s) = &self.status else { return Value::Null };
        let secs = |a: u64, b: u64| (a.saturating_sub(b) as f64 * 1e-9 * 1000.0).round() / 1000.0;
        let series: serde_json::Map<String, Value> = s
            .series()
            .iter()
            .map(|x| {
                (
                    msg::service_status::name_str(&x.name),
                    json!({ "window": percentiles_us(&x.window), "run": percentiles_us(&x.run) }),
                )
            })
            .collect();
        let c = &s.counters;
        json!({
            "pid": s.pid,
            "incarnation": s.incarnation,
            "epoch_ns": s.epoch_ns,
            "seq": s.header.seq,
            "run_s": secs(s.window_end_ns, s.start_ns),
            "set_run_s": secs(s.window_end_ns, s.epoch_ns),
            "window_s": secs(s.window_end_ns, s.window_start_ns),
            "age_s": secs(read_ns, s.header.publish_ns),
            "counters": {
                "ticks": c.ticks,
                "deadline_misses": c.deadline_misses,
                "published": c.published,
                "received": c.received,
                "rejected": c.rejected,
                "lost": c.lost,
                "collisions": c.collisions,
            },
            "series": series,
            "rss_kib": self.process.map(|p| p.rss_kib),
            "hwm_kib": self.process.map(|p| p.hwm_kib),
            "cpu_s": self.process.map(|p| p.cpu_s),
        })
    }
}

impl SetStatus {
    /// One JSON object: `{"set", "services": {NAME: entry or null}}`.
    pub fn to_json(&self) -> Value {
        let services: serde_json::Map<String, Value> =
            self.services.iter().map(|e| (e.service.to_string(), e.to_json(self.read_ns))).collect();
        json!({ "set": self.set, "services": services })
    }
}
