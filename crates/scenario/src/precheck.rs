//! Pre-checks: problems that are impossible before any solve is tried
//! (DESIGN.md §5: "an impossible problem … is reported as such before any
//! solve"). Separate from loading, so that a caller can load a file, look at
//! it, then check it.
//!
//! Indices in [`PrecheckError`] fields are 0-based; messages count links,
//! joints and obstacles from 1 ("link 2" is `link[1]` in the arm file).

use std::fmt;

use horizon_arm::{Joints, Limits, Obstacle, Point};

use crate::task::Scenario;

/// The start or the goal of the task.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Boundary {
    /// The start state, `task.start`.
    Start,
    /// The goal, `task.goal`.
    Goal,
}

impl Boundary {
    fn name(self) -> &'static str {
        match self {
            Boundary::Start => "start",
            Boundary::Goal => "goal",
        }
    }
}

/// Joint positions or joint velocities.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// Joint positions (`q`, rad).
    Q,
    /// Joint velocities (`qd`, rad/s).
    Qd,
}

impl Quantity {
    fn key(self) -> &'static str {
        match self {
            Quantity::Q => "q",
            Quantity::Qd => "qd",
        }
    }
}

/// One reason why a loaded scenario cannot be solved or run.
#[derive(Clone, Debug, PartialEq)]
pub enum PrecheckError {
    /// The start pose already has an obstacle inside a link's ellipse (t = 0).
    StartInCollision {
        /// The link (0-based) the obstacle is inside.
        link: usize,
        /// The obstacle (0-based, in file order).
        obstacle: usize,
        /// Where the obstacle is then (m).
        at: Point,
        /// The clearance (negative: inside the ellipse).
        clearance: f64,
    },
    /// The goal pose has an obstacle inside a link's ellipse at t = duration.
    GoalInCollision {
        /// The link (0-based) the obstacle is inside.
        link: usize,
        /// The obstacle (0-based, in file order).
        obstacle: usize,
        /// Where the obstacle is then (m).
        at: Point,
        /// The time at which it is (s).
        t: f64,
        /// The clearance (negative: inside the ellipse).
        clearance: f64,
    },
    /// Experiments: an obstacle comes to rest inside the goal pose, so the
    /// goal can never be held.
    GoalNeverClear {
        /// The link (0-based) the obstacle is inside.
        link: usize,
        /// The obstacle (0-based, in file order).
        obstacle: usize,
        /// Where the obstacle comes to rest (m).
        at: Point,
        /// The clearance (negative: inside the ellipse).
        clearance: f64,
    },
    /// An obstacle is inside link 1's ellipse for every angle joint 1 can take.
    ObstacleUnavoidable {
        /// The obstacle (0-based, in file order).
        obstacle: usize,
        /// Where the obstacle is then (m).
        at: Point,
        /// The time at which it is (s).
        t: f64,
    },
    /// A point of the tip reference is further from the base than the arm reaches.
    ReferenceBeyondReach {
        /// The reference point (m).
        point: Point,
        /// Its distance from the base (m).
        distance: f64,
        /// The arm's reach, the sum of its link lengths (m).
        reach: f64,
    },
    /// The tip reference comes closer to the base than the tip can.
    ReferenceInsideInnerReach {
        /// The reference point (m).
        point: Point,
        /// Its distance from the base (m).
        distance: f64,
        /// The closest the tip can come to the base (m).
        inner_reach: f64,
    },
    /// A boundary condition outside the arm's joint or velocity limits.
    OutsideLimits {
        /// Start or goal.
        boundary: Boundary,
        /// Position or velocity.
        quantity: Quantity,
        /// The joint (0-based).
        joint: usize,
        /// The value the file gives.
        value: f64,
        /// The joint's limits for that quantity.
        limits: Limits,
    },
    /// A joint cannot cover the start → goal distance within the duration at its velocity limit.
    TooFar {
        /// The joint (0-based).
        joint: usize,
        /// |goal − start| of that joint (rad).
        distance: f64,
        /// Its velocity limit (rad/s).
        max_speed: f64,
        /// The task's duration (s).
        duration: f64,
    },
    /// An experiment's goal to hold has a non-zero velocity.
    HoldWithVelocity {
        /// The joint (0-based).
        joint: usize,
        /// Its goal velocity (rad/s).
        value: f64,
    },
    /// An experiment without a goal pose or reference.
    ExperimentWithoutGoal,
    /// `run.duration` < `task.duration`.
    RunShorterThanTask {
        /// `run.duration` (s).
        run: f64,
        /// `task.duration` (s).
        task: f64,
    },
}

fn p(pt: &Point) -> String {
    format!("({}, {})", round(pt.x), round(pt.y))
}

/// Short, readable numbers: 4 significant digits past the point.
fn round(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    let r = (x * 1e4).round() / 1e4;
    let r = if r == 0.0 { 0.0 } else { r };
    format!("{r}")
}

impl fmt::Display for PrecheckError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use PrecheckError::*;
        match self {
            StartInCollision { link, obstacle, at, clearance } => write!(
                f,
                "start pose is inside link {}'s ellipse for obstacle {} at {}: clearance {} (must be >= 0)",
                link + 1,
                obstacle + 1,
                p(at),
                round(*clearance)
            ),
            GoalInCollision { link, obstacle, at, t, clearance } => write!(
                f,
                "goal pose is inside link {}'s ellipse for obstacle {} at {} (its position at t = {} s, the end \
                 of the task): clearance {} (must be >= 0)",
                link + 1,
                obstacle + 1,
                p(at),
                round(*t),
                round(*clearance)
            ),
            GoalNeverClear { link, obstacle, at, clearance } => write!(
                f,
                "goal pose can never be held: obstacle {} comes to rest at {}, inside link {}'s ellipse: \
                 clearance {} (must be >= 0)",
                obstacle + 1,
                p(at),
                link + 1,
                round(*clearance)
            ),
            ObstacleUnavoidable { obstacle, at, t } => write!(
                f,
                "obstacle {} at {} (t = {} s) is inside link 1's ellipse for every angle joint 1 can take: \
                 no motion can clear it",
                obstacle + 1,
                p(at),
                round(*t)
            ),
            ReferenceBeyondReach { point, distance, reach } => write!(
                f,
                "goal out of reach: the tip reference passes {}, {} m from the base, beyond the arm's reach \
                 of {} m",
                p(point),
                round(*distance),
                round(*reach)
            ),
            ReferenceInsideInnerReach { point, distance, inner_reach } => write!(
                f,
                "goal out of reach: the tip reference passes {}, {} m from the base, but the tip cannot come \
                 closer than {} m (inner reach)",
                p(point),
                round(*distance),
                round(*inner_reach)
            ),
            OutsideLimits { boundary, quantity, joint, value, limits } => write!(
                f,
                "task.{}.{}: joint {} is {} {}, outside the arm's {} limits [{}, {}] (link[{}].{})",
                boundary.name(),
                quantity.key(),
                joint + 1,
                round(*value),
                if *quantity == Quantity::Q { "rad" } else { "rad/s" },
                if *quantity == Quantity::Q { "joint" } else { "velocity" },
                round(limits.lo),
                round(limits.hi),
                joint,
                quantity.key()
            ),
            TooFar { joint, distance, max_speed, duration } => write!(
                f,
                "joint {} must move {} rad in {} s, but its velocity limit of {} rad/s allows at most {} rad",
                joint + 1,
                round(*distance),
                round(*duration),
                round(*max_speed),
                round(max_speed * duration)
            ),
            HoldWithVelocity { joint, value } => write!(
                f,
                "task.goal.qd: an experiment's goal is a pose to reach and hold, but joint {}'s goal velocity \
                 is {} rad/s (must be 0)",
                joint + 1,
                round(*value)
            ),
            ExperimentWithoutGoal => write!(
                f,
                "an experiment needs a goal to reach and hold: give task.goal.q (or a task.reference to track)"
            ),
            RunShorterThanTask { run, task } => write!(
                f,
                "run.duration ({} s) is shorter than task.duration ({} s): the run would end before the goal is due",
                round(*run),
                round(*task)
            ),
        }
    }
}

impl std::error::Error for PrecheckError {}

/// Runs every pre-check; `Err` lists all problems found.
pub fn precheck(s: &Scenario) -> Result<(), Vec<PrecheckError>> {
    let errors = precheck_all(s);
    if errors.is_empty() {
        Ok(())
    } else {
        Err(errors)
    }
}

/// Every problem found (empty: the scenario passes).
pub fn precheck_all(s: &Scenario) -> Vec<PrecheckError> {
    let mut out = Vec::new();
    let arm = &s.arm;
    let n = arm.n();
    let task = &s.task;

    // Boundary conditions inside the limits.
    let mut bounds = |boundary, quantity, v: &Joints| {
        for i in 0..n {
            let l = arm.link(i);
            let limits = if quantity == Quantity::Q { l.q } else { l.qd };
            if !limits.contains(v[i], 1e-9) {
                out.push(PrecheckError::OutsideLimits { boundary, quantity, joint: i, value: v[i], limits });
            }
        }
    };
    bounds(Boundary::Start, Quantity::Q, &task.start.q);
    bounds(Boundary::Start, Quantity::Qd, &task.start.qd);
    if let Some(q) = &task.goal.q {
        bounds(Boundary::Goal, Quantity::Q, q);
    }
    if let Some(qd) = &task.goal.qd {
        bounds(Boundary::Goal, Quantity::Qd, qd);
    }

    // Can each joint get there at all within its velocity limit?
    if let Some(goal) = &task.goal.q {
        for i in 0..n {
            let l = arm.link(i);
            let max_speed = l.qd.lo.abs().max(l.qd.hi.abs());
            let distance = (goal[i] - task.start.q[i]).abs();
            if distance > max_speed * task.duration * (1.0 + 1e-9) {
                out.push(PrecheckError::TooFar { joint: i, distance, max_speed, duration: task.duration });
            }
        }
    }

    // Start clear at t = 0.
    let at0 = s.obstacles_at(0.0);
    for (j, o) in at0.iter().enumerate() {
        for link in 0..n {
            let h = arm.link_clearance(&task.start.q, link, o);
            if h < 0.0 {
                out.push(PrecheckError::StartInCollision { link, obstacle: j, at: o.at, clearance: h });
            }
        }
    }

    // Goal clear at t = duration (and, for experiments, where the obstacles come to rest).
    if let Some(goal) = &task.goal.q {
        let t = task.duration;
        for (j, o) in s.obstacles_at(t).iter().enumerate() {
            for link in 0..n {
                let h = arm.link_clearance(goal, link, o);
                if h < 0.0 {
                    out.push(PrecheckError::GoalInCollision { link, obstacle: j, at: o.at, t, clearance: h });
                }
            }
        }
        if s.rhc.is_some() {
            for (j, mo) in s.obstacles.iter().enumerate() {
                let rest = mo.at_time(f64::INFINITY);
                if rest.at == mo.at_time(t).at {
                    continue; // already reported above
                }
                for link in 0..n {
                    let h = arm.link_clearance(goal, link, &rest);
                    if h < 0.0 {
                        out.push(PrecheckError::GoalNeverClear { link, obstacle: j, at: rest.at, clearance: h });
                    }
                }
            }
        }
    }

    // Obstacles that no motion can avoid (inside link 1's ellipse whatever q1 is).
    let t_end = s.run.map(|r| r.duration).unwrap_or(0.0).max(task.duration);
    for (j, mo) in s.obstacles.iter().enumerate() {
        if let Some((t, at)) = sample_path(mo, t_end)
            .into_iter()
            .find(|(_, pos)| always_inside_link1(s, &Obstacle { at: *pos, radius: mo.radius }))
        {
            out.push(PrecheckError::ObstacleUnavoidable { obstacle: j, at, t });
        }
    }

    // The tip reference within the reachable annulus.
    if let Some(r) = &task.reference {
        let reach = arm.reach();
        let inner = arm.inner_reach();
        let (far, d_far) = if r.from.norm() >= r.to.norm() { (r.from, r.from.norm()) } else { (r.to, r.to.norm()) };
        if d_far > reach + 1e-12 {
            out.push(PrecheckError::ReferenceBeyondReach { point: far, distance: d_far, reach });
        }
        let near = closest_to_origin(r.from, r.to);
        if near.norm() < inner - 1e-12 {
            out.push(PrecheckError::ReferenceInsideInnerReach {
                point: near,
                distance: near.norm(),
                inner_reach: inner,
            });
        }
    }

    // Experiments: a goal to reach and hold, and enough run time to reach it.
    if let Some(run) = &s.run {
        if task.goal.q.is_none() && task.reference.is_none() {
            out.push(PrecheckError::ExperimentWithoutGoal);
        }
        if let Some(qd) = &task.goal.qd {
            for i in 0..n {
                if qd[i] != 0.0 {
                    out.push(PrecheckError::HoldWithVelocity { joint: i, value: qd[i] });
                }
            }
        }
        if run.duration < task.duration {
            out.push(PrecheckError::RunShorterThanTask { run: run.duration, task: task.duration });
        }
    }
    out
}

/// Things that are allowed but probably not meant.
pub fn warnings(s: &Scenario) -> Vec<String> {
    let mut w = Vec::new();
    let task = &s.task;
    if task.w_e > 0.0 && task.reference.is_none() {
        w.push(format!("task.w_e = {} but there is no task.reference: the tracking term is zero", task.w_e));
    }
    if task.w_e == 0.0 && task.reference.is_some() {
        w.push("task.reference is given but task.w_e = 0: the reference is ignored".to_string());
    }
    if task.w_u == 0.0 && task.w_e == 0.0 {
        w.push("task.w_u = 0 and task.w_e = 0: the cost is zero, any feasible motion is optimal".to_string());
    }
    if task.goal.q.is_none() && task.goal.qd.is_none() && task.reference.is_none() {
        w.push("no goal and no reference: the arm has nothing to do".to_string());
    }
    if s.solver.nodes_only {
        w.push(
            "solver.nodes_only = true: clearance is checked only at the nodes (as the thesis did); the \
                trajectory between nodes may pass through obstacles"
                .to_string(),
        );
    }
    w
}

/// Closest point of segment a → b to the origin.
fn closest_to_origin(a: Point, b: Point) -> Point {
    let d = b - a;
    let len2 = d.norm_squared();
    let t = if len2 > 0.0 { (-a.dot(&d) / len2).clamp(0.0, 1.0) } else { 0.0 };
    a + d * t
}

/// (t, position) samples of an obstacle's motion over [0, t_end] and at its waypoints.
fn sample_path(mo: &crate::task::MovingObstacle, t_end: f64) -> Vec<(f64, Point)> {
    let last = mo.path.last().map(|(t, _)| *t).unwrap_or(0.0);
    let t_max = t_end.max(last);
    let mut ts: Vec<f64> = (0..=100).map(|k| t_max * k as f64 / 100.0).collect();
    ts.extend(mo.path.iter().map(|(t, _)| *t));
    ts.into_iter().filter(|t| t.is_finite()).map(|t| (t, mo.position(t))).collect()
}

/// Whether link 1's ellipse contains the obstacle for every q1 within its limits.
fn always_inside_link1(s: &Scenario, o: &Obstacle) -> bool {
    let lim = s.arm.link(0).q;
    let tau = std::f64::consts::TAU;
    // A span of 2π or more (or unbounded limits): the full circle.
    let span = lim.hi - lim.lo;
    let (lo, hi) = if span.is_finite() && span < tau { (lim.lo, lim.hi) } else { (0.0, tau) };
    const K: usize = 720;
    (0..=K).all(|k| {
        let mut q = Joints::zeros();
        q[0] = lo + (hi - lo) * k as f64 / K as f64;
        s.arm.link_clearance(&q, 0, o) < 0.0
    })
}
