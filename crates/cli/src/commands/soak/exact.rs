//! Exact per-window percentiles from the services' interval logs.
//!
//! During a soak every service appends each ~1 s live-status window's
//! histograms to `status-log/SERVICE.PID.hlog` (`--status-log`). After the
//! soak these are merged, window by window of the soak, into the exact
//! percentiles of each series over that window; they replace the upper
//! bounds taken from the status messages ([`super::windows`]). A status
//! window belongs to the soak window its start falls in. The logs are read
//! one interval at a time, and only the current window's histograms are
//! held, so memory stays small however long the soak ran.

use std::collections::BTreeMap;
use std::path::Path;

use horizon_rt::hdrhistogram::Histogram;

use super::windows::{SeriesWindow, Window};
use crate::graph::SERVICES;

/// The soak window whose span holds run time `t` (s).
fn window_of(windows: &[Window], t: f64) -> Option<usize> {
    let i = windows.partition_point(|w| w.t1 <= t);
    (i < windows.len() && windows[i].t0 <= t).then_some(i)
}

fn finish(windows: &mut [Window], service: usize, wi: usize, acc: &mut BTreeMap<String, Histogram<u64>>) {
    let us = |ns: u64| ns as f64 / 1e3;
    for (tag, h) in std::mem::take(acc) {
        if h.is_empty() {
            continue;
        }
        let s = windows[wi].services[service].series.entry(tag).or_default();
        *s = SeriesWindow {
            count: h.len(),
            p50_us: us(h.value_at_quantile(0.50)),
            p99_us: us(h.value_at_quantile(0.99)),
            p999_us: us(h.value_at_quantile(0.999)),
            max_us: us(h.max()),
            exact: true,
        };
    }
}

/// Replaces the windows' percentiles with the exact ones from the logs in
/// `dir`; returns how many (window, service, series) figures became exact.
/// A log that cannot be read is an error naming it (the upper bounds stay).
pub fn apply(dir: &Path, windows: &mut [Window]) -> Result<usize, String> {
    let mut files: Vec<(usize, std::path::PathBuf)> = Vec::new();
    let entries = std::fs::read_dir(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    for e in entries.flatten() {
        let path = e.path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        let Some(service) = name.strip_suffix(".hlog").and_then(|n| n.split('.').next()) else { continue };
        if let Some(i) = SERVICES.iter().position(|s| *s == service) {
            files.push((i, path));
        }
    }
    let mut made = 0;
    for (service, _) in SERVICES.iter().enumerate() {
        // A service's logs (one per process: restarts) follow each other in
        // time; taken in order of their first interval they form one stream.
        let mut own: Vec<(f64, &std::path::PathBuf)> = Vec::new();
        for (_, p) in files.iter().filter(|(i, _)| *i == service) {
            let mut first = f64::INFINITY;
            let mut seen = false;
            horizon_rt::for_each_interval(p, |iv| {
                if !seen {
                    first = iv.start_s;
                    seen = true;
                }
            })?;
            own.push((first, p));
        }
        own.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut acc: BTreeMap<String, Histogram<u64>> = BTreeMap::new();
        let mut current: Option<usize> = None;
        for (_, path) in own {
            let mut failed = None;
            horizon_rt::for_each_interval(path, |iv| {
                let Some(wi) = window_of(windows, iv.start_s) else { return };
                if current.is_some_and(|c| c != wi) {
                    made += acc.len();
                    finish(windows, service, current.unwrap_or(wi), &mut acc);
                }
                current = Some(wi);
                match acc.get_mut(&iv.tag) {
                    Some(h) => {
                        if let Err(e) = h.add(&iv.hist) {
                            failed = Some(format!("{}: merging {:?}: {e:?}", path.display(), iv.tag));
                        }
                    }
                    None => {
                        acc.insert(iv.tag, iv.hist);
                    }
                }
            })?;
            if let Some(e) = failed {
                return Err(e);
            }
        }
        if let Some(wi) = current {
            made += acc.len();
            finish(windows, service, wi, &mut acc);
        }
    }
    Ok(made)
}
