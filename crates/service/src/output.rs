//! A service's outputs at the end of a run: the one-line JSON summary on
//! stdout (and `<out>/<service>.json`) and the HdrHistogram interval log.

use std::path::Path;

use horizon_rt::Latency;
use serde::Serialize;
use serde_json::Value;

/// The summary as the one JSON line a service prints (keys sorted, as
/// `serde_json::Value` orders them).
pub fn summary_line(summary: &impl Serialize) -> String {
    serde_json::to_value(summary).unwrap_or(Value::Null).to_string()
}

/// Prints the one-line JSON summary on stdout and, with `--out`, writes it
/// to `<out>/<service>.json`.
pub fn emit_summary(service: &str, out: Option<&Path>, summary: &impl Serialize) {
    let line = summary_line(summary);
    println!("{line}");
    if let Some(dir) = out {
        let _ = std::fs::create_dir_all(dir);
        let _ = std::fs::write(dir.join(format!("{service}.json")), format!("{line}\n"));
    }
}

/// Writes `<dir>/<service>.hlog` (best effort: a run's figures are in its
/// summary too).
pub fn write_histograms(dir: &Path, service: &str, run_s: f64, hists: &[&Latency]) {
    let _ = std::fs::create_dir_all(dir);
    let _ = horizon_rt::write_hlog(&dir.join(format!("{service}.hlog")), run_s, hists);
}
