//! Latency distributions as percentile curves (the HdrHistogram style: the
//! x axis is "percentile" on a log scale of 1/(1 − p), so tails are visible).

use crate::{draw_err, swatch, write_atomically, PlotError, PALETTE};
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

/// Plots several latency distributions on one chart, the way HdrHistogram's
/// own plotter does: the x axis is the percentile on a log scale of
/// 1/(1 − p) (marked at 50, 90, 99, 99.9, 99.99 % …), the latency
/// on a log axis, so that the tails that matter are as visible as the median.
pub fn latency_plot(path: &Path, title: &str, series: &[LatencySeries]) -> Result<(), PlotError> {
    if series.iter().all(|s| s.points.is_empty()) {
        return Err(PlotError::Empty("no latency samples"));
    }
    // x = log10(1 / (1 − p/100)): 0 at p0, 1 at p90, 2 at p99, 3 at p99.9.
    let x_of = |p: f64| (1.0 / (1.0 - (p / 100.0).min(0.999_999))).log10();
    let values = || series.iter().flat_map(|s| s.points.iter().map(|p| p.1)).filter(|v| *v > 0.0);
    let y_max = values().fold(1.0, f64::max) * 1.5;
    // Two decades below the smallest value: the legend's room, bottom right,
    // where no distribution goes (their tails rise to the right).
    let y_min = values().fold(f64::INFINITY, f64::min).min(y_max / 10.0).max(1e-4) / 100.0;
    let x_last = series.iter().flat_map(|s| s.points.iter().map(|p| x_of(p.0))).fold(3.0, f64::max).min(6.0);
    // Room right of the last tick for its label.
    let x_max = x_last.ceil() + 0.25;
    write_atomically(path, |tmp| {
        let root = SVGBackend::new(tmp, (900, 500)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(path, e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..x_max, (y_min..y_max).log_scale())
            .map_err(|e| draw_err(path, e))?;
        // Not `crate::chart`: the percentile axis has its own labels. The
        // integers of x are 90, 99, 99.9 … %; 50 % gets a line of its own.
        let percent = |x: &f64| {
            let p = 100.0 * (1.0 - 10f64.powf(-*x));
            if (x - x.round()).abs() > 1e-9 {
                String::new()
            } else if p < 1e-9 {
                "0%".to_string()
            } else {
                format!("{}%", (p * 1e4).round() / 1e4)
            }
        };
        chart
            .configure_mesh()
            .x_labels(x_max.floor() as usize + 1)
            .x_label_formatter(&percent)
            .x_desc("percentile")
            .y_desc("µs (log)")
            .y_label_formatter(&|y: &f64| format!("{y}"))
            .draw()
            .map_err(|e| draw_err(path, e))?;
        let x50 = x_of(50.0);
        chart
            .draw_series(LineSeries::new([(x50, y_min), (x50, y_max)], BLACK.mix(0.3)))
            .map_err(|e| draw_err(path, e))?;
        chart
            .draw_series(std::iter::once(Text::new(
                "50%",
                (x50 + 0.02, y_max / 1.8),
                ("sans-serif", 13).into_font().color(&BLACK),
            )))
            .map_err(|e| draw_err(path, e))?;
        for (k, s) in series.iter().enumerate() {
            let c = PALETTE[k % PALETTE.len()];
            let pts = s.points.iter().filter(|p| p.1 > 0.0).map(|&(p, v)| (x_of(p), v));
            chart
                .draw_series(LineSeries::new(pts, c.stroke_width(2)))
                .map_err(|e| draw_err(path, e))?
                .label(s.label.clone())
                .legend(swatch(c));
        }
        // Not `crate::legend`: that one is for linear charts.
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .position(SeriesLabelPosition::LowerRight)
            .draw()
            .map_err(|e| draw_err(path, e))?;
        root.present().map_err(|e| draw_err(path, e))
    })
}
