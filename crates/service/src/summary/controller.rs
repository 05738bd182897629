//! The controller's summary.

use std::collections::BTreeMap;

use horizon_rt::{Grant, LatencySummary, LoopSummary, RtReport};
use serde::{Deserialize, Serialize};

use crate::runtime::Exit;

/// The floor loop that ran beside the controller's loop, and what its
/// thread was granted.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FloorConcurrent {
    /// Its counters and percentiles.
    #[serde(flatten)]
    pub stats: LoopSummary,
    /// What the OS granted its thread.
    pub rt: RtReport,
}

/// What became of the horizons offered to the control law.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HorizonCounts {
    /// Offered (with a fresh state).
    pub offered: u64,
    /// Accepted.
    pub accepted: u64,
    /// Accepted although least-violating (elastic).
    pub accepted_relaxed: u64,
    /// Ran out of validity.
    pub expired: u64,
    /// Rejected, all reasons.
    pub rejected_total: u64,
    /// Rejected, by reason.
    pub rejected: BTreeMap<String, u64>,
    /// Ticks a received horizon waited for a fresh state.
    pub ticks_waiting_for_state: u64,
}

/// Ticks in each mode of the control law.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ModeCounts {
    /// Tracking a horizon.
    pub tracking: u64,
    /// Tracking with the planner's feedback gains.
    pub gains: u64,
    /// Braking.
    pub braking: u64,
    /// Of the braking ticks: slowing down along an expired plan's path.
    #[serde(default)]
    pub braking_along_path: u64,
    /// Stops along an expired plan's path given up for the brake in place
    /// (the arm was more than the far-state threshold off the path).
    #[serde(default)]
    pub path_stops_abandoned: u64,
    /// Holding still.
    pub holding: u64,
    /// Without a fresh state (gravity compensation only).
    pub no_state: u64,
    /// Saturated at a torque limit.
    pub saturated: u64,
}

/// What `horizon-controller` reports at the end of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ControllerSummary {
    /// `controller`.
    pub service: String,
    /// The run id.
    pub run_id: String,
    /// How the run ended.
    pub exit: Exit,
    /// The tracking law.
    pub law: String,
    /// The clock horizons are read in (`clock`, `state`: `--time-base`).
    #[serde(default)]
    pub time_base: String,
    /// The tick period (µs); 0 in a summary from before it was reported.
    #[serde(default)]
    pub period_us: u64,
    /// The overrun policy.
    pub overrun_policy: String,
    /// The control loop's counters.
    #[serde(rename = "loop")]
    pub loop_stats: LoopSummary,
    /// The bare floor loop before the run (null: not run).
    pub floor: Option<LoopSummary>,
    /// The floor loop beside the run (null: not run).
    pub floor_concurrent: Option<FloorConcurrent>,
    /// The keep-awake thread (null: not run).
    pub keep_awake: Option<Grant>,
    /// Heap allocations of the control law in the counted ticks.
    pub law_allocations: u64,
    /// Heap allocations of the iceoryx2 calls in the counted ticks.
    pub ipc_allocations: u64,
    /// Block-pool allocations of the iceoryx2 calls.
    pub ipc_pool_allocations: u64,
    /// Block-pool allocations of the control law.
    pub law_pool_allocations: u64,
    /// Whether the loop's small allocations came from the block pool.
    pub pool_in_loop: bool,
    /// Ticks counted by the allocation counter (all but the first ten).
    pub counted_ticks: u64,
    /// Torque commands published.
    pub torque_published: u64,
    /// Commands that could not be sent.
    pub send_failures: u64,
    /// Publishes withheld while silenced (`--fault silence:…`, SIGUSR1).
    #[serde(default)]
    pub silenced_publishes: u64,
    /// What became of the horizons.
    pub horizons: HorizonCounts,
    /// Joint states received and not used, all reasons (0 in a summary from
    /// before they were counted).
    #[serde(default)]
    pub states_rejected_total: u64,
    /// Joint states received and not used, by reason: `wrong_joints`,
    /// `non_finite` (q or q̇), `future_stamp` (published more than 1 ms
    /// after the controller's clock), `stale` (older than the state timeout;
    /// a state used and then aged past it counts once). Each state counts
    /// once, however many ticks it was the newest; the ticks themselves are
    /// `modes.no_state`.
    #[serde(default)]
    pub states_rejected: BTreeMap<String, u64>,
    /// Ticks per mode.
    pub modes: ModeCounts,
    /// Run times (s) at which tracking began again after ticks without it
    /// (the first start included; at most 64, then counted in `events_dropped`).
    #[serde(default)]
    pub tracking_resumed_s: Vec<f64>,
    /// Run times (s) at which a horizon from a new planner process (its seq
    /// below the last one executed) was first executed.
    #[serde(default)]
    pub new_planner_executed_s: Vec<f64>,
    /// Events of the two lists above past their capacity.
    #[serde(default)]
    pub events_dropped: u64,
    /// Joint state publish → receive (µs).
    pub hop_state_us: LatencySummary,
    /// The tick schedule (`poll` or `legacy`).
    pub schedule: String,
    /// The ticks' phase after the plant's (µs).
    pub phase_us: u64,
    /// `poll`: ticks that ran on the previous state.
    pub state_wait_timeouts: u64,
    /// `poll`: wake-up → new state (µs).
    pub state_wait_us: LatencySummary,
    /// Horizon publish → receive (µs).
    pub hop_horizon_us: LatencySummary,
    /// The horizon's origin (the state it was planned from) → receive (µs).
    pub e2e_horizon_us: LatencySummary,
    /// What the OS granted the loop thread.
    pub rt: RtReport,
}
