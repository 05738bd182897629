//! Service names: the relative name each message type travels on, and
//! [`ServiceNames`], the per-run namespace `horizon/<run id>/` that keeps
//! parallel runs (and parallel tests) apart.

use crate::monotonic_ns;

/// [`JointState`](crate::JointState), plant → controller, planner.
pub const ARM_STATE: &str = "arm/state";
/// [`TorqueCommand`](crate::TorqueCommand), controller → plant.
pub const ARM_TORQUE: &str = "arm/torque";
/// [`ObstacleSet`](crate::ObstacleSet), obstacles → planner.
pub const WORLD_OBSTACLES: &str = "world/obstacles";
/// [`Horizon`](crate::Horizon), planner → controller.
pub const PLAN_HORIZON: &str = "plan/horizon";
/// [`Goal`](crate::Goal), `horizon run` / `horizon goal` → planner.
pub const PLAN_GOAL: &str = "plan/goal";
/// [`GoalStatus`](crate::GoalStatus), planner → the goals' senders.
pub const PLAN_GOAL_STATUS: &str = "plan/goal_status";
/// [`ServiceStatus`](crate::ServiceStatus), each service → `horizon status`:
/// one topic per service, `status/<service>` ([`ServiceNames::status`]).
pub const STATUS: &str = "status";
/// The root of every horizon service name.
pub const ROOT: &str = "horizon";
/// Every relative name above.
pub const ALL: [&str; 6] = [ARM_STATE, ARM_TORQUE, WORLD_OBSTACLES, PLAN_HORIZON, PLAN_GOAL, PLAN_GOAL_STATUS];

/// The service names of one run: `horizon/<run id>/<name>`. Processes of the
/// same run must be given the same run id; different runs (and tests running
/// in parallel) never see each other's messages.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ServiceNames {
    run_id: String,
}

/// Why a run id was refused: the refused id.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BadRunId(pub String);

impl core::fmt::Display for BadRunId {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "run id {:?} must be 1-64 characters of [A-Za-z0-9_.-]", self.0)
    }
}
impl std::error::Error for BadRunId {}

impl ServiceNames {
    /// The names of run `run_id` (1-64 chars of `[A-Za-z0-9_.-]`).
    pub fn new(run_id: &str) -> Result<ServiceNames, BadRunId> {
        let ok = !run_id.is_empty()
            && run_id.len() <= 64
            && run_id.chars().all(|c| c.is_ascii_alphanumeric() || "_.-".contains(c));
        if ok {
            Ok(ServiceNames { run_id: run_id.to_owned() })
        } else {
            Err(BadRunId(run_id.to_owned()))
        }
    }
    /// A fresh, unique run id (pid + monotonic time), for tests and ad-hoc runs.
    pub fn unique_run_id(tag: &str) -> String {
        format!("{tag}-{}-{}", std::process::id(), monotonic_ns() % 1_000_000_000_000)
    }
    /// The run id these names are namespaced by.
    pub fn run_id(&self) -> &str {
        &self.run_id
    }
    /// The namespace prefix `horizon/<run id>/`.
    pub fn prefix(&self) -> String {
        format!("{}/{}/", ROOT, self.run_id)
    }
    /// The full name of a relative service name.
    pub fn full(&self, name: &str) -> String {
        format!("{}{}", self.prefix(), name)
    }
    /// The full name of the joint-state service ([`ARM_STATE`]).
    pub fn arm_state(&self) -> String {
        self.full(ARM_STATE)
    }
    /// The full name of the torque-command service ([`ARM_TORQUE`]).
    pub fn arm_torque(&self) -> String {
        self.full(ARM_TORQUE)
    }
    /// The full name of the obstacle service ([`WORLD_OBSTACLES`]).
    pub fn world_obstacles(&self) -> String {
        self.full(WORLD_OBSTACLES)
    }
    /// The full name of `service`'s status topic (`horizon/<set>/status/<service>`).
    pub fn status(&self, service: &str) -> String {
        self.full(&format!("{STATUS}/{service}"))
    }
    /// The full name of the horizon service ([`PLAN_HORIZON`]).
    pub fn plan_horizon(&self) -> String {
        self.full(PLAN_HORIZON)
    }
    /// The full name of the goal service ([`PLAN_GOAL`]).
    pub fn plan_goal(&self) -> String {
        self.full(PLAN_GOAL)
    }
    /// The full name of the goal-status service ([`PLAN_GOAL_STATUS`]).
    pub fn plan_goal_status(&self) -> String {
        self.full(PLAN_GOAL_STATUS)
    }
}
