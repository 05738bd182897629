//! The soak's SVG plots over time (horizon-plot's `timeseries_plot`): RSS
//! per process, the controller's lateness and the hops' percentiles (with
//! the floor when one was measured), and the goals.

use std::path::Path;

use horizon_plot::{timeseries_plot, Reference, TimeSeries};

use super::windows::Window;
use crate::graph::SERVICES;

/// Writes `rss.svg`, `latency.svg` and `goals.svg` into `dir`; returns what
/// could not be written (a plot error is reported, never fatal).
pub fn write(dir: &Path, windows: &[Window], floor_p999_us: Option<f64>) -> Vec<String> {
    let mut errors = Vec::new();
    let over = |f: &dyn Fn(&Window) -> Option<f64>| -> Vec<(f64, f64)> {
        windows.iter().filter_map(|w| f(w).map(|v| (w.t1, v))).collect()
    };
    let rss: Vec<TimeSeries> = SERVICES
        .iter()
        .map(|s| TimeSeries {
            label: format!("{s} RSS"),
            points: over(&|w| w.service(s).process.map(|p| p.rss_kib as f64 / 1024.0)),
        })
        .collect();
    if let Err(e) =
        timeseries_plot(&dir.join("rss.svg"), "resident memory per process", ("run time (s)", "MiB"), &rss, &[])
    {
        errors.push(e.to_string());
    }
    let mut lat = Vec::new();
    for (svc, series) in [
        ("controller", "lateness"),
        ("controller", "floor_lateness"),
        ("controller", "hop_state"),
        ("controller", "hop_horizon"),
        ("plant", "hop_torque"),
    ] {
        let p = |f: fn(&super::windows::SeriesWindow) -> f64| {
            over(&|w: &Window| w.service(svc).series.get(series).filter(|x| x.count > 0).map(f))
        };
        lat.push(TimeSeries { label: format!("{svc} {series} p99.9"), points: p(|x| x.p999_us) });
        if series == "lateness" {
            lat.push(TimeSeries { label: format!("{svc} {series} p99"), points: p(|x| x.p99_us) });
            lat.push(TimeSeries { label: format!("{svc} {series} p50"), points: p(|x| x.p50_us) });
        }
    }
    let floor: Vec<Reference> =
        floor_p999_us.map(|v| Reference { label: "floor p99.9 (whole run)".into(), value: v }).into_iter().collect();
    let exact = windows.iter().any(|w| w.service("controller").series.values().any(|s| s.exact));
    let title = if exact {
        "controller lateness, the floor beside it, and hops per window"
    } else {
        "controller lateness and hops per window (upper bounds of the percentiles)"
    };
    if let Err(e) = timeseries_plot(&dir.join("latency.svg"), title, ("run time (s)", "µs"), &lat, &floor) {
        errors.push(e.to_string());
    }
    let g = |f: fn(&Window) -> u64| over(&|w| Some(f(w) as f64));
    let goals = [
        TimeSeries { label: "sent".into(), points: g(|w| w.goals.sent) },
        TimeSeries { label: "reached".into(), points: g(|w| w.goals.reached) },
        TimeSeries { label: "refused".into(), points: g(|w| w.goals.refused) },
        TimeSeries { label: "failed".into(), points: g(|w| w.goals.failed) },
    ];
    if let Err(e) =
        timeseries_plot(&dir.join("goals.svg"), "goals (cumulative)", ("run time (s)", "goals"), &goals, &[])
    {
        errors.push(e.to_string());
    }
    errors
}
