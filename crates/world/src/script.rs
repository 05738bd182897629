//! [`ObstacleScript`]: every obstacle of a run as a function of run time,
//! evaluated for the plant ([`ObstacleScript::obstacles_at`]) and for the
//! obstacle message ([`ObstacleScript::set_at`]).

use horizon_arm::Obstacle;
use horizon_messages::{Header, ObstacleSet, ObstacleState, MAX_OBSTACLES};
use horizon_scenario::Scenario;

use crate::{Motion, Scripted};

/// All obstacles of a run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ObstacleScript {
    /// The obstacles, in the order of the experiment file, then of the specs.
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
    /// Number of obstacles.
    pub fn len(&self) -> usize {
        self.obstacles.len()
    }
    /// Whether the run has no obstacles.
    pub fn is_empty(&self) -> bool {
        self.obstacles.is_empty()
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
