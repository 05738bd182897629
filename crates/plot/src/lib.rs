//! # horizon-plot — pictures of a motion
//!
//! SVG plots (plotters' SVG backend: no fonts or system libraries needed)
//! of a trajectory — joint states, torques against their limits, and the
//! workspace path with the obstacles and the link ellipses drawn at several
//! instants (the thesis's Figures 5.2 and 5.3) — and of latency
//! distributions (percentile curves of an HdrHistogram-style record), and
//! figures over time (a soak's windows, with reference lines).
//!
//! Plots are written to a temporary file and renamed into place, so a
//! failed plot never leaves a half-written file behind.
#![warn(missing_docs)]

mod latency;
mod motion;
mod timeseries;

pub use latency::{latency_plot, LatencySeries};
pub use motion::{joint_plot, torque_plot, workspace_plot, Motion, ObstacleTrack};
pub use timeseries::{timeseries_plot, Reference, TimeSeries};

/// Why a plot could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// plotters could not draw or write the SVG.
    #[error("{path}: {message}")]
    Draw {
        /// The plot being written.
        path: String,
        /// What plotters said.
        message: String,
    },
    /// The finished plot could not be renamed into place.
    #[error("{path}: {source}")]
    Io {
        /// The plot being written.
        path: String,
        /// The error of the rename.
        source: std::io::Error,
    },
    /// The input has nothing to draw (no samples, or fewer than a curve needs);
    /// no file is written.
    #[error("nothing to plot: {0}")]
    Empty(&'static str),
}

pub(crate) fn draw_err(path: &std::path::Path, e: impl std::fmt::Display) -> PlotError {
    PlotError::Draw { path: path.display().to_string(), message: e.to_string() }
}

/// Renders into `path.tmp`, then renames to `path`.
pub(crate) fn write_atomically(
    path: &std::path::Path,
    draw: impl FnOnce(&std::path::Path) -> Result<(), PlotError>,
) -> Result<(), PlotError> {
    let tmp = path.with_extension("svg.tmp");
    let result = draw(&tmp);
    match result {
        Ok(()) => {
            std::fs::rename(&tmp, path).map_err(|source| PlotError::Io { path: path.display().to_string(), source })
        }
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

type Area<'b> = plotters::drawing::DrawingArea<plotters::backend::SVGBackend<'b>, plotters::coord::Shift>;
type Chart<'a, 'b> = plotters::chart::ChartContext<
    'a,
    plotters::backend::SVGBackend<'b>,
    plotters::coord::cartesian::Cartesian2d<
        plotters::coord::types::RangedCoordf64,
        plotters::coord::types::RangedCoordf64,
    >,
>;

/// A 2-D chart on `area` with the house margins and axis labels; `caption`
/// only when the area is not already titled.
pub(crate) fn chart<'a, 'b>(
    path: &std::path::Path,
    area: &'a Area<'b>,
    caption: Option<&str>,
    y_label_width: u32,
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
    (x_desc, y_desc): (&str, &str),
) -> Result<Chart<'a, 'b>, PlotError> {
    let mut builder = plotters::chart::ChartBuilder::on(area);
    if let Some(c) = caption {
        builder.caption(c, ("sans-serif", 20));
    }
    let mut chart = builder
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(y_label_width)
        .build_cartesian_2d(x, y)
        .map_err(|e| draw_err(path, e))?;
    chart.configure_mesh().x_desc(x_desc).y_desc(y_desc).draw().map_err(|e| draw_err(path, e))?;
    Ok(chart)
}

/// The legend box, drawn the same way on every chart.
pub(crate) fn legend<'a, 'b: 'a>(path: &std::path::Path, chart: &mut Chart<'a, 'b>) -> Result<(), PlotError> {
    use plotters::style::{Color, BLACK, WHITE};
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| draw_err(path, e))
}

/// A legend swatch: a short line in the series' colour.
pub(crate) fn swatch<C: plotters::style::Color + Copy + 'static>(
    c: C,
) -> impl Fn((i32, i32)) -> plotters::element::PathElement<(i32, i32)> {
    move |(x, y)| plotters::element::PathElement::new(vec![(x, y), (x + 16, y)], c)
}

/// Distinct colours for up to 8 joints.
pub(crate) const PALETTE: [plotters::style::RGBColor; 8] = [
    plotters::style::RGBColor(31, 119, 180),
    plotters::style::RGBColor(255, 127, 14),
    plotters::style::RGBColor(44, 160, 44),
    plotters::style::RGBColor(214, 39, 40),
    plotters::style::RGBColor(148, 103, 189),
    plotters::style::RGBColor(140, 86, 75),
    plotters::style::RGBColor(227, 119, 194),
    plotters::style::RGBColor(127, 127, 127),
];
