//! Joint, torque and workspace plots of one motion.

use crate::{chart, draw_err, legend, swatch, write_atomically, PlotError, PALETTE};
use horizon_arm::{Arm, Joints, Obstacle, Point};
use plotters::prelude::*;
use std::path::Path;

/// A sampled motion: times and the joint quantities at those times.
#[derive(Clone, Copy, Debug)]
pub struct Motion<'a> {
    /// Sample times (s), ascending.
    pub t: &'a [f64],
    /// Joint angles (rad) at those times.
    pub q: &'a [Joints],
    /// Joint velocities (rad/s) at those times.
    pub qd: &'a [Joints],
    /// Joint torques (N m) at those times.
    pub tau: &'a [Joints],
}

/// Where each obstacle is at a time (for drawing moving obstacles).
pub type ObstacleTrack<'a> = &'a dyn Fn(f64) -> Vec<Obstacle>;

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if !lo.is_finite() || !hi.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08).max(1e-3);
    (lo - pad, hi + pad)
}

fn check(m: &Motion) -> Result<(), PlotError> {
    if m.t.len() < 2 || m.q.len() != m.t.len() {
        return Err(PlotError::Empty("a motion needs at least two samples"));
    }
    Ok(())
}

/// Joint angles and velocities against time, one panel each.
pub fn joint_plot(path: &Path, title: &str, arm: &Arm, m: &Motion) -> Result<(), PlotError> {
    check(m)?;
    let n = arm.n();
    write_atomically(path, |tmp| {
        let root = SVGBackend::new(tmp, (900, 700)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(path, e))?;
        let root = root.titled(title, ("sans-serif", 20)).map_err(|e| draw_err(path, e))?;
        let panels = root.split_evenly((2, 1));
        let t_range = (m.t[0], *m.t.last().unwrap());
        for (panel, (label, data)) in panels.iter().zip([("q (rad)", m.q), ("q̇ (rad/s)", m.qd)]) {
            if data.len() != m.t.len() {
                continue;
            }
            let (lo, hi) = range(data.iter().flat_map(|v| v.iter().take(n).copied()));
            let mut chart = chart(path, panel, None, 55, t_range.0..t_range.1, lo..hi, ("t (s)", label))?;
            for j in 0..n {
                chart
                    .draw_series(LineSeries::new(
                        m.t.iter().zip(data).map(|(&t, v)| (t, v[j])),
                        PALETTE[j].stroke_width(2),
                    ))
                    .map_err(|e| draw_err(path, e))?
                    .label(format!("joint {}", j + 1))
                    .legend(swatch(PALETTE[j]));
            }
            legend(path, &mut chart)?;
        }
        root.present().map_err(|e| draw_err(path, e))
    })
}

/// Torques against time with the torque limits dashed.
pub fn torque_plot(path: &Path, title: &str, arm: &Arm, m: &Motion) -> Result<(), PlotError> {
    check(m)?;
    if m.tau.len() != m.t.len() {
        return Err(PlotError::Empty("torque samples do not match the times"));
    }
    let n = arm.n();
    write_atomically(path, |tmp| {
        let root = SVGBackend::new(tmp, (900, 450)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(path, e))?;
        let (lo, hi) = range(
            m.tau
                .iter()
                .flat_map(|v| v.iter().take(n).copied())
                .chain(arm.links().iter().flat_map(|l| [l.tau.lo, l.tau.hi])),
        );
        let t_range = (m.t[0], *m.t.last().unwrap());
        let mut chart = chart(path, &root, Some(title), 55, t_range.0..t_range.1, lo..hi, ("t (s)", "τ (N m)"))?;
        for j in 0..n {
            chart
                .draw_series(LineSeries::new(
                    m.t.iter().zip(m.tau).map(|(&t, v)| (t, v[j])),
                    PALETTE[j].stroke_width(2),
                ))
                .map_err(|e| draw_err(path, e))?
                .label(format!("τ{}", j + 1))
                .legend(swatch(PALETTE[j]));
            for limit in [arm.link(j).tau.lo, arm.link(j).tau.hi] {
                if limit.is_finite() && limit >= lo && limit <= hi {
                    chart
                        .draw_series(DashedLineSeries::new(
                            [(t_range.0, limit), (t_range.1, limit)],
                            6,
                            4,
                            PALETTE[j].mix(0.6).stroke_width(1),
                        ))
                        .map_err(|e| draw_err(path, e))?;
                }
            }
        }
        legend(path, &mut chart)?;
        root.present().map_err(|e| draw_err(path, e))
    })
}

/// Points on the boundary of an ellipse (centre c, semi-axes a, b, angle φ).
fn ellipse_outline(c: Point, a: f64, b: f64, phi: f64) -> Vec<(f64, f64)> {
    (0..=48)
        .map(|k| {
            let s = k as f64 / 48.0 * std::f64::consts::TAU;
            let (x, y) = (a * s.cos(), b * s.sin());
            (c.x + x * phi.cos() - y * phi.sin(), c.y + x * phi.sin() + y * phi.cos())
        })
        .collect()
}

/// The workspace: tip path, optional reference, each obstacle's path over
/// the motion (dotted), obstacles and the arm with its link ellipses drawn
/// at `instants` (indices into the motion), and at `closest` (the instant
/// of closest approach, when given) the arm and the obstacles in red.
#[allow(clippy::too_many_arguments)]
pub fn workspace_plot(
    path: &Path,
    title: &str,
    arm: &Arm,
    m: &Motion,
    obstacles: ObstacleTrack,
    reference: Option<&[Point]>,
    instants: &[usize],
    closest: Option<usize>,
) -> Result<(), PlotError> {
    check(m)?;
    let reach = arm.reach() * 1.1;
    write_atomically(path, |tmp| {
        let root = SVGBackend::new(tmp, (800, 800)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(path, e))?;
        let mut chart = chart(path, &root, Some(title), 45, -reach..reach, -reach..reach, ("x (m)", "y (m)"))?;
        if let Some(r) = reference {
            chart
                .draw_series(DashedLineSeries::new(r.iter().map(|p| (p.x, p.y)), 5, 4, BLACK.mix(0.5).stroke_width(1)))
                .map_err(|e| draw_err(path, e))?
                .label("reference")
                .legend(swatch(BLACK.mix(0.5)));
        }
        let tips: Vec<(f64, f64)> = m.q.iter().map(|q| arm.tip(q)).map(|p| (p.x, p.y)).collect();
        chart
            .draw_series(LineSeries::new(tips, PALETTE[0].stroke_width(2)))
            .map_err(|e| draw_err(path, e))?
            .label("tip path")
            .legend(swatch(PALETTE[0]));
        let count = instants.len().max(1) as f64;
        for (k, &i) in instants.iter().enumerate() {
            let Some(q) = m.q.get(i) else { continue };
            let t = m.t[i];
            let shade = 0.25 + 0.75 * (k as f64 + 1.0) / count;
            let pts = arm.joint_points(q);
            let chain: Vec<(f64, f64)> = pts[..=arm.n()].iter().map(|p| (p.x, p.y)).collect();
            chart
                .draw_series(LineSeries::new(chain, BLACK.mix(shade).stroke_width(3)))
                .map_err(|e| draw_err(path, e))?;
            for l in 0..arm.n() {
                let (c, phi) = arm.ellipse_pose(q, l);
                let e = arm.link(l).ellipse;
                chart
                    .draw_series(LineSeries::new(
                        ellipse_outline(c, e.a, e.b, phi),
                        PALETTE[2].mix(shade).stroke_width(1),
                    ))
                    .map_err(|e| draw_err(path, e))?;
            }
            for o in obstacles(t) {
                let r = o.radius.max(0.006);
                chart
                    .draw_series(std::iter::once(Circle::new((o.at.x, o.at.y), 4, PALETTE[3].mix(shade).filled())))
                    .map_err(|e| draw_err(path, e))?;
                if o.radius > 0.0 {
                    chart
                        .draw_series(LineSeries::new(ellipse_outline(o.at, r, r, 0.0), PALETTE[3].mix(shade)))
                        .map_err(|e| draw_err(path, e))?;
                }
            }
        }
        // Each obstacle's path: the script's obstacles keep their order.
        let mut paths: Vec<Vec<(f64, f64)>> = Vec::new();
        for &t in m.t {
            for (k, o) in obstacles(t).iter().enumerate() {
                if paths.len() <= k {
                    paths.resize(k + 1, Vec::new());
                }
                paths[k].push((o.at.x, o.at.y));
            }
        }
        for (k, p) in paths.iter().enumerate() {
            let series = chart
                .draw_series(DashedLineSeries::new(p.iter().copied(), 2, 3, PALETTE[3].mix(0.6).stroke_width(1)))
                .map_err(|e| draw_err(path, e))?;
            if k == 0 {
                series.label("obstacle paths").legend(swatch(PALETTE[3].mix(0.6)));
            }
        }
        if let Some(q) = closest.and_then(|i| m.q.get(i).map(|q| (i, q))) {
            let (i, q) = q;
            let pts = arm.joint_points(q);
            let chain: Vec<(f64, f64)> = pts[..=arm.n()].iter().map(|p| (p.x, p.y)).collect();
            chart
                .draw_series(LineSeries::new(chain, RED.stroke_width(3)))
                .map_err(|e| draw_err(path, e))?
                .label(format!("closest approach, t = {:.2} s", m.t[i]))
                .legend(swatch(RED));
            for l in 0..arm.n() {
                let (c, phi) = arm.ellipse_pose(q, l);
                let e = arm.link(l).ellipse;
                chart
                    .draw_series(LineSeries::new(ellipse_outline(c, e.a, e.b, phi), RED.stroke_width(1)))
                    .map_err(|e| draw_err(path, e))?;
            }
            for o in obstacles(m.t[i]) {
                let r = o.radius.max(0.006);
                chart
                    .draw_series(LineSeries::new(ellipse_outline(o.at, r, r, 0.0), RED.stroke_width(2)))
                    .map_err(|e| draw_err(path, e))?;
            }
        }
        legend(path, &mut chart)?;
        root.present().map_err(|e| draw_err(path, e))
    })
}
