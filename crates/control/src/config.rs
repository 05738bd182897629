//! The controller's settings: which computed-torque [`Law`] tracks the plan,
//! its gains, the validation thresholds and the braking and holding rates.

/// Which computed-torque law tracks the plan.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Law {
    /// Joint space computed-torque PD.
    Joint,
    /// Workspace (tip) computed-torque PD, thesis eq. 5.3 (corrected).
    Workspace,
    /// τ = τ_plan + K(t)·[q_ref − q; q̇_ref − q̇] with the horizon's gains;
    /// joint-space PD when a horizon carries none.
    PlannedGains,
}

impl Law {
    /// The law named `s` on a command line (`joint`, `workspace`, `planned-gains`).
    pub fn from_name(s: &str) -> Option<Law> {
        match s {
            "joint" => Some(Law::Joint),
            "workspace" => Some(Law::Workspace),
            "planned-gains" => Some(Law::PlannedGains),
            _ => None,
        }
    }
    /// The law's command-line name, the inverse of [`Law::from_name`].
    pub fn name(&self) -> &'static str {
        match self {
            Law::Joint => "joint",
            Law::Workspace => "workspace",
            Law::PlannedGains => "planned-gains",
        }
    }
    /// The law an experiment's `[controller] law` selects.
    pub fn from_scenario(l: horizon_scenario::TrackingLaw) -> Law {
        match l {
            horizon_scenario::TrackingLaw::Joint => Law::Joint,
            horizon_scenario::TrackingLaw::Workspace => Law::Workspace,
            horizon_scenario::TrackingLaw::PlannedGains => Law::PlannedGains,
        }
    }
}

/// Controller settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerConfig {
    /// The law that tracks an active plan.
    pub law: Law,
    /// Joint-space proportional gain (1/s²): natural frequency √kp.
    pub kp: f64,
    /// Joint-space derivative gain (1/s).
    pub kd: f64,
    /// Workspace (tip) proportional gain (1/s²).
    pub kp_x: f64,
    /// Workspace (tip) derivative gain (1/s).
    pub kd_x: f64,
    /// Damping λ of the pseudo-inverse (m).
    pub damping: f64,
    /// Validity of a horizon that gives no `valid_until_ns`, after its
    /// `t0_ns` (ns). Default: the control horizon, 0.3 s.
    pub default_validity_ns: u64,
    /// Reject a horizon whose state now differs from the measured one by more
    /// than this in any joint (rad) …
    pub max_q_error: f64,
    /// … or in any joint velocity (rad/s).
    pub max_qd_error: f64,
    /// Braking rate k_b (1/s): q̈ = −k_b q̇ while within limits.
    pub brake_rate: f64,
    /// When the active plan runs out of validity, slow down along its
    /// remaining path over this long (s; shortened to fit the path left;
    /// 0: brake in place at once), [`path_stop`](crate::path_stop).
    pub path_stop_s: f64,
    /// Speed under which a braking arm counts as at rest (rad/s).
    pub rest_speed: f64,
    /// Holding proportional gain (1/s²), on top of gravity compensation.
    pub hold_kp: f64,
    /// Holding derivative gain (1/s).
    pub hold_kd: f64,
    /// Use the plan's own dynamics q̈ = FD(q_ref, q̇_ref, τ_ref) as the
    /// reference acceleration instead of the Hermite second derivative (only
    /// when the horizon carries torques, `HAS_TORQUE`).
    pub plan_acceleration: bool,
    /// Execute least-violating plans that the planner found clear of the
    /// obstacles themselves (`SOLVED_ELASTIC` + `CLEAR_OF_OBSTACLES`). Off:
    /// only plans solved as posed run (the strict rule), the rest brake.
    pub run_relaxed_plans: bool,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        ControllerConfig {
            law: Law::Joint,
            kp: 400.0,
            kd: 40.0,
            kp_x: 400.0,
            kd_x: 40.0,
            damping: 0.01,
            default_validity_ns: 300_000_000,
            max_q_error: 0.15,
            max_qd_error: 1.5,
            brake_rate: 10.0,
            path_stop_s: 0.25,
            rest_speed: 0.02,
            hold_kp: 100.0,
            hold_kd: 20.0,
            plan_acceleration: false,
            run_relaxed_plans: true,
        }
    }
}
