//! The plant's summary.

use std::collections::BTreeMap;

use horizon_rt::{LatencySummary, LoopSummary, RtReport};
use serde::{Deserialize, Serialize};

use super::f64_or_nan;
use crate::runtime::Exit;

/// What `horizon-plant` reports at the end of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlantSummary {
    /// `plant`.
    pub service: String,
    /// The run id.
    pub run_id: String,
    /// How the run ended.
    pub exit: Exit,
    /// Simulated time at the end (s).
    #[serde(deserialize_with = "f64_or_nan")]
    pub sim_time: f64,
    /// The deadline loop's counters.
    #[serde(rename = "loop")]
    pub loop_stats: LoopSummary,
    /// Publishes withheld while silenced (`--fault silence:…`, SIGUSR1).
    #[serde(default)]
    pub silenced_publishes: u64,
    /// Joint states published (the one at run time 0 included).
    pub states_published: u64,
    /// Torque commands received.
    pub torque_received: u64,
    /// Steps integrated with a fresh command.
    pub commanded_steps: u64,
    /// Rows of the executed trajectory written (`trajectory.csv`).
    #[serde(default)]
    pub trajectory_rows: u64,
    /// Rows not recorded (the writer's queue full, or the memory record
    /// full): never silent, and 0 in a healthy run.
    #[serde(default)]
    pub trajectory_dropped_rows: u64,
    /// Steps integrated without a fresh command (the drive braking or locked).
    pub zero_torque_steps: u64,
    /// Of those, steps of the drive's motor braking.
    #[serde(default)]
    pub brake_steps: u64,
    /// Of those, steps with the holding brake locked.
    #[serde(default)]
    pub locked_steps: u64,
    /// Times the holding brake locked.
    #[serde(default)]
    pub brake_locks: u64,
    /// Commands not applied (a non-finite torque).
    #[serde(default)]
    pub rejected_commands: u64,
    /// Commands refused on receipt, by reason: `wrong_joints` (for another
    /// joint count), `future_stamp` (published more than 1 ms after the
    /// plant's clock). Each is counted once and not applied; the drive
    /// brakes as without a command. Non-finite torques are `rejected_commands`.
    #[serde(default)]
    pub rejected_commands_by_reason: BTreeMap<String, u64>,
    /// Commands that arrived outside the arm's torque limits.
    pub over_limit_commands: u64,
    /// Largest |τ| / τ_max commanded.
    #[serde(deserialize_with = "f64_or_nan")]
    pub max_torque_ratio: f64,
    /// Entries into collision.
    pub collisions: u64,
    /// Of those, entries with the drive's holding brake locked (an obstacle
    /// moved into an arm that could not move).
    #[serde(default)]
    pub collisions_at_rest: u64,
    /// Substeps in collision.
    pub collision_samples: u64,
    /// Smallest true clearance (m); null if none was computed.
    pub min_clearance: Option<f64>,
    /// When it happened (s).
    #[serde(deserialize_with = "f64_or_nan")]
    pub min_clearance_t: f64,
    /// Steps outside the joint or velocity limits.
    pub limit_violations: u64,
    /// Whether the integration diverged.
    pub diverged: bool,
    /// Final joint angles (rad).
    pub final_q: Vec<f64>,
    /// Final joint speeds (rad/s).
    pub final_qd: Vec<f64>,
    /// Torque command publish → receive (µs).
    pub hop_torque_us: LatencySummary,
    /// The tick schedule (`poll` or `legacy`).
    pub schedule: String,
    /// `poll`: ticks whose answer did not come within the wait.
    pub torque_wait_timeouts: u64,
    /// `poll`: ticks that got the answer to their state.
    pub torque_matched: u64,
    /// `poll`: state published → answer received, or the wait's end (µs).
    pub torque_wait_us: LatencySummary,
    /// The state's origin → the torque computed from it received (µs).
    pub e2e_state_to_torque_us: LatencySummary,
    /// With an external world (`--external-obstacles`): the obstacle sets
    /// observed on world/obstacles and taken as the truth, and those refused
    /// as lies; `None` with the scripted world.
    #[serde(default)]
    pub observed_world: Option<ObservedWorld>,
    /// What the OS granted the loop thread.
    pub rt: RtReport,
}

/// The plant's count of an external world's obstacle sets.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ObservedWorld {
    /// Sets taken as the truth.
    pub taken: u64,
    /// Sets refused (a count past the capacity, a NaN or an infinity, a negative radius).
    pub refused: u64,
}
