//! Figures over time (a soak's windows): one line per series, each point
//! a (time, value) pair, with optional horizontal reference lines (a
//! measured floor, a limit) drawn dashed.

use crate::{chart, draw_err, legend, swatch, write_atomically, PlotError, PALETTE};
use plotters::prelude::*;
use std::path::Path;

/// One line over time.
#[derive(Clone, Debug)]
pub struct TimeSeries {
    /// The legend's name for it.
    pub label: String,
    /// (time, value) points, time ascending; non-finite values are skipped.
    pub points: Vec<(f64, f64)>,
}

/// A horizontal reference line (drawn in grey shades).
#[derive(Clone, Debug)]
pub struct Reference {
    /// The legend's name for it.
    pub label: String,
    /// Its value.
    pub value: f64,
}

/// Plots `series` over time with `references`, axes labelled `x_desc` and `y_desc`.
pub fn timeseries_plot(
    path: &Path,
    title: &str,
    (x_desc, y_desc): (&str, &str),
    series: &[TimeSeries],
    references: &[Reference],
) -> Result<(), PlotError> {
    let finite = |p: &&(f64, f64)| p.0.is_finite() && p.1.is_finite();
    let pts = || series.iter().flat_map(|s| s.points.iter().filter(finite));
    if pts().next().is_none() {
        return Err(PlotError::Empty("no points over time"));
    }
    let (t0, t1) = pts().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let values = pts().map(|p| p.1).chain(references.iter().map(|r| r.value).filter(|v| v.is_finite()));
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    let pad = ((hi - lo) * 0.08).max(hi.abs() * 0.02).max(1e-9);
    let (y0, y1) = (if lo >= 0.0 { (lo - pad).max(0.0) } else { lo - pad }, hi + pad);
    let x1 = if t1 > t0 { t1 } else { t0 + 1.0 };
    write_atomically(path, |tmp| {
        let root = SVGBackend::new(tmp, (900, 500)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(path, e))?;
        let mut c = chart(path, &root, Some(title), 70, t0..x1, y0..y1, (x_desc, y_desc))?;
        for (k, s) in series.iter().enumerate() {
            let col = PALETTE[k % PALETTE.len()];
            let line: Vec<(f64, f64)> = s.points.iter().filter(finite).copied().collect();
            c.draw_series(LineSeries::new(line.iter().copied(), col.stroke_width(2)))
                .map_err(|e| draw_err(path, e))?
                .label(s.label.clone())
                .legend(swatch(col));
            c.draw_series(line.iter().map(|&p| Circle::new(p, 2, col.filled()))).map_err(|e| draw_err(path, e))?;
        }
        for (k, r) in references.iter().filter(|r| r.value.is_finite()).enumerate() {
            let grey = RGBColor(90 + 40 * (k as u8 % 3), 90 + 40 * (k as u8 % 3), 90 + 40 * (k as u8 % 3));
            let dashes = PathElement::new(vec![(t0, r.value), (x1, r.value)], grey.stroke_width(2));
            c.draw_series(std::iter::once(dashes))
                .map_err(|e| draw_err(path, e))?
                .label(r.label.clone())
                .legend(swatch(grey));
        }
        legend(path, &mut c)?;
        root.present().map_err(|e| draw_err(path, e))
    })
}
