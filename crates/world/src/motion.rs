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
    /// Back and forth on the segment `a`–`b` at constant speed (a
    /// crossing of the workspace, forever): at `a` at t = −phase·period,
    /// at `b` half a period later. A pure function of t, no memory.
    Cross {
        /// One end (m).
        a: Point,
        /// The other end (m).
        b: Point,
        /// Time of one round trip a → b → a (s), > 0.
        period: f64,
        /// Fraction of a round trip already done at t = 0, in [0, 1).
        phase: f64,
    },
    /// A seeded random roam without end: knot k (at t = k·`knot_dt`) is a
    /// point drawn uniformly in the disk of radius `extent` around
    /// `center` from (`seed`, k) alone by a counter-based hash, linear
    /// between knots. Every process given the same seed gets the same
    /// motion, and the memory is constant however long the run (no knots
    /// are stored): the walk for soaks of an hour and more.
    Roam {
        /// The seed.
        seed: u64,
        /// Centre of the region (m).
        center: Point,
        /// Radius of the region (m), ≥ 0.
        extent: f64,
        /// Time between knots (s), > 0.
        knot_dt: f64,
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
            Motion::Cross { a, b, period, phase } => {
                let u = (t / period + phase).rem_euclid(1.0);
                // 0 → 1 over the first half, back to 0 over the second.
                let s = if u < 0.5 { 2.0 * u } else { 2.0 - 2.0 * u };
                a + (b - a) * s
            }
            Motion::Roam { seed, center, extent, knot_dt } => {
                let x = (t / knot_dt).max(0.0);
                let k = x.floor() as u64;
                let (p, q) = (roam_knot(*seed, k, *center, *extent), roam_knot(*seed, k + 1, *center, *extent));
                p + (q - p) * (x - k as f64)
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

/// SplitMix64's finaliser: a well-mixed 64-bit value of `x`.
fn mix(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^ (x >> 31)
}

/// Knot `k` of a roam: uniform in the disk (radius √u for a uniform area).
fn roam_knot(seed: u64, k: u64, center: Point, extent: f64) -> Point {
    let h1 = mix(seed ^ mix(k.wrapping_mul(2)));
    let h2 = mix(seed ^ mix(k.wrapping_mul(2) + 1));
    let unit = |h: u64| (h >> 11) as f64 / (1u64 << 53) as f64;
    let (r, a) = (extent * unit(h1).sqrt(), 2.0 * std::f64::consts::PI * unit(h2));
    center + Point::new(a.cos(), a.sin()) * r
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
