//! The validated, in-memory form of a scenario or experiment file.
//! (Loading and checking live in `load.rs` and `precheck.rs`.)

use horizon_arm::{Arm, ArmState, Joints, Obstacle, Point};

/// Transcription methods (`[solver] method`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Method {
    /// Trapezoidal collocation (`trapezoidal`).
    Trapezoidal,
    /// Hermite-Simpson collocation (`hermite-simpson`).
    HermiteSimpson,
    /// Legendre-Gauss-Lobatto pseudospectral collocation (`lgl`).
    Lgl,
    /// Discrete mechanics and optimal control, a variational integrator (`dmoc`).
    Dmoc,
}

impl Method {
    /// Every method, in the order of the docs and the benches.
    pub const ALL: [Method; 4] = [Method::Trapezoidal, Method::HermiteSimpson, Method::Lgl, Method::Dmoc];
    /// The name used in files and on the command line.
    pub fn name(&self) -> &'static str {
        match self {
            Method::Trapezoidal => "trapezoidal",
            Method::HermiteSimpson => "hermite-simpson",
            Method::Lgl => "lgl",
            Method::Dmoc => "dmoc",
        }
    }
    /// The method named `s` in a file or on the command line.
    pub fn from_name(s: &str) -> Option<Method> {
        Method::ALL.into_iter().find(|m| m.name() == s)
    }
}

/// Time profile of the tip reference between `from` and `to`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Profile {
    /// s(t) = t / T.
    Linear,
    /// s(t) = (1 − cos(π t / T)) / 2: starts and ends at rest (the thesis's).
    Cosine,
}

/// The tip's reference path over the task duration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reference {
    /// Tip position at t = 0 (m).
    pub from: Point,
    /// Tip position at t = duration (m).
    pub to: Point,
    /// How the tip moves from `from` to `to` in time.
    pub profile: Profile,
}

impl Reference {
    /// Reference position at time t of a task of length `duration` (held outside [0, T]).
    pub fn position(&self, t: f64, duration: f64) -> Point {
        let x = (t / duration).clamp(0.0, 1.0);
        let s = match self.profile {
            Profile::Linear => x,
            Profile::Cosine => 0.5 * (1.0 - (std::f64::consts::PI * x).cos()),
        };
        self.from + (self.to - self.from) * s
    }
}

/// The boundary condition at the end: only the parts given are constrained.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Goal {
    /// Final joint angles (rad), if constrained.
    pub q: Option<Joints>,
    /// Final joint velocities (rad/s), if constrained.
    pub qd: Option<Joints>,
}

/// What the arm must do.
#[derive(Clone, Debug, PartialEq)]
pub struct Task {
    /// Fixed final time (s) of the problem; for an experiment, the time by
    /// which the goal should be reached.
    pub duration: f64,
    /// The state at t = 0 (for an experiment, where the arm starts).
    pub start: ArmState,
    /// The boundary condition at t = duration.
    pub goal: Goal,
    /// Torque weight W_u.
    pub w_u: f64,
    /// Workspace tracking weight W_e (0: none).
    pub w_e: f64,
    /// The tip reference path tracked with weight W_e, if any.
    pub reference: Option<Reference>,
}

/// An obstacle, possibly moving along a piecewise-linear path.
#[derive(Clone, Debug, PartialEq)]
pub struct MovingObstacle {
    /// Position at t = 0.
    pub at: Point,
    /// Radius (m; 0 for a point obstacle).
    pub radius: f64,
    /// Waypoints (t, position), times strictly increasing; held after the last.
    /// Before the first waypoint the obstacle moves linearly from `at` (t = 0).
    pub path: Vec<(f64, Point)>,
}

impl MovingObstacle {
    /// Position at time t: O(log N) in the number of waypoints (a binary
    /// search for the segment; the times are strictly increasing).
    pub fn position(&self, t: f64) -> Point {
        // The first waypoint with t < t_k (all of them when t is NaN: held last).
        let k = self.path.partition_point(|&(tk, _)| t >= tk || t.is_nan());
        let Some(&(tk, pk)) = self.path.get(k) else {
            return self.path.last().map_or(self.at, |&(_, p)| p);
        };
        let (t_prev, p_prev) = if k == 0 { (0.0, self.at) } else { self.path[k - 1] };
        if tk <= t_prev {
            return pk;
        }
        let s = ((t - t_prev) / (tk - t_prev)).clamp(0.0, 1.0);
        p_prev + (pk - p_prev) * s
    }
    /// The obstacle as it is at time t.
    pub fn at_time(&self, t: f64) -> Obstacle {
        Obstacle { at: self.position(t), radius: self.radius }
    }
    /// Whether it moves at all.
    pub fn is_static(&self) -> bool {
        self.path.iter().all(|(_, p)| *p == self.at)
    }
}

/// `[solver]`: defaults for the command line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolverSection {
    /// Transcription method.
    pub method: Method,
    /// Number of nodes of the one-shot problem.
    pub nodes: usize,
    /// The solver's convergence tolerance.
    pub tolerance: f64,
    /// Extra clearance check points per interval; `None` means adaptive (the default).
    pub clearance_points: Option<usize>,
    /// Check clearance only at the nodes, as the thesis did.
    pub nodes_only: bool,
    /// The solver's iteration limit.
    pub max_iterations: usize,
}

impl Default for SolverSection {
    fn default() -> Self {
        SolverSection {
            method: Method::Trapezoidal,
            nodes: 16,
            tolerance: 1e-6,
            clearance_points: None,
            nodes_only: false,
            max_iterations: 500,
        }
    }
}

/// `[rhc]`: receding-horizon settings of an experiment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rhc {
    /// Prediction horizon (s).
    pub prediction: f64,
    /// Control horizon (s): how long a plan stays valid at the controller.
    pub control: f64,
    /// Nodes per window.
    pub nodes: usize,
    /// `objective`: what each window of the receding horizon minimises.
    pub objective: WindowObjective,
    /// The experiment's `[controller]` table (defaults when absent). Kept
    /// here because it exists only in experiment files, which have `[rhc]`.
    pub controller: ControllerSection,
}

/// `[rhc] objective`: what each receding-horizon window minimises (the
/// one-shot problem of `horizon solve` is always the thesis's).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum WindowObjective {
    /// ½W_u‖τ − g(q)‖² over the window (effort beyond gravity compensation)
    /// plus the minimum-effort cost-to-go from the window's end state to the
    /// goal at rest by the task's deadline, and a hold term on the goal after
    /// the deadline: reaches and holds the goal on any arm, gravity or not
    /// (the default; see the planner crate's docs).
    #[default]
    EffortToGo,
    /// The thesis's ½W_u‖τ‖² with soft goal terms (running, terminal q and
    /// q̇): stops short of the goal under gravity, kept for comparison.
    SoftGoal,
}

impl WindowObjective {
    /// Every objective, the default first.
    pub const ALL: [WindowObjective; 2] = [WindowObjective::EffortToGo, WindowObjective::SoftGoal];
    /// The name used in files.
    pub fn name(&self) -> &'static str {
        match self {
            WindowObjective::EffortToGo => "effort-to-go",
            WindowObjective::SoftGoal => "soft-goal",
        }
    }
    /// The objective named `s` in a file.
    pub fn from_name(s: &str) -> Option<WindowObjective> {
        WindowObjective::ALL.into_iter().find(|o| o.name() == s)
    }
}

/// `[controller] law`: how the controller tracks a plan.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum TrackingLaw {
    /// Joint-space computed-torque PD (the default).
    #[default]
    Joint,
    /// Workspace (tip) computed-torque PD, thesis eq. 5.3 (corrected).
    Workspace,
    /// τ = τ_plan(t) + K(t)·[q_ref − q; q̇_ref − q̇] with the planner's
    /// time-varying LQR gains (the planner computes them only with this law);
    /// joint PD for a horizon without gains.
    PlannedGains,
}

impl TrackingLaw {
    /// Every law, the default first.
    pub const ALL: [TrackingLaw; 3] = [TrackingLaw::Joint, TrackingLaw::Workspace, TrackingLaw::PlannedGains];
    /// The name used in files and on the command line.
    pub fn name(&self) -> &'static str {
        match self {
            TrackingLaw::Joint => "joint",
            TrackingLaw::Workspace => "workspace",
            TrackingLaw::PlannedGains => "planned-gains",
        }
    }
    /// The law named `s` in a file or on the command line.
    pub fn from_name(s: &str) -> Option<TrackingLaw> {
        TrackingLaw::ALL.into_iter().find(|l| l.name() == s)
    }
}

/// Weights of the planner's time-varying LQR (`[controller] lqr_*`), used
/// with [`TrackingLaw::PlannedGains`]: Q = diag(q·I, qd·I) on the state error
/// (q in rad, q̇ in rad/s), R = r·I on the torque (N m); the Riccati recursion
/// runs on sub-steps of at most `step` seconds between the plan's nodes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LqrWeights {
    /// Weight on joint position error (per rad²). Default 1e4.
    pub q: f64,
    /// Weight on joint velocity error (per (rad/s)²). Default 10.
    pub qd: f64,
    /// Weight on torque (per (N m)²). Default 1.
    pub r: f64,
    /// Longest discretisation step of the Riccati recursion (s). Default 0.002.
    pub step: f64,
}

impl Default for LqrWeights {
    fn default() -> Self {
        LqrWeights { q: 1e4, qd: 10.0, r: 1.0, step: 0.002 }
    }
}

/// `[controller]`: the tracking law and the LQR weights of an experiment.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ControllerSection {
    /// `law`: how the controller tracks a plan.
    pub law: TrackingLaw,
    /// `lqr_*`: the weights of the planner's LQR gains.
    pub lqr: LqrWeights,
}

/// `[run]`: how long an experiment runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Run {
    /// Length of the run (s), at least the task's duration.
    pub duration: f64,
}

/// A loaded, validated scenario (or experiment, when `rhc` and `run` are set).
#[derive(Clone, Debug)]
pub struct Scenario {
    /// The file's `name` (for reports).
    pub name: String,
    /// The file it came from (for messages).
    pub source: std::path::PathBuf,
    /// The arm, inline or from its arm file.
    pub arm: Arm,
    /// `[task]`: what the arm must do.
    pub task: Task,
    /// `[[obstacle]]`: the obstacles, in file order.
    pub obstacles: Vec<MovingObstacle>,
    /// `[solver]`: the one-shot solve's settings.
    pub solver: SolverSection,
    /// `[rhc]`: set for an experiment.
    pub rhc: Option<Rhc>,
    /// `[run]`: set for an experiment.
    pub run: Option<Run>,
}

impl Scenario {
    /// All obstacles as they are at time t.
    pub fn obstacles_at(&self, t: f64) -> Vec<Obstacle> {
        self.obstacles.iter().map(|o| o.at_time(t)).collect()
    }
}
