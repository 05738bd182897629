//! Goals from outside (`plan/goal`): what the planner checks before a
//! [`Goal`] becomes its task ([`check_goal`]), and [`Goals`], the book of the
//! goal being pursued — which goal is newest, when it is reached
//! ([`horizon_scenario::reach`], the criterion of `horizon run`'s report),
//! when its deadline has passed, and the counts for the planner's summary.
//! No I/O: the planner service turns the decisions into
//! [`GoalStatus`](horizon_messages::GoalStatus) messages.

use horizon_arm::{Arm, Joints, Obstacle};
use horizon_messages::{goal_state, Goal, MAX_JOINTS};
use horizon_scenario::reach;

/// Why a goal was refused: its [`goal_state`] code and the reason in words.
#[derive(Clone, Debug, PartialEq)]
pub struct Refusal {
    /// [`goal_state::REFUSED_INVALID`], [`goal_state::REFUSED_COLLISION`] or
    /// [`goal_state::REFUSED_UNREACHABLE`].
    pub state: u32,
    /// What was wrong, for the planner's log.
    pub reason: String,
}

fn refuse(state: u32, reason: String) -> Refusal {
    Refusal { state, reason }
}

/// A goal that passed [`check_goal`]: target (q, q̇) as the arm's joints.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Target {
    /// Target joint angles (rad; zero past n).
    pub q: Joints,
    /// Target joint velocities (rad/s; zero for a goal at rest).
    pub qd: Joints,
}

/// What a goal is checked against.
#[derive(Clone, Debug)]
pub struct GoalCheck {
    /// The arm (joint count, joint and velocity limits, link geometry).
    pub arm: Arm,
    /// The obstacles where they come to rest (the experiment's tracks at
    /// their end), each radius already enlarged by the planner's safety
    /// margin: a target inside that margin could never be held by plans
    /// that keep it.
    pub resting: Vec<Obstacle>,
}

/// Checks a received goal, in this order:
///
/// 1. **invalid** ([`goal_state::REFUSED_INVALID`]): goal id 0, a joint count
///    other than the arm's, a non-finite angle, velocity or deadline, a
///    target angle outside the joint's limits or a velocity outside its
///    velocity limits;
/// 2. **collision** ([`goal_state::REFUSED_COLLISION`]): a link's ellipse
///    at the target reaches into an obstacle where it comes to rest;
/// 3. **unreachable** ([`goal_state::REFUSED_UNREACHABLE`]): the deadline
///    has passed at `now_ns`, or (given the arm's angles `q_now`) some
///    joint is further from its target than its velocity limit covers in
///    the time left.
pub fn check_goal(c: &GoalCheck, g: &Goal, q_now: Option<&[f64]>, now_ns: u64) -> Result<Target, Refusal> {
    let n = c.arm.n();
    let invalid = |r: String| refuse(goal_state::REFUSED_INVALID, r);
    if g.goal_id == 0 {
        return Err(invalid("goal id 0 (a zeroed message)".into()));
    }
    if g.n as usize != n || n > MAX_JOINTS {
        return Err(invalid(format!("{} joint angles for an arm of {n} joints", g.n)));
    }
    let has_qd = g.has_qd();
    for i in 0..n {
        if !g.q[i].is_finite() || (has_qd && !g.qd[i].is_finite()) {
            return Err(invalid(format!("joint {}: a non-finite target", i + 1)));
        }
        let l = c.arm.link(i);
        if !l.q.contains(g.q[i], 0.0) {
            return Err(invalid(format!(
                "joint {}: angle {} outside its limits [{}, {}] rad",
                i + 1,
                g.q[i],
                l.q.lo,
                l.q.hi
            )));
        }
        if has_qd && !l.qd.contains(g.qd[i], 0.0) {
            return Err(invalid(format!(
                "joint {}: velocity {} outside its limits [{}, {}] rad/s",
                i + 1,
                g.qd[i],
                l.qd.lo,
                l.qd.hi
            )));
        }
    }
    let q = Joints::from_fn(|i, _| if i < n { g.q[i] } else { 0.0 });
    let qd = Joints::from_fn(|i, _| if i < n && has_qd { g.qd[i] } else { 0.0 });
    for (j, o) in c.resting.iter().enumerate() {
        for link in 0..n {
            let h = c.arm.link_clearance(&q, link, o);
            if h < 0.0 {
                return Err(refuse(
                    goal_state::REFUSED_COLLISION,
                    format!(
                        "link {} at the target reaches into obstacle {} (at ({:.3}, {:.3}) m, radius {:.3} m with the margin)",
                        link + 1,
                        j + 1,
                        o.at.x,
                        o.at.y,
                        o.radius
                    ),
                ));
            }
        }
    }
    if g.deadline_ns != 0 {
        if g.deadline_ns <= now_ns {
            return Err(refuse(goal_state::REFUSED_UNREACHABLE, "its deadline has passed".into()));
        }
        let left = (g.deadline_ns - now_ns) as f64 * 1e-9;
        if let Some(q_now) = q_now {
            for i in 0..n.min(q_now.len()) {
                let l = c.arm.link(i).qd;
                let speed = l.lo.abs().max(l.hi.abs());
                let d = (g.q[i] - q_now[i]).abs();
                if d > speed * left {
                    return Err(refuse(
                        goal_state::REFUSED_UNREACHABLE,
                        format!(
                            "joint {}: {d:.3} rad to go in {left:.3} s, more than its velocity limit {speed} rad/s covers",
                            i + 1
                        ),
                    ));
                }
            }
        }
    }
    Ok(Target { q, qd })
}

/// The goals the planner has received, by outcome (the planner summary's `goals`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct GoalCounts {
    /// New goals received (a goal seen again — history replay, a relay — is not counted twice).
    pub received: u64,
    /// Accepted (became the task).
    pub accepted: u64,
    /// Refused (invalid, in collision or unreachable).
    pub refused: u64,
    /// Reached.
    pub reached: u64,
    /// Superseded by a newer accepted goal before being reached.
    pub superseded: u64,
    /// Deadline passed unreached.
    pub failed: u64,
}

/// What became of a received goal ([`Goals::receive`]).
#[derive(Clone, Debug, PartialEq)]
pub enum Decision {
    /// Not newer than the newest goal seen (by publish stamp): a copy seen
    /// again, or an older goal arriving late. Nothing to report.
    Ignored,
    /// Refused; the task is unchanged.
    Refused(Refusal),
    /// The new task; `superseded`: the id of the goal it replaces, if that
    /// one was still being pursued.
    Accepted {
        /// The accepted goal's target.
        target: Target,
        /// The goal that was being pursued and is not any more.
        superseded: Option<u64>,
    },
}

/// The goal being pursued.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Active {
    /// Its id.
    pub id: u64,
    /// Its target.
    pub target: Target,
    /// Its deadline (`CLOCK_MONOTONIC` ns, 0: none) and publish stamp.
    pub deadline_ns: u64,
    /// When it was published (`CLOCK_MONOTONIC` ns).
    pub publish_ns: u64,
    /// Whether an outcome (reached or failed) has been reported.
    pub done: bool,
}

/// The book of goals: the newest seen, the one pursued, the counts.
#[derive(Clone, Debug)]
pub struct Goals {
    check: GoalCheck,
    newest_ns: Option<u64>,
    active: Option<Active>,
    counts: GoalCounts,
}

impl Goals {
    /// An empty book for goals checked against `check`.
    pub fn new(check: GoalCheck) -> Goals {
        Goals { check, newest_ns: None, active: None, counts: GoalCounts::default() }
    }

    /// A received goal. Only a goal published after every goal seen so far
    /// is considered (goals are ordered by `header.publish_ns`, so a replayed
    /// history or a relayed copy changes nothing); it is checked
    /// ([`check_goal`]) and, if it passes, becomes the task.
    pub fn receive(&mut self, g: &Goal, q_now: Option<&[f64]>, now_ns: u64) -> Decision {
        if self.newest_ns.is_some_and(|t| g.header.publish_ns <= t) {
            return Decision::Ignored;
        }
        self.newest_ns = Some(g.header.publish_ns);
        self.counts.received += 1;
        match check_goal(&self.check, g, q_now, now_ns) {
            Err(r) => {
                self.counts.refused += 1;
                Decision::Refused(r)
            }
            Ok(target) => {
                self.counts.accepted += 1;
                let superseded = self.active.filter(|a| !a.done).map(|a| a.id);
                if superseded.is_some() {
                    self.counts.superseded += 1;
                }
                self.active = Some(Active {
                    id: g.goal_id,
                    target,
                    deadline_ns: g.deadline_ns,
                    publish_ns: g.header.publish_ns,
                    done: false,
                });
                Decision::Accepted { target, superseded }
            }
        }
    }

    /// Follows the arm's state at `now_ns`: [`goal_state::REACHED`] the first
    /// time the pursued goal is reached ([`reach::at_goal`]),
    /// [`goal_state::FAILED`] when its deadline passes first; each at most
    /// once per goal. The goal stays the task either way (held, or pursued
    /// late).
    pub fn follow(&mut self, q: &[f64], qd: &[f64], now_ns: u64) -> Option<u32> {
        let n = self.check.arm.n();
        let a = self.active.as_mut().filter(|a| !a.done)?;
        let (gq, gqd) = (&a.target.q.as_slice()[..n], &a.target.qd.as_slice()[..n]);
        if reach::at_goal(&q[..n], &qd[..n], gq, gqd) {
            a.done = true;
            self.counts.reached += 1;
            return Some(goal_state::REACHED);
        }
        if a.deadline_ns != 0 && now_ns > a.deadline_ns {
            a.done = true;
            self.counts.failed += 1;
            return Some(goal_state::FAILED);
        }
        None
    }

    /// The goal being pursued, if any.
    pub fn active(&self) -> Option<&Active> {
        self.active.as_ref()
    }

    /// The counts so far.
    pub fn counts(&self) -> GoalCounts {
        self.counts
    }

    /// What goals are checked against.
    pub fn check(&self) -> &GoalCheck {
        &self.check
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use horizon_arm::Point;
    use horizon_messages::{goal_flags, Header};

    fn check() -> GoalCheck {
        // The thesis arm (joints within ±3.1416 rad, ±10 rad/s); an obstacle
        // at rest on the x axis at 0.45 m, inside link 2 stretched out.
        GoalCheck {
            arm: Arm::thesis_two_link(9.81),
            resting: vec![Obstacle { at: Point::new(0.45, 0.0), radius: 0.05 }],
        }
    }

    fn goal(id: u64, publish_ns: u64, q: &[f64]) -> Goal {
        let mut g = Goal { goal_id: id, n: q.len() as u32, ..Default::default() };
        g.header = Header { seq: id, publish_ns, origin_ns: publish_ns };
        g.q[..q.len()].copy_from_slice(q);
        g
    }

    fn state(r: Result<Target, Refusal>) -> u32 {
        match r {
            Ok(_) => goal_state::ACCEPTED,
            Err(r) => r.state,
        }
    }

    #[test]
    fn invalid_goals_are_refused_by_reason() {
        let c = check();
        let ok = goal(1, 10, &[1.0, 0.5]);
        assert_eq!(state(check_goal(&c, &ok, None, 10)), goal_state::ACCEPTED);
        assert_eq!(state(check_goal(&c, &goal(0, 10, &[1.0, 0.5]), None, 10)), goal_state::REFUSED_INVALID);
        assert_eq!(state(check_goal(&c, &goal(1, 10, &[1.0, 0.5, 0.1]), None, 10)), goal_state::REFUSED_INVALID);
        assert_eq!(state(check_goal(&c, &goal(1, 10, &[f64::NAN, 0.5]), None, 10)), goal_state::REFUSED_INVALID);
        assert_eq!(state(check_goal(&c, &goal(1, 10, &[f64::INFINITY, 0.5]), None, 10)), goal_state::REFUSED_INVALID);
        let hi = c.arm.link(1).q.hi;
        assert!(hi.is_finite(), "the test arm has joint limits");
        assert_eq!(state(check_goal(&c, &goal(1, 10, &[1.0, hi + 0.1]), None, 10)), goal_state::REFUSED_INVALID);
        let mut fast = ok;
        fast.flags = goal_flags::HAS_QD;
        fast.qd[0] = c.arm.link(0).qd.hi * 2.0;
        assert_eq!(state(check_goal(&c, &fast, None, 10)), goal_state::REFUSED_INVALID);
        fast.qd[0] = f64::NAN;
        assert_eq!(state(check_goal(&c, &fast, None, 10)), goal_state::REFUSED_INVALID);
        // Without HAS_QD the velocity entries are not looked at.
        fast.flags = 0;
        assert_eq!(state(check_goal(&c, &fast, None, 10)), goal_state::ACCEPTED);
    }

    #[test]
    fn a_target_into_a_resting_obstacle_is_a_collision() {
        let c = check();
        assert_eq!(state(check_goal(&c, &goal(1, 10, &[0.0, 0.0]), None, 10)), goal_state::REFUSED_COLLISION);
    }

    #[test]
    fn a_deadline_past_or_too_close_is_unreachable() {
        let c = check();
        let mut g = goal(1, 10, &[1.0, 0.5]);
        g.deadline_ns = 5;
        assert_eq!(state(check_goal(&c, &g, None, 10)), goal_state::REFUSED_UNREACHABLE);
        // 1 ms for a joint 2 rad away.
        g.deadline_ns = 10 + 1_000_000;
        assert_eq!(state(check_goal(&c, &g, Some(&[-1.0, 0.5]), 10)), goal_state::REFUSED_UNREACHABLE);
        // 10 s is plenty.
        g.deadline_ns = 10 + 10_000_000_000;
        assert_eq!(state(check_goal(&c, &g, Some(&[-1.0, 0.5]), 10)), goal_state::ACCEPTED);
    }

    #[test]
    fn the_newest_goal_wins_supersedes_and_is_reached_or_fails_once() {
        let mut b = Goals::new(check());
        let z = [0.0, 0.0];
        let Decision::Accepted { superseded: None, .. } = b.receive(&goal(1, 100, &[1.0, 0.5]), None, 100) else {
            panic!("goal 1 accepted")
        };
        assert_eq!(b.receive(&goal(1, 100, &[1.0, 0.5]), None, 200), Decision::Ignored, "the same goal again");
        assert_eq!(b.receive(&goal(7, 50, &[0.2, 0.5]), None, 200), Decision::Ignored, "an older goal");
        let d = b.receive(&goal(2, 300, &[0.8, 0.4]), None, 300);
        assert!(matches!(d, Decision::Accepted { superseded: Some(1), .. }), "{d:?}");
        assert!(matches!(b.receive(&goal(3, 400, &[0.8, 99.0]), None, 400), Decision::Refused(_)));
        assert_eq!(b.active().map(|a| a.id), Some(2), "a refusal leaves the task as it was");
        assert_eq!(b.follow(&[0.5, 0.4], &z, 500), None);
        assert_eq!(b.follow(&[0.79, 0.41], &[0.1, 0.0], 600), None, "moving: not reached");
        assert_eq!(b.follow(&[0.79, 0.41], &z, 700), Some(goal_state::REACHED));
        assert_eq!(b.follow(&[0.79, 0.41], &z, 800), None, "reported once");
        // A reached goal is not superseded by the next.
        let mut g4 = goal(4, 900, &[1.0, 0.5]);
        g4.deadline_ns = 10_000_000_000;
        assert!(matches!(b.receive(&g4, None, 900), Decision::Accepted { superseded: None, .. }));
        assert_eq!(b.follow(&[0.0, 0.5], &z, 10_000_000_001), Some(goal_state::FAILED));
        let c = b.counts();
        assert_eq!((c.received, c.accepted, c.refused, c.reached, c.superseded, c.failed), (4, 3, 1, 1, 1, 1));
    }
}
