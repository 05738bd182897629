//! The continuous optimal control problem (DESIGN §2).
//!
//! ```text
//!   minimise   ½∫₀ᵀ W_u‖τ‖² + W_e‖p_tip(q) − p_ref(t₀+t)‖² + W_g‖q − q_g‖² dt
//!              + ½ W_T‖q(T) − q_g‖² + ½ W_V‖q̇(T) − q̇_g‖²
//!   subject to M(q)q̈ + C(q,q̇)q̇ + g(q) = τ
//!              h_L(q(t), o_j(t₀+t)) >= 0   for every non-passive link L, obstacle j
//!              q, q̇, τ within the arm's limits
//!              q(0) = q_s, q̇(0) = q̇_s;  q(T) = q_f, q̇(T) = q̇_f where given
//! ```
//!
//! `t₀` (`time_offset`) shifts the obstacles' motion and the reference for
//! receding-horizon use; the W_g, W_T, W_V terms (a [`GoalPenalty`]) are for
//! receding-horizon and point-to-point use and are absent for a plain scenario.

use horizon_arm::{Arm, ArmState, Joints, Obstacle, Point};
use horizon_scenario::{Goal, MovingObstacle, Reference, Scenario};

use crate::OcpError;

/// Soft joint-space goal terms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GoalPenalty {
    /// Goal configuration q_g.
    pub q: Joints,
    /// Goal velocity q̇_g (usually zero).
    pub qd: Joints,
    /// W_g: running weight on ‖q − q_g‖².
    pub w_path: f64,
    /// W_T: terminal weight on ‖q(T) − q_g‖².
    pub w_terminal: f64,
    /// W_V: terminal weight on ‖q̇(T) − q̇_g‖².
    pub w_terminal_qd: f64,
}

/// One continuous OCP over [0, duration].
#[derive(Clone, Debug)]
pub struct Ocp {
    pub arm: Arm,
    /// Fixed start state.
    pub start: ArmState,
    /// Hard end conditions (only the parts given).
    pub goal: Goal,
    /// Torque weight W_u.
    pub w_u: f64,
    /// Tracking weight W_e (needs `reference`).
    pub w_e: f64,
    /// Tip reference, evaluated at `time_offset + t` over `reference_duration`.
    pub reference: Option<Reference>,
    /// The duration the reference profile spans (the scenario's duration).
    pub reference_duration: f64,
    /// Obstacles; their positions are taken at `time_offset + t`.
    pub obstacles: Vec<MovingObstacle>,
    /// Absolute time of the problem's t = 0.
    pub time_offset: f64,
    /// Fixed final time T.
    pub duration: f64,
    /// Optional soft goal terms.
    pub penalty: Option<GoalPenalty>,
}

impl Ocp {
    /// The problem of a scenario's task.
    pub fn from_scenario(s: &Scenario) -> Ocp {
        Ocp {
            arm: s.arm.clone(),
            start: s.task.start,
            goal: s.task.goal,
            w_u: s.task.w_u,
            w_e: s.task.w_e,
            reference: s.task.reference,
            reference_duration: s.task.duration,
            obstacles: s.obstacles.clone(),
            time_offset: 0.0,
            duration: s.task.duration,
            penalty: None,
        }
    }

    /// A problem from parts, for receding-horizon use: the scenario's arm,
    /// weights and reference; a new start state, goal handling, obstacle set,
    /// time offset and duration.
    #[allow(clippy::too_many_arguments)]
    pub fn from_parts(
        arm: Arm,
        start: ArmState,
        goal: Goal,
        penalty: Option<GoalPenalty>,
        w_u: f64,
        w_e: f64,
        reference: Option<(Reference, f64)>,
        obstacles: Vec<MovingObstacle>,
        time_offset: f64,
        duration: f64,
    ) -> Ocp {
        let (reference, reference_duration) = match reference {
            Some((r, d)) => (Some(r), d),
            None => (None, duration),
        };
        Ocp { arm, start, goal, w_u, w_e, reference, reference_duration, obstacles, time_offset, duration, penalty }
    }

    /// Number of links.
    pub fn n(&self) -> usize {
        self.arm.n()
    }

    /// Reference tip position at problem time t (None without tracking term).
    pub fn reference_at(&self, t: f64) -> Option<Point> {
        if self.w_e == 0.0 {
            return None;
        }
        self.reference.map(|r| r.position(self.time_offset + t, self.reference_duration))
    }

    /// Obstacle j at problem time t.
    pub fn obstacle_at(&self, j: usize, t: f64) -> Obstacle {
        self.obstacles[j].at_time(self.time_offset + t)
    }

    /// All obstacles at problem time t.
    pub fn obstacles_at(&self, t: f64) -> Vec<Obstacle> {
        (0..self.obstacles.len()).map(|j| self.obstacle_at(j, t)).collect()
    }

    /// Positions an obstacle passes through over [t0, t1] (problem time):
    /// the end points and every waypoint in between, in order.
    pub fn obstacle_polyline(&self, j: usize, t0: f64, t1: f64) -> Vec<Point> {
        let o = &self.obstacles[j];
        let mut pts = vec![o.position(self.time_offset + t0)];
        for &(tk, pk) in &o.path {
            let tk = tk - self.time_offset;
            if tk > t0 && tk < t1 {
                pts.push(pk);
            }
        }
        pts.push(o.position(self.time_offset + t1));
        pts
    }

    /// The goal configuration used by the straight-line guess, if any.
    pub fn goal_q(&self) -> Option<Joints> {
        self.goal.q.or(self.penalty.map(|p| p.q))
    }

    /// Checks that the problem can be posed: positive finite duration, start
    /// and goal within the limits, start clear of every obstacle.
    pub fn validate(&self) -> Result<(), OcpError> {
        let n = self.n();
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return Err(OcpError::Invalid(format!("duration must be a positive number, got {}", self.duration)));
        }
        if !(self.w_u >= 0.0 && self.w_e >= 0.0) {
            return Err(OcpError::Invalid("weights must be >= 0".into()));
        }
        if !self.start.is_finite() {
            return Err(OcpError::Invalid("start state is not finite".into()));
        }
        for i in 0..n {
            let l = self.arm.link(i);
            let tol = 1e-9;
            if !l.q.contains(self.start.q[i], tol) || !l.qd.contains(self.start.qd[i], tol) {
                return Err(OcpError::Invalid(format!("start state of joint {} is outside its limits", i + 1)));
            }
            if let Some(q) = self.goal.q {
                if !l.q.contains(q[i], tol) {
                    return Err(OcpError::Invalid(format!("goal q of joint {} is outside its limits", i + 1)));
                }
            }
            if let Some(qd) = self.goal.qd {
                if !l.qd.contains(qd[i], tol) {
                    return Err(OcpError::Invalid(format!("goal qd of joint {} is outside its limits", i + 1)));
                }
            }
        }
        let c = self.arm.clearance(&self.start.q, &self.obstacles_at(0.0));
        if c.value < 0.0 {
            return Err(OcpError::Invalid(format!(
                "start pose is inside the clearance of obstacle {} (link {}, h = {:.4})",
                c.obstacle + 1,
                c.link + 1,
                c.value
            )));
        }
        if let Some(q) = self.goal.q {
            let c = self.arm.clearance(&q, &self.obstacles_at(self.duration));
            if c.value < 0.0 {
                return Err(OcpError::Invalid(format!(
                    "goal pose is inside the clearance of obstacle {} (link {}, h = {:.4})",
                    c.obstacle + 1,
                    c.link + 1,
                    c.value
                )));
            }
        }
        Ok(())
    }
}
