//! The typed summaries the services print as their last line (and write to
//! `<out>/<service>.json`), shared with `horizon run`, which reads them back.
//! The JSON keys are a contract (`horizon run --json`, scripts): a field's
//! name is its key.

mod controller;
mod obstacles;
mod planner;
mod plant;

pub use controller::{ControllerSummary, FloorConcurrent, HorizonCounts, ModeCounts};
pub use obstacles::ObstaclesSummary;
pub use planner::{GoalCounts, NlpSize, PlannerHops, PlannerSummary, WindowObjective};
pub use plant::{ObservedWorld, PlantSummary};

/// Deserialises a JSON number, or null (what JSON makes of a NaN or an
/// infinity), as an `f64` (null: NaN).
pub(crate) fn f64_or_nan<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    use serde::Deserialize;
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}
