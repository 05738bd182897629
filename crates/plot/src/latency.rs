//! Latency distributions as percentile curves (the HdrHistogram style: the
//! x axis is "percentile" on a log scale of 1/(1 − p), so tails are visible).

use crate::{draw_err, legend, swatch, write_atomically, PlotError, PALETTE};
use plotters::prelude::*;
use std::path::Path;

/// One distribution: (percentile in [0, 100), value in µs) points, ascending.
#[derive(Clone, Debug)]
pub struct LatencySeries {
    /// The legend's name for it (e.g. a hop, "state→controller").
    pub label: String,
    /// (percentile, latency in µs) pairs, percentiles ascending.
    pub points: Vec<(f64, f64)>,
}

/// Plots several latency distributions on one chart.
pub fn latency_plot(path: &Path, title: &str, series: &[LatencySeries]) -> Result<(), PlotError> {
    if series.iter().all(|s| s.points.is_empty()) {
        return Err(PlotError::Empty("no latency samples"));
    }
    // x = log10(1 / (1 − p/100)): 0 at p0, 1 at p90, 2 at p99, 3 at p99.9.
    let x_of = |p: f64| (1.0 / (1.0 - (p / 100.0).min(0.99999))).log10();
    let y_max = series.iter().flat_map(|s| s.points.iter().map(|p| p.1)).fold(1.0, f64::max) * 1.1;
    write_atomically(path, |tmp| {
        let root = SVGBackend::new(tmp, (900, 500)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(path, e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..5.0, 0.0..y_max)
            .map_err(|e| draw_err(path, e))?;
        // Not `crate::chart`: the percentile axis needs its own label formatter.
        chart
            .configure_mesh()
            .x_desc("percentile")
            .y_desc("µs")
            .x_label_formatter(&|x: &f64| format!("{:.3}", 100.0 * (1.0 - 10f64.powf(-*x))))
            .draw()
            .map_err(|e| draw_err(path, e))?;
        for (k, s) in series.iter().enumerate() {
            let c = PALETTE[k % PALETTE.len()];
            chart
                .draw_series(LineSeries::new(s.points.iter().map(|&(p, v)| (x_of(p), v)), c.stroke_width(2)))
                .map_err(|e| draw_err(path, e))?
                .label(s.label.clone())
                .legend(swatch(c));
        }
        legend(path, &mut chart)?;
        root.present().map_err(|e| draw_err(path, e))
    })
}
