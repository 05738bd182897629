//! The continuous optimal control problem (DESIGN §2).
//!
//! ```text
//!   minimise   ½∫₀ᵀ W_u‖τ‖² + W_e‖p_tip(q) − p_ref(t₀+t)‖² + W_g‖q − q_g‖² dt
//!              + ½ W_T‖q(T) − q_g‖² + ½ W_V‖q̇(T) − q̇_g‖²
//!              + ½ (x(T) − x*)ᵀ P (x(T) − x*)          (x = (q, q̇); optional)
//!   subject to M(q)q̈ + C(q,q̇)q̇ + g(q) = τ
//!              h_L(q(t), o_j(t₀+t)) >= 0   for every non-passive link L, obstacle j
//!              q, q̇, τ within the arm's limits
//!              q(0) = q_s, q̇(0) = q̇_s;  q(T) = q_f, q̇(T) = q̇_f where given
//! ```
//!
//! `t₀` (`time_offset`) shifts the obstacles' motion and the reference for
//! receding-horizon use; the W_g, W_T, W_V terms (a [`GoalPenalty`]) are for
//! receding-horizon and point-to-point use and are absent for a plain scenario.
//! W_g applies from the problem time `path_from` on (the whole horizon by
//! default), and the optional full terminal quadratic ([`TerminalQuadratic`])
//! is a cost-to-go the receding-horizon planner puts at the horizon's end.
//!
//! With [`Effort::BeyondGravity`] the effort term is ½ W_u‖τ − g(q)‖²: only
//! the torque beyond gravity compensation is charged, so that holding an arm
//! up costs nothing (the receding-horizon planner's window). The default,
//! [`Effort::Torque`], is the thesis's ½ W_u‖τ‖².

use horizon_arm::{Arm, ArmState, Joints, Obstacle, Point, MAX_LINKS};
use horizon_scenario::{Goal, MovingObstacle, Reference, Scenario};

use crate::error::OcpError;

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
    /// Problem time from which W_g applies (running points at t ≥
    /// `path_from`); `f64::NEG_INFINITY` for the whole horizon. Moving it
    /// between re-solves keeps the structure (the Hessian block is there
    /// whenever W_g ≠ 0).
    pub path_from: f64,
    /// A full terminal quadratic on the end state, besides W_T and W_V.
    pub cost_to_go: Option<TerminalQuadratic>,
}

impl GoalPenalty {
    /// The soft goal terms alone: W_g over the whole horizon, W_T and W_V,
    /// no terminal quadratic.
    pub fn soft(q: Joints, qd: Joints, w_path: f64, w_terminal: f64, w_terminal_qd: f64) -> Self {
        GoalPenalty { q, qd, w_path, w_terminal, w_terminal_qd, path_from: f64::NEG_INFINITY, cost_to_go: None }
    }
}

/// ½ (x − x*)ᵀ P (x − x*) on the end state x = (q(T), q̇(T)): P is 2n × 2n,
/// symmetric positive semi-definite, stored in the top-left corner (q rows
/// and columns first, then q̇).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TerminalQuadratic {
    /// x*'s q part.
    pub q: Joints,
    /// x*'s q̇ part.
    pub qd: Joints,
    /// P, in the top-left 2n × 2n corner.
    pub p: [[f64; 2 * MAX_LINKS]; 2 * MAX_LINKS],
}

/// One continuous OCP over [0, duration].
#[derive(Clone, Debug)]
pub struct Ocp {
    /// The arm: links, limits, gravity.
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
    /// What the effort term charges.
    pub effort: Effort,
}

/// The effort term of the running cost.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Effort {
    /// ½ W_u‖τ‖² (the thesis's).
    #[default]
    Torque,
    /// ½ W_u‖τ − g(q)‖²: torque beyond gravity compensation (the same as
    /// `Torque` for an arm without gravity).
    BeyondGravity,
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
            effort: Effort::Torque,
        }
    }

    /// A problem from parts, for receding-horizon use: the scenario's arm,
    /// weights and reference; a new start state, goal handling, obstacle set,
    /// time offset and duration.
    #[allow(clippy::too_many_arguments)] // one parameter per part of the problem, each named at the call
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
        Ocp {
            arm,
            start,
            goal,
            w_u,
            w_e,
            reference,
            reference_duration,
            obstacles,
            time_offset,
            duration,
            penalty,
            effort: Effort::Torque,
        }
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
    /// the end points and every waypoint in between, in order. O(log N + the
    /// waypoints returned): the waypoint times are strictly increasing, so
    /// the window is found by binary search.
    pub fn obstacle_polyline(&self, j: usize, t0: f64, t1: f64) -> Vec<Point> {
        let o = &self.obstacles[j];
        let mut pts = vec![o.position(self.time_offset + t0)];
        let first = o.path.partition_point(|&(tk, _)| tk - self.time_offset <= t0);
        for &(tk, pk) in &o.path[first..] {
            let tk = tk - self.time_offset;
            if tk >= t1 || t1.is_nan() {
                break;
            }
            if tk > t0 {
                pts.push(pk);
            }
        }
        pts.push(o.position(self.time_offset + t1));
        pts
    }

    /// Whether link L can touch obstacle j at some time in [t0, t1] (problem
    /// time): the obstacle's path over the window is a polyline, each segment
    /// tested with [`horizon_arm::Arm::link_can_reach_segment`]
    /// (conservative). A link that cannot is passive there: no clearance rows.
    pub fn link_active(&self, link: usize, j: usize, t0: f64, t1: f64) -> bool {
        let pts = self.obstacle_polyline(j, t0, t1);
        let r = self.obstacles[j].radius;
        pts.windows(2).any(|w| self.arm.link_can_reach_segment(link, w[0], w[1], r))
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
