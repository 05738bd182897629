//! Obstacle estimates and their constant-velocity prediction.

use horizon_arm::Point;
use horizon_scenario::MovingObstacle;

/// What the planner knows of one obstacle at a time instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObstacleEstimate {
    /// Position at the estimate's time (m).
    pub at: Point,
    /// Velocity (m/s); zero for a static obstacle.
    pub velocity: Point,
    /// Radius (m; 0 for a point).
    pub radius: f64,
}

impl ObstacleEstimate {
    /// A static obstacle at `at`.
    pub fn fixed(at: Point, radius: f64) -> Self {
        ObstacleEstimate { at, velocity: Point::zeros(), radius }
    }

    /// What a sensor sampling every `dt` would report of a scripted obstacle
    /// at time `t`: its position, and its velocity by a backward difference
    /// over `dt` (forward at t = 0). Used where the script itself stands in
    /// for the obstacle service (simulated-time tests, profiling).
    pub fn sampled(o: &MovingObstacle, t: f64, dt: f64) -> Self {
        let p = o.position(t);
        let velocity = if t > 0.0 { (p - o.position((t - dt).max(0.0))) / dt } else { (o.position(dt) - p) / dt };
        ObstacleEstimate { at: p, velocity, radius: o.radius }
    }

    /// The obstacle as a [`MovingObstacle`] in absolute time: at `at` at time
    /// `t_now`, moving with constant velocity until `t_now + horizon`, then held.
    pub fn predict(&self, t_now: f64, horizon: f64) -> MovingObstacle {
        let end = self.at + self.velocity * horizon;
        if t_now <= 0.0 {
            // Before the first waypoint a MovingObstacle moves from `at` at t = 0.
            return MovingObstacle { at: self.at, radius: self.radius, path: vec![(horizon.max(1e-9), end)] };
        }
        MovingObstacle {
            at: self.at - self.velocity * t_now,
            radius: self.radius,
            path: vec![(t_now, self.at), (t_now + horizon, end)],
        }
    }
}

/// Whether a solve that started from `planned` obstacle data is made stale by
/// `fresh` data: an obstacle count change, or any obstacle whose predicted
/// position over the horizon differs by more than `distance` (m).
pub fn is_stale(
    planned: &[ObstacleEstimate],
    fresh: &[ObstacleEstimate],
    dt: f64,
    horizon: f64,
    distance: f64,
) -> bool {
    if planned.len() != fresh.len() {
        return true;
    }
    planned.iter().zip(fresh).any(|(p, f)| {
        // Compare where each says the obstacle is now and at the horizon's end.
        let now_p = p.at + p.velocity * dt;
        let end_p = p.at + p.velocity * (dt + horizon);
        let end_f = f.at + f.velocity * horizon;
        (now_p - f.at).norm() > distance || (end_p - end_f).norm() > distance || (p.radius - f.radius).abs() > distance
    })
}
