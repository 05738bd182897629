//! Plots of a `horizon run`: the executed motion and the latency distributions.

use std::path::Path;

use horizon_arm::Joints;
use horizon_plot::{joint_plot, latency_plot, torque_plot, workspace_plot, LatencySeries, Motion};
use horizon_scenario::Scenario;
use serde_json::Value;

/// One row of the executed trajectory: (t, q, qd, tau).
pub(super) type Row = (f64, Vec<f64>, Vec<f64>, Vec<f64>);

fn joints(v: &[f64]) -> Joints {
    let mut j = Joints::zeros();
    for (i, x) in v.iter().enumerate().take(horizon_arm::MAX_LINKS) {
        j[i] = *x;
    }
    j
}

pub fn write(out: &Path, s: &Scenario, traj: &[Row], report: &Value) -> Result<(), String> {
    if traj.len() >= 2 {
        // Thin to at most ~2000 samples: plots, not data (the CSV has it all).
        let step = (traj.len() / 2000).max(1);
        let rows: Vec<&Row> = traj.iter().step_by(step).collect();
        let t: Vec<f64> = rows.iter().map(|r| r.0).collect();
        let q: Vec<Joints> = rows.iter().map(|r| joints(&r.1)).collect();
        let qd: Vec<Joints> = rows.iter().map(|r| joints(&r.2)).collect();
        let tau: Vec<Joints> = rows.iter().map(|r| joints(&r.3)).collect();
        let m = Motion { t: &t, q: &q, qd: &qd, tau: &tau };
        let instants: Vec<usize> = (0..7).map(|k| k * (t.len() - 1) / 6).collect();
        let obstacles = |t: f64| s.obstacles_at(t);
        joint_plot(&out.join("joints.svg"), "executed joint motion", &s.arm, &m).map_err(|e| e.to_string())?;
        torque_plot(&out.join("torques.svg"), "applied torques", &s.arm, &m).map_err(|e| e.to_string())?;
        // The closest approach of the thinned motion (the plant's own
        // figure, min_clearance, is over every substep).
        let closest = (0..t.len())
            .map(|i| (i, s.arm.clearance(&q[i], &s.obstacles_at(t[i])).value))
            .filter(|(_, c)| c.is_finite())
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i);
        workspace_plot(&out.join("workspace.svg"), &s.name, &s.arm, &m, &obstacles, None, &instants, closest)
            .map_err(|e| e.to_string())?;
    }
    let series = latency_series(out, report);
    if !series.is_empty() {
        latency_plot(&out.join("latency.svg"), "latency distributions (µs)", &series).map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// A histogram of a service's log, with its tag.
type Tagged = (String, horizon_rt::hdrhistogram::Histogram<u64>);

/// Each hop's, the controller's lateness's and the floors' whole
/// distribution, from the HdrHistogram logs the services wrote under
/// `out/SERVICE/SERVICE.hlog`; where a log is missing or unreadable, the
/// report's three percentiles of it (said on stderr).
fn latency_series(out: &Path, report: &Value) -> Vec<LatencySeries> {
    let logs: Vec<(&str, Vec<Tagged>)> = ["controller", "plant", "planner"]
        .into_iter()
        .map(|svc| {
            let path = out.join(svc).join(format!("{svc}.hlog"));
            let hists = horizon_rt::read_hlog(&path).unwrap_or_else(|e| {
                eprintln!("horizon run: latency plot: {e} (its three percentiles instead)");
                Vec::new()
            });
            (svc, hists)
        })
        .collect();
    let curve = |svc: &str, tag: &str| {
        logs.iter()
            .filter(|(s, _)| *s == svc)
            .flat_map(|(_, h)| h.iter())
            .find(|(t, _)| t == tag)
            .map(|(_, h)| horizon_rt::percentile_curve(h, 8))
    };
    [
        ("state→controller", "controller", "hop_state", &report["latency_us"]["state_to_controller"]),
        ("torque→plant", "plant", "hop_torque", &report["latency_us"]["torque_to_plant"]),
        ("horizon→controller", "controller", "hop_horizon", &report["latency_us"]["horizon_to_controller"]),
        ("state→planner", "planner", "hop_state", &report["latency_us"]["state_to_planner"]),
        ("controller lateness", "controller", "lateness", &report["controller"]["lateness_us"]),
        (
            "floor before the run (sleep + spin)",
            "controller",
            "floor_lateness",
            &report["controller"]["floor_lateness_us"],
        ),
        (
            "floor beside the loop (sleep + spin)",
            "controller",
            "floor_concurrent_lateness",
            &report["controller"]["floor_concurrent_lateness_us"],
        ),
        (
            "bare clock_nanosleep beside the loop",
            "controller",
            "floor_concurrent_sleep_lateness",
            &report["controller"]["floor_concurrent_sleep_lateness_us"],
        ),
    ]
    .into_iter()
    .filter_map(|(label, svc, tag, v)| {
        let pts = curve(svc, tag).unwrap_or_else(|| {
            [(50.0, "p50"), (99.0, "p99"), (99.9, "p999")]
                .iter()
                .filter_map(|(p, k)| v[*k].as_f64().map(|x| (*p, x)))
                .collect()
        });
        (!pts.is_empty()).then(|| LatencySeries { label: label.to_string(), points: pts })
    })
    .collect()
}
