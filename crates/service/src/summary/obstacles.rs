//! The obstacle source's summary.

use horizon_rt::{LoopSummary, RtReport};
use serde::{Deserialize, Serialize};

use crate::runtime::Exit;

/// What `horizon-obstacles` reports at the end of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObstaclesSummary {
    /// `obstacles`.
    pub service: String,
    /// The run id.
    pub run_id: String,
    /// How the run ended.
    pub exit: Exit,
    /// Obstacles in the script.
    pub obstacles: u64,
    /// Obstacle sets published.
    pub published: u64,
    /// Sets that could not be sent.
    pub send_failures: u64,
    /// Publishes withheld while silenced (`--fault silence:…`, SIGUSR1).
    #[serde(default)]
    pub silenced_publishes: u64,
    /// The deadline loop's counters.
    #[serde(rename = "loop")]
    pub loop_stats: LoopSummary,
    /// What the OS granted the loop thread.
    pub rt: RtReport,
}
