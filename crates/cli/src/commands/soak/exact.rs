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

/// The start of a log's first interval (s; infinity for an empty log),
/// read from its first `Tag=NAME,START,…` line without decoding anything.
fn first_start(path: &Path) -> Result<f64, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let Some(line) = text.lines().find(|l| l.starts_with("Tag=") || l.starts_with(|c: char| c.is_ascii_digit())) else {
        return Ok(f64::INFINITY);
    };
    let field = if line.starts_with("Tag=") { line.split(',').nth(1) } else { line.split(',').next() };
    field
        .and_then(|f| f.trim().parse().ok())
        .ok_or_else(|| format!("{}: first interval line has no start time: {line:?}", path.display()))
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
            own.push((first_start(p)?, p));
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

#[cfg(test)]
mod tests {
    use super::*;
    use horizon_rt::hdrhistogram::serialization::interval_log::{IntervalLogWriterBuilder, Tag};
    use horizon_rt::hdrhistogram::serialization::V2DeflateSerializer;
    use std::time::Duration;

    fn hist(from_us: u64, to_us: u64) -> Histogram<u64> {
        let mut h = horizon_rt::Latency::histogram();
        for v in from_us..=to_us {
            h.record(v * 1_000).unwrap();
        }
        h
    }

    fn window(index: usize, t0: f64, t1: f64) -> Window {
        Window { index, t0, t1, services: vec![Default::default(); SERVICES.len()], ..Default::default() }
    }

    /// Two status windows in soak window 0 merge into the percentiles of
    /// their union (the upper bound, the larger of their medians, would be
    /// 1500 µs); restarted processes' logs join; what lies outside every
    /// soak window is left out.
    #[test]
    fn windows_get_the_percentiles_of_their_union() {
        let dir = std::env::temp_dir().join(format!("horizon-exact-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let write = |name: &str, intervals: &[(f64, Histogram<u64>)]| {
            let mut file = std::fs::File::create(dir.join(name)).unwrap();
            let mut ser = V2DeflateSerializer::new();
            let mut w = IntervalLogWriterBuilder::new().begin_log_with(&mut file, &mut ser).unwrap();
            for (start, h) in intervals {
                w.write_histogram(h, Duration::from_secs_f64(*start), Duration::from_secs(1), Tag::new("lateness"))
                    .unwrap();
            }
        };
        write("controller.100.hlog", &[(1.0, hist(1, 1000)), (5.0, hist(1001, 2000))]);
        write("controller.200.hlog", &[(12.0, hist(5000, 5000)), (99.0, hist(9000, 9000))]);
        write("notaservice.1.hlog", &[(1.0, hist(1, 1))]);
        let mut ws = vec![window(0, 0.0, 10.0), window(1, 10.0, 20.0)];
        let c = SERVICES.iter().position(|s| *s == "controller").unwrap();
        ws[0].services[c]
            .series
            .insert("lateness".into(), SeriesWindow { count: 2000, p50_us: 1500.0, ..Default::default() });
        let made = apply(&dir, &mut ws).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        assert_eq!(made, 2);
        let a = ws[0].services[c].series["lateness"];
        assert!(a.exact && a.count == 2000, "{a:?}");
        assert!((a.p50_us - 1000.0).abs() < 2.0, "{a:?}");
        assert!((a.p999_us - 1998.0).abs() < 3.0 && (a.max_us - 2000.0).abs() < 3.0, "{a:?}");
        let b = ws[1].services[c].series["lateness"];
        assert!(b.exact && b.count == 1 && (b.p50_us - 5000.0).abs() < 5.0, "{b:?}");
    }
}
