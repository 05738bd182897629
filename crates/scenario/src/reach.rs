//! When a goal counts as reached and as held: one definition for
//! `horizon run`'s `goal_reached` / `time_to_goal` and early stop, and the
//! planner's `reached` goal status.

/// Reached: every joint within this of the goal (rad) …
pub const REACH_TOLERANCE: f64 = 0.02;
/// … and within this of the goal's velocity (rad/s; at rest for a goal at rest).
pub const REST_SPEED: f64 = 0.05;
/// Held: once reached, every joint stays within this of the goal (rad);
/// further, the goal is left (and must be reached again).
pub const HOLD_TOLERANCE: f64 = 0.05;

/// The largest joint distance |q − goal| (rad) over the joints given.
pub fn distance(q: &[f64], goal: &[f64]) -> f64 {
    q.iter().zip(goal).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max)
}

/// Whether (q, q̇) is at the goal (goal_qd: the goal's velocity, zero for rest).
pub fn at_goal(q: &[f64], qd: &[f64], goal: &[f64], goal_qd: &[f64]) -> bool {
    distance(q, goal) < REACH_TOLERANCE && distance(qd, goal_qd) < REST_SPEED
}

/// Whether a reached goal has been left (q further than [`HOLD_TOLERANCE`]).
pub fn left_goal(q: &[f64], goal: &[f64]) -> bool {
    distance(q, goal) > HOLD_TOLERANCE
}

/// Follows a state stream: the time the goal was reached, kept while it is
/// held and forgotten when it is left.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Reach {
    /// Run time it was (last) reached, while held since.
    pub since: Option<f64>,
}

impl Reach {
    /// Takes the state at time `t`; returns the time the goal has been held since.
    pub fn update(&mut self, t: f64, q: &[f64], qd: &[f64], goal: &[f64], goal_qd: &[f64]) -> Option<f64> {
        match self.since {
            None if at_goal(q, qd, goal, goal_qd) => self.since = Some(t),
            Some(_) if left_goal(q, goal) => self.since = None,
            _ => {}
        }
        self.since
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reached_at_rest_held_within_the_band_and_left_beyond_it() {
        let (g, z) = ([1.0, 0.5], [0.0, 0.0]);
        let mut r = Reach::default();
        assert_eq!(r.update(0.0, &[0.9, 0.5], &z, &g, &z), None);
        assert_eq!(r.update(0.1, &[0.99, 0.5], &[0.1, 0.0], &g, &z), None, "moving is not reached");
        assert_eq!(r.update(0.2, &[0.99, 0.5], &z, &g, &z), Some(0.2));
        assert_eq!(r.update(0.3, &[1.04, 0.5], &[0.3, 0.0], &g, &z), Some(0.2), "held within 0.05 rad");
        assert_eq!(r.update(0.4, &[1.06, 0.5], &z, &g, &z), None, "left beyond 0.05 rad");
        assert!(at_goal(&[1.0, 0.5], &[0.5, 0.0], &g, &[0.5, 0.0]), "a goal with a velocity");
    }
}
