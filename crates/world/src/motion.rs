//! How one scripted obstacle moves ([`Motion`]) and where it is and how fast
//! it goes at a run time ([`Scripted`]).

use horizon_arm::Point;
use horizon_scenario::MovingObstacle;
use rand::{Rng, SeedableRng};

/// How one obstacle moves.
#[derive(Clone, Debug, PartialEq)]
pub enum Motion {
    /// Static or piecewise-linear waypoints (from the experiment file).
    Path(MovingObstacle),
    /// Uniform motion on a circle.
    Circle {
        /// Centre of the orbit (m).
        center: Point,
        /// Radius of the orbit (m).
        orbit: f64,
        /// Time of one revolution (s), > 0.
        period: f64,
        /// Angle on the orbit at t = 0 (rad).
        phase: f64,
    },
    /// A walk through knots, linear between them; held after the last.
    Walk {
        /// The positions at t = 0, `knot_dt`, 2·`knot_dt`, … (m).
        knots: Vec<Point>,
        /// Time between knots (s), > 0.
        knot_dt: f64,
    },
}

/// One scripted obstacle.
#[derive(Clone, Debug, PartialEq)]
pub struct Scripted {
    /// How it moves.
    pub motion: Motion,
    /// Its radius (m; 0 for a point), constant over the run.
    pub radius: f64,
}

impl Scripted {
    /// Position at run time t.
    pub fn position(&self, t: f64) -> Point {
        match &self.motion {
            Motion::Path(m) => m.position(t),
            Motion::Circle { center, orbit, period, phase } => {
                let a = phase + 2.0 * std::f64::consts::PI * t / period;
                center + Point::new(a.cos(), a.sin()) * *orbit
            }
            Motion::Walk { knots, knot_dt } => {
                let x = (t / knot_dt).max(0.0);
                let k = x.floor() as usize;
                if k + 1 >= knots.len() {
                    return *knots.last().expect("a walk has knots");
                }
                let s = x - k as f64;
                knots[k] + (knots[k + 1] - knots[k]) * s
            }
        }
    }
    /// Velocity at run time t (of the segment t lies in).
    pub fn velocity(&self, t: f64) -> Point {
        match &self.motion {
            Motion::Circle { orbit, period, phase, .. } => {
                let w = 2.0 * std::f64::consts::PI / period;
                let a = phase + w * t;
                Point::new(-a.sin(), a.cos()) * (orbit * w)
            }
            _ => {
                let eps = 1e-6;
                (self.position(t + eps) - self.position(t)) / eps
            }
        }
    }
}

/// A seeded random walk (setup-time: allocates its knots).
pub fn random_walk(seed: u64, start: Point, step: f64, knot_dt: f64, duration: f64) -> Motion {
    let mut rng = rand::rngs::SmallRng::seed_from_u64(seed);
    let count = (duration / knot_dt).ceil() as usize + 1;
    let mut knots = Vec::with_capacity(count);
    let mut p = start;
    knots.push(p);
    for _ in 1..count {
        p += Point::new(rng.random_range(-step..=step), rng.random_range(-step..=step));
        knots.push(p);
    }
    Motion::Walk { knots, knot_dt }
}
