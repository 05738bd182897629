//! [`TrueWorld`]: the obstacles the plant judges collisions against — the
//! experiment's [`ObstacleScript`] evaluated at the plant's run time, or,
//! when the set's world comes from outside (`[obstacles] external = true`
//! in the graph: no scripted obstacle source, an external publisher on
//! `world/obstacles`), the newest obstacle set observed on that topic.
//!
//! An observed set is the world's own statement of where its obstacles are
//! at its run time `t` and how fast they move; between sets the plant moves
//! each obstacle on with its velocity, for at most [`MAX_EXTRAPOLATION_S`]
//! (a publisher that stops leaves its obstacles where they were then).
//! Before the first set there are no obstacles to collide with: the plant
//! cannot judge what it has not been told. A set that lies (a count past
//! the capacity, a NaN or an infinity, a negative radius) is refused and
//! counted, the previous one kept.

use horizon_arm::Obstacle;
use horizon_messages::{ObstacleSet, ObstacleState, MAX_OBSTACLES};
use horizon_world::ObstacleScript;

/// Longest time (s) an observed obstacle is moved on with its velocity past
/// its set's run time: 25 periods of a 100 Hz publisher, the planner's
/// world timeout.
pub const MAX_EXTRAPOLATION_S: f64 = 0.25;

/// Where the plant's true obstacles come from.
#[derive(Clone, Debug)]
pub enum TrueWorld {
    /// The experiment's script (the built-in obstacle source publishes the same).
    Script(ObstacleScript),
    /// The newest sound set observed on `world/obstacles` (boxed at set-up:
    /// 680 bytes beside the script's 24; taking a set writes into it).
    Observed(Box<Observed>),
}

/// The newest sound observed obstacle set (no allocation).
#[derive(Clone, Copy, Debug, Default)]
pub struct Observed {
    /// Run time of the set (s).
    pub t: f64,
    /// Obstacles in it.
    pub count: usize,
    /// The obstacles (the first `count`).
    pub obstacles: [ObstacleState; MAX_OBSTACLES],
    /// Sets taken.
    pub taken: u64,
    /// Sets refused (a lie).
    pub refused: u64,
}

impl Observed {
    /// Takes `set` if it is sound; returns whether it was taken.
    pub fn take(&mut self, set: &ObstacleSet) -> bool {
        let count = set.count as usize;
        let sound = count <= MAX_OBSTACLES
            && set.t.is_finite()
            && set.obstacles[..count.min(MAX_OBSTACLES)]
                .iter()
                .all(|o| [o.x, o.y, o.vx, o.vy, o.radius].iter().all(|v| v.is_finite()) && o.radius >= 0.0);
        if !sound {
            self.refused += 1;
            return false;
        }
        self.t = set.t;
        self.count = count;
        self.obstacles = set.obstacles;
        self.taken += 1;
        true
    }
}

impl TrueWorld {
    /// The obstacles at run time `t`, into `out` (no allocation); returns how many.
    pub fn obstacles_at(&self, t: f64, out: &mut [Obstacle; MAX_OBSTACLES]) -> usize {
        match self {
            TrueWorld::Script(s) => s.obstacles_at(t, out),
            TrueWorld::Observed(w) => {
                let dt = (t - w.t).clamp(0.0, MAX_EXTRAPOLATION_S);
                for (o, s) in out.iter_mut().zip(&w.obstacles[..w.count]) {
                    *o = Obstacle::round(s.x + s.vx * dt, s.y + s.vy * dt, s.radius);
                }
                w.count
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn set(t: f64, o: ObstacleState) -> ObstacleSet {
        let mut s = ObstacleSet { t, count: 1, ..Default::default() };
        s.obstacles[0] = o;
        s
    }

    #[test]
    fn observed_obstacles_move_on_with_their_velocity_for_a_bounded_time() {
        let mut w = Observed::default();
        assert!(w.take(&set(1.0, ObstacleState { x: 0.5, y: 0.0, vx: 1.0, vy: 0.0, radius: 0.1 })));
        let world = TrueWorld::Observed(Box::new(w));
        let mut out = [Obstacle::point(0.0, 0.0); MAX_OBSTACLES];
        assert_eq!(world.obstacles_at(1.1, &mut out), 1);
        assert!((out[0].at.x - 0.6).abs() < 1e-12);
        world.obstacles_at(9.0, &mut out);
        assert!((out[0].at.x - (0.5 + MAX_EXTRAPOLATION_S)).abs() < 1e-12, "extrapolation is bounded");
        world.obstacles_at(0.5, &mut out);
        assert!((out[0].at.x - 0.5).abs() < 1e-12, "never moved backwards");
    }

    #[test]
    fn a_lying_set_is_refused_and_the_previous_one_kept() {
        let mut w = Observed::default();
        let good = ObstacleState { x: 0.5, y: 0.0, vx: 0.0, vy: 0.0, radius: 0.1 };
        assert!(w.take(&set(1.0, good)));
        assert!(!w.take(&set(1.1, ObstacleState { x: f64::NAN, ..good })));
        assert!(!w.take(&set(1.1, ObstacleState { radius: -1.0, ..good })));
        let mut many = set(1.1, good);
        many.count = 99;
        assert!(!w.take(&many));
        assert_eq!((w.taken, w.refused, w.t), (1, 3, 1.0));
        assert_eq!(TrueWorld::Observed(Box::default()).obstacles_at(0.0, &mut [Obstacle::point(0.0, 0.0); 16]), 0);
    }
}
