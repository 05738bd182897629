//! # horizon-world — the obstacle script of an experiment
//!
//! An [`ObstacleScript`] says where every obstacle is at every run time t
//! (seconds since the run's epoch). It is a pure function of t, so the
//! obstacle service (which publishes it at 100 Hz) and the plant (which
//! computes the *true* clearance of the executed motion) evaluate the very
//! same obstacles at the very same time without talking to each other.
//!
//! Motions:
//! * [`Motion::Path`]: the experiment file's obstacles — static,
//!   piecewise-linear waypoints (`horizon_scenario::MovingObstacle::position`),
//!   or a CSV replay (`csv = "FILE"`, rows t, x, y[, radius], read and checked
//!   by `horizon_scenario` at load time and turned into the same waypoints:
//!   linear between rows, the last row held);
//! * [`Motion::Circle`]: uniform motion on a circle (`circle:` spec);
//! * [`Motion::Walk`]: a seeded random walk. Its knots are drawn once at
//!   setup from the seed (so every process that is given the same seed gets
//!   the same walk) and interpolated linearly (`walk:` spec).
//!
//! Velocities are published with the positions so that the planner can
//! predict each obstacle with constant velocity over its horizon.
//!
//! [`experiment`] loads the experiment every service of a run is given:
//! a TOML file through `horizon_scenario::load`, or a built-in one by name.

use horizon_arm::{Obstacle, Point};
use horizon_messages::{Header, ObstacleSet, ObstacleState, MAX_OBSTACLES};
use horizon_scenario::{MovingObstacle, Scenario};
use rand::{Rng, SeedableRng};

/// How one obstacle moves.
#[derive(Clone, Debug, PartialEq)]
pub enum Motion {
    /// Static or piecewise-linear waypoints (from the experiment file).
    Path(MovingObstacle),
    /// Centre, orbit radius, period (s), phase (rad) at t = 0.
    Circle { center: Point, orbit: f64, period: f64, phase: f64 },
    /// Knots every `knot_dt` seconds from t = 0; held after the last.
    Walk { knots: Vec<Point>, knot_dt: f64 },
}

/// One scripted obstacle.
#[derive(Clone, Debug, PartialEq)]
pub struct Scripted {
    pub motion: Motion,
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

/// Why a script spec was refused.
#[derive(Debug, Clone, PartialEq)]
pub struct SpecError(pub String);
impl std::fmt::Display for SpecError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for SpecError {}

/// All obstacles of a run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ObstacleScript {
    pub obstacles: Vec<Scripted>,
}

impl ObstacleScript {
    /// The experiment file's obstacles.
    pub fn from_scenario(s: &Scenario) -> ObstacleScript {
        ObstacleScript {
            obstacles: s
                .obstacles
                .iter()
                .map(|o| Scripted { motion: Motion::Path(o.clone()), radius: o.radius })
                .collect(),
        }
    }
    pub fn len(&self) -> usize {
        self.obstacles.len()
    }
    pub fn is_empty(&self) -> bool {
        self.obstacles.is_empty()
    }

    /// Adds an obstacle from a spec:
    /// * `circle:CX,CY,ORBIT,PERIOD[,RADIUS[,PHASE]]`
    /// * `walk:SEED,X,Y,STEP[,RADIUS[,KNOT_DT[,DURATION]]]` — a random walk
    ///   from (X, Y) with knots every KNOT_DT s (default 0.5) whose steps are
    ///   uniform in [−STEP, STEP]² (m), for DURATION s (default 120).
    /// * `point:X,Y[,RADIUS]` — a static obstacle.
    pub fn add_spec(&mut self, spec: &str) -> Result<(), SpecError> {
        let (kind, rest) = spec.split_once(':').ok_or_else(|| SpecError(format!("{spec:?}: expected KIND:ARGS")))?;
        let args: Vec<f64> = rest
            .split(',')
            .map(|a| a.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| SpecError(format!("{spec:?}: {e}")))?;
        if args.iter().any(|a| !a.is_finite()) {
            return Err(SpecError(format!("{spec:?}: every argument must be finite")));
        }
        let arg = |i: usize, default: f64| args.get(i).copied().unwrap_or(default);
        let need = |k: usize| {
            if args.len() < k {
                Err(SpecError(format!("{spec:?}: {kind} needs at least {k} numbers, got {}", args.len())))
            } else {
                Ok(())
            }
        };
        let radius = |i: usize| -> Result<f64, SpecError> {
            let r = arg(i, 0.0);
            if r < 0.0 {
                Err(SpecError(format!("{spec:?}: radius must be >= 0")))
            } else {
                Ok(r)
            }
        };
        let s = match kind {
            "circle" => {
                need(4)?;
                if arg(3, 0.0) <= 0.0 {
                    return Err(SpecError(format!("{spec:?}: period must be > 0")));
                }
                Scripted {
                    motion: Motion::Circle {
                        center: Point::new(args[0], args[1]),
                        orbit: args[2],
                        period: args[3],
                        phase: arg(5, 0.0),
                    },
                    radius: radius(4)?,
                }
            }
            "walk" => {
                need(4)?;
                let knot_dt = arg(5, 0.5);
                let duration = arg(6, 120.0);
                if knot_dt <= 0.0 || duration <= 0.0 {
                    return Err(SpecError(format!("{spec:?}: knot_dt and duration must be > 0")));
                }
                Scripted {
                    motion: random_walk(args[0] as u64, Point::new(args[1], args[2]), args[3], knot_dt, duration),
                    radius: radius(4)?,
                }
            }
            "point" => {
                need(2)?;
                Scripted {
                    motion: Motion::Path(MovingObstacle {
                        at: Point::new(args[0], args[1]),
                        radius: arg(2, 0.0),
                        path: vec![],
                    }),
                    radius: radius(2)?,
                }
            }
            other => return Err(SpecError(format!("{spec:?}: unknown obstacle kind {other:?} (circle, walk, point)"))),
        };
        if self.obstacles.len() >= MAX_OBSTACLES {
            return Err(SpecError(format!("at most {MAX_OBSTACLES} obstacles")));
        }
        self.obstacles.push(s);
        Ok(())
    }

    /// The obstacles at run time t, into `out` (no allocation); returns how many.
    pub fn obstacles_at(&self, t: f64, out: &mut [Obstacle; MAX_OBSTACLES]) -> usize {
        let m = self.obstacles.len().min(MAX_OBSTACLES);
        for (o, s) in out.iter_mut().zip(&self.obstacles[..m]) {
            *o = Obstacle { at: s.position(t), radius: s.radius };
        }
        m
    }

    /// The message for run time t (no allocation).
    pub fn set_at(&self, t: f64, header: Header) -> ObstacleSet {
        let mut set = ObstacleSet { header, t, ..Default::default() };
        let m = self.obstacles.len().min(MAX_OBSTACLES);
        for (o, s) in set.obstacles.iter_mut().zip(&self.obstacles[..m]) {
            let (p, v) = (s.position(t), s.velocity(t));
            *o = ObstacleState { x: p.x, y: p.y, vx: v.x, vy: v.y, radius: s.radius };
        }
        set.count = m as u32;
        set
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

/// Loading the experiment of a run.
pub mod experiment {
    use horizon_scenario::Scenario;

    /// A small, safe experiment for tests: the thesis's 2-link arm (Table
    /// 4.1), gravity off, from (0, π/3) to (π/4, π/4), one obstacle far from
    /// the arm's reach moving slowly, and one static round obstacle.
    pub const BUILTIN_SAFE: &str = r#"
name = "builtin:safe — thesis arm, obstacles out of reach"

[arm]
name = "two-link (thesis Table 4.1)"
gravity = 0.0

[[arm.link]]
length = 0.32
mass = 9.244
inertia = 0.2097
com = 0.16
ellipse = { center = 0.16, a = 0.256821, b = 0.094144 }
q = [-3.1416, 3.1416]
qd = [-10.0, 10.0]
tau = [-30.0, 30.0]

[[arm.link]]
length = 0.21
mass = 3.529
inertia = 0.0206
com = 0.046
ellipse = { center = 0.083545, a = 0.173652, b = 0.064171 }
q = [-3.1416, 3.1416]
qd = [-10.0, 10.0]
tau = [-6.0, 6.0]

[task]
duration = 2.0
start = { q = [0.0, 1.0471976], qd = [0.0, 0.0] }
goal = { q = [0.7853982, 0.7853982], qd = [0.0, 0.0] }
w_u = 1.0
w_e = 0.0

[[obstacle]]
at = [-0.9, -0.9]
radius = 0.0
path = [[1.0, -0.9, -0.8], [2.0, -0.8, -0.8]]

[[obstacle]]
at = [0.9, -0.9]
radius = 0.05

[rhc]
prediction = 0.6
control = 0.3
nodes = 16

[run]
duration = 3.0
"#;

    /// The names of the built-in experiments.
    pub const BUILTINS: [&str; 1] = ["builtin:safe"];

    /// Loads `spec`: `builtin:NAME`, or a TOML file through
    /// `horizon_scenario::load` (errors name the file and the key).
    pub fn load(spec: &str) -> Result<Scenario, String> {
        match spec {
            "builtin:safe" => horizon_scenario::load_str(BUILTIN_SAFE, "builtin-safe.toml").map_err(|e| e.to_string()),
            s if s.starts_with("builtin:") => Err(format!("unknown built-in experiment {s:?} (have {BUILTINS:?})")),
            path => horizon_scenario::load(path).map_err(|e| e.to_string()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_experiment_loads() {
        let s = experiment::load("builtin:safe").unwrap();
        assert_eq!(s.arm.n(), 2);
        assert_eq!(s.obstacles.len(), 2);
        assert!(s.rhc.is_some() && s.run.is_some());
        assert!(experiment::load("builtin:nope").is_err());
        assert!(experiment::load("/nonexistent/x.toml").unwrap_err().contains("x.toml"));
    }

    #[test]
    fn shipped_experiments_load_and_script_cleanly() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/experiments");
        let mut count = 0;
        for entry in std::fs::read_dir(&dir).expect("data/experiments") {
            let path = entry.unwrap().path();
            if path.extension().and_then(|e| e.to_str()) != Some("toml") {
                continue;
            }
            let s = experiment::load(path.to_str().unwrap()).unwrap_or_else(|e| panic!("{e}"));
            assert!(s.run.is_some() && s.rhc.is_some(), "{}: an experiment has [rhc] and [run]", path.display());
            let script = ObstacleScript::from_scenario(&s);
            for k in 0..=60 {
                let set = script.set_at(k as f64 * 0.1, Header::default());
                assert_eq!(set.count as usize, s.obstacles.len().min(MAX_OBSTACLES));
                for o in set.active() {
                    assert!([o.x, o.y, o.vx, o.vy, o.radius].iter().all(|v| v.is_finite()), "{}", path.display());
                }
                // The published positions are the loader's own MovingObstacle::position.
                for (o, m) in set.active().iter().zip(&s.obstacles) {
                    assert_eq!(Point::new(o.x, o.y), m.position(k as f64 * 0.1));
                }
            }
            count += 1;
        }
        assert!(count >= 1, "no experiment files in {}", dir.display());
    }

    #[test]
    fn csv_replay_is_published_with_its_positions_and_velocities() {
        let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/experiments/csv-replay.toml");
        let s = experiment::load(file.to_str().unwrap()).unwrap();
        let script = ObstacleScript::from_scenario(&s);
        // Rows 0.1 s apart (data/obstacles/crossing.csv): halfway between
        // rows 1 and 2 the position is their mean, the velocity their slope.
        let m = &s.obstacles[0];
        let (p1, p2) = (m.path[1].1, m.path[2].1);
        let set = script.set_at(0.15, Header::default());
        let o = set.obstacles[0];
        assert!((Point::new(o.x, o.y) - (p1 + p2) / 2.0).norm() < 1e-12, "{o:?}");
        let v = (p2 - p1) / 0.1;
        assert!((Point::new(o.vx, o.vy) - v).norm() < 1e-6, "{o:?} vs {v:?}");
        assert_eq!(o.radius, 0.02);
        // After the last row (t = 3 s): held, at rest.
        let o = script.set_at(4.0, Header::default()).obstacles[0];
        assert_eq!((o.x, o.y, o.vx, o.vy), (0.47, -0.6, 0.0, 0.0));
    }

    #[test]
    fn paths_circles_and_walks() {
        let s = experiment::load("builtin:safe").unwrap();
        let mut script = ObstacleScript::from_scenario(&s);
        script.add_spec("circle:0.5,0.0,0.1,2.0,0.02").unwrap();
        script.add_spec("walk:42,0.3,0.3,0.02").unwrap();
        assert!(script.add_spec("circle:1,2").is_err());
        assert!(script.add_spec("blob:1,2").is_err());
        assert_eq!(script.len(), 4);
        // Waypoint path: linear from `at` to the first waypoint over 1 s.
        let set = script.set_at(0.5, Header::default());
        assert_eq!(set.count, 4);
        let o = set.obstacles[0];
        assert!((o.y - (-0.85)).abs() < 1e-9 && (o.vy - 0.1).abs() < 1e-6, "{o:?}");
        // Circle: speed = orbit · 2π / period.
        let c = set.obstacles[2];
        assert!(((c.vx * c.vx + c.vy * c.vy).sqrt() - 0.1 * std::f64::consts::PI).abs() < 1e-9);
        assert!((((c.x - 0.5).powi(2) + c.y.powi(2)).sqrt() - 0.1).abs() < 1e-12);
        // Same seed, same walk; the walk moves.
        let mut again = ObstacleScript::default();
        again.add_spec("walk:42,0.3,0.3,0.02").unwrap();
        assert_eq!(again.obstacles[0].position(7.3), script.obstacles[3].position(7.3));
        assert_ne!(again.obstacles[0].position(7.3), Point::new(0.3, 0.3));
        // Plant view agrees with the message.
        let mut out = [Obstacle::point(0.0, 0.0); MAX_OBSTACLES];
        assert_eq!(script.obstacles_at(0.5, &mut out), 4);
        assert_eq!(out[2].at, Point::new(c.x, c.y));
    }
}
