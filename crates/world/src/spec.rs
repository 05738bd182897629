//! Obstacle specs from the command line (`circle:`, `walk:`, `point:`,
//! `cross:`, `roam:`),
//! added to a script by [`ObstacleScript::add_spec`].

use horizon_arm::Point;
use horizon_messages::MAX_OBSTACLES;
use horizon_scenario::MovingObstacle;

use crate::{random_walk, Motion, ObstacleScript, Scripted};

/// Why a script spec was refused: a message naming the spec and the problem.
#[derive(Debug, Clone, PartialEq)]
pub struct SpecError(pub String);
impl std::fmt::Display for SpecError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for SpecError {}

impl ObstacleScript {
    /// Adds an obstacle from a spec:
    /// * `circle:CX,CY,ORBIT,PERIOD[,RADIUS[,PHASE]]`
    /// * `walk:SEED,X,Y,STEP[,RADIUS[,KNOT_DT[,DURATION]]]` — a random walk
    ///   from (X, Y) with knots every KNOT_DT s (default 0.5) whose steps are
    ///   uniform in [−STEP, STEP]² (m), for DURATION s (default 120).
    /// * `point:X,Y[,RADIUS]` — a static obstacle.
    /// * `cross:AX,AY,BX,BY,PERIOD[,RADIUS[,PHASE]]` — back and forth
    ///   between A and B, one round trip per PERIOD s, PHASE in [0, 1) of
    ///   it done at t = 0; without end.
    /// * `roam:SEED,CX,CY,EXTENT,KNOT_DT[,RADIUS]` — a seeded random roam
    ///   in the disk of radius EXTENT around (CX, CY), a new random knot
    ///   every KNOT_DT s; without end, in constant memory.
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
            "cross" => {
                need(5)?;
                let (period, phase) = (args[4], arg(6, 0.0));
                if period <= 0.0 || !(0.0..1.0).contains(&phase) {
                    return Err(SpecError(format!("{spec:?}: period must be > 0 and phase in [0, 1)")));
                }
                Scripted {
                    motion: Motion::Cross {
                        a: Point::new(args[0], args[1]),
                        b: Point::new(args[2], args[3]),
                        period,
                        phase,
                    },
                    radius: radius(5)?,
                }
            }
            "roam" => {
                need(5)?;
                let (extent, knot_dt) = (args[3], args[4]);
                if extent < 0.0 || knot_dt <= 0.0 || args[0] < 0.0 || args[0].fract() != 0.0 {
                    return Err(SpecError(format!(
                        "{spec:?}: SEED must be a whole number >= 0, EXTENT >= 0 and KNOT_DT > 0"
                    )));
                }
                Scripted {
                    motion: Motion::Roam {
                        seed: args[0] as u64,
                        center: Point::new(args[1], args[2]),
                        extent,
                        knot_dt,
                    },
                    radius: radius(5)?,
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
            other => {
                return Err(SpecError(format!(
                    "{spec:?}: unknown obstacle kind {other:?} (circle, walk, point, cross, roam)"
                )))
            }
        };
        if self.obstacles.len() >= MAX_OBSTACLES {
            return Err(SpecError(format!("at most {MAX_OBSTACLES} obstacles")));
        }
        self.obstacles.push(s);
        Ok(())
    }
}
