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
        workspace_plot(&out.join("workspace.svg"), &s.name, &s.arm, &m, &obstacles, None, &instants)
            .map_err(|e| e.to_string())?;
    }
    let series: Vec<LatencySeries> = [
        ("state→controller", &report["latency_us"]["state_to_controller"]),
        ("torque→plant", &report["latency_us"]["torque_to_plant"]),
        ("horizon→controller", &report["latency_us"]["horizon_to_controller"]),
        ("state→planner", &report["latency_us"]["state_to_planner"]),
        ("controller lateness", &report["controller"]["lateness_us"]),
        ("floor before the run (sleep + spin)", &report["controller"]["floor_lateness_us"]),
        ("floor beside the loop (sleep + spin)", &report["controller"]["floor_concurrent_lateness_us"]),
        ("bare clock_nanosleep beside the loop", &report["controller"]["floor_concurrent_sleep_lateness_us"]),
    ]
    .into_iter()
    .filter_map(|(label, v)| {
        let pts: Vec<(f64, f64)> = [(50.0, "p50"), (99.0, "p99"), (99.9, "p999")]
            .iter()
            .filter_map(|(p, k)| v[*k].as_f64().map(|x| (*p, x)))
            .collect();
        (!pts.is_empty()).then(|| LatencySeries { label: label.to_string(), points: pts })
    })
    .collect();
    if !series.is_empty() {
        latency_plot(&out.join("latency.svg"), "latency percentiles (µs)", &series).map_err(|e| e.to_string())?;
    }
    Ok(())
}
