//! The soak's goal driver: seeded random goals that are reachable (inside
//! the joint limits with a margin) and clear of the obstacles from the
//! time sent to its deadline, one at a time: a new goal when the last one
//! was reached or refused, or after the timeout; and the book of what
//! became of each (sent, reached, refused with the planner's reason,
//! failed, timed out) with the time to goal. Goals go out on the set's
//! `plan/goal` without a deadline (the planner paces one as it paces the
//! file's task); outcomes come back on `plan/goal_status`, and a goal not
//! reached within the timeout has failed. A deadline would be a timing
//! criterion: the planner paces a goal to arrive just by its deadline
//! (97.5 % of the time left), so any detour or host freeze misses it (2 of
//! 92 goals in a 10-minute soak, bench/log/2026-12-18-soak.md).

use horizon_arm::{Arm, Joints, Obstacle};
use horizon_messages::iceoryx2::port::update_connections::UpdateConnections;
use horizon_messages::{self as msg, goal_state, Goal, GoalStatus, Header, Qos, ServiceNames, MAX_OBSTACLES};
use horizon_world::ObstacleScript;
use rand::{Rng, SeedableRng};

/// Clearance (normalised, [`horizon_arm::Clearance`]) a goal pose keeps
/// from every obstacle at the time it is sent.
const GOAL_CLEARANCE: f64 = 0.5;
/// Fraction of each joint's range kept free at either end.
const LIMIT_MARGIN: f64 = 0.1;

/// Draws goals.
pub struct GoalSource {
    rng: rand::rngs::SmallRng,
    arm: Arm,
}

impl GoalSource {
    /// A source seeded with `seed` for `arm`.
    pub fn new(seed: u64, arm: &Arm) -> GoalSource {
        GoalSource { rng: rand::rngs::SmallRng::seed_from_u64(seed ^ 0x60A1_5EED), arm: arm.clone() }
    }

    /// A goal clear of `script`'s obstacles from run time `t` to `t +
    /// within` (every 0.25 s: it stays reachable and clear for as long as
    /// it may take; the first of at most 200 draws that is), `None` when
    /// none is.
    pub fn draw(&mut self, script: &ObstacleScript, t: f64, within: f64) -> Option<Vec<f64>> {
        let mut obstacles = [Obstacle::point(0.0, 0.0); MAX_OBSTACLES];
        for _ in 0..200 {
            let q: Vec<f64> = self
                .arm
                .links()
                .iter()
                .map(|l| {
                    // Unbounded limits: one turn either way.
                    let (lo, hi) = (l.q.lo.max(-std::f64::consts::PI), l.q.hi.min(std::f64::consts::PI));
                    let m = (hi - lo) * LIMIT_MARGIN;
                    self.rng.random_range(lo + m..hi - m)
                })
                .collect();
            let mut joints = Joints::zeros();
            for (j, v) in joints.iter_mut().zip(&q) {
                *j = *v;
            }
            let steps = (within / 0.25).ceil() as usize;
            let clear = (0..=steps).all(|k| {
                let m = script.obstacles_at(t + k as f64 * 0.25, &mut obstacles);
                self.arm.clearance(&joints, &obstacles[..m]).value >= GOAL_CLEARANCE
            });
            if clear {
                return Some(q);
            }
        }
        None
    }
}

/// What became of one goal.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// Not yet known.
    Pending,
    /// Reached, after this many seconds.
    Reached(f64),
    /// Refused by the planner, with its reason.
    Refused(String),
    /// Failed (deadline passed, superseded unreached) with the reason.
    Failed(String),
}

/// One goal sent.
#[derive(Clone, Debug)]
pub struct Sent {
    /// Its id.
    pub id: u64,
    /// Run time sent (s).
    pub t: f64,
    /// Target angles (rad).
    pub q: Vec<f64>,
    /// What became of it.
    pub outcome: Outcome,
}

/// Every goal of a soak.
#[derive(Default, Debug)]
pub struct Book {
    /// The goals in the order sent.
    pub goals: Vec<Sent>,
}

/// Counts of a [`Book`] (cumulative).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Counts {
    /// Goals sent.
    pub sent: u64,
    /// Reached.
    pub reached: u64,
    /// Refused with a reason.
    pub refused: u64,
    /// Failed, superseded or timed out.
    pub failed: u64,
    /// Still pending.
    pub pending: u64,
}

impl Book {
    /// The counts now.
    pub fn counts(&self) -> Counts {
        let mut c = Counts { sent: self.goals.len() as u64, ..Default::default() };
        for g in &self.goals {
            match g.outcome {
                Outcome::Pending => c.pending += 1,
                Outcome::Reached(_) => c.reached += 1,
                Outcome::Refused(_) => c.refused += 1,
                Outcome::Failed(_) => c.failed += 1,
            }
        }
        c
    }
    /// Times to goal (s) of the goals reached and sent in [t0, t1).
    pub fn times_between(&self, t0: f64, t1: f64) -> Vec<f64> {
        self.goals
            .iter()
            .filter(|g| g.t >= t0 && g.t < t1)
            .filter_map(|g| if let Outcome::Reached(s) = g.outcome { Some(s) } else { None })
            .collect()
    }
    /// Sets the outcome of goal `id` when it is still pending.
    pub fn settle(&mut self, id: u64, outcome: Outcome) {
        if let Some(g) = self.goals.iter_mut().find(|g| g.id == id && g.outcome == Outcome::Pending) {
            g.outcome = outcome;
        }
    }
    /// The goal pending now, if any.
    pub fn pending(&self) -> Option<&Sent> {
        self.goals.iter().rev().find(|g| g.outcome == Outcome::Pending)
    }
}

type Publisher = msg::iceoryx2::port::publisher::Publisher<msg::Ipc, Goal, ()>;
type Subscriber = msg::iceoryx2::port::subscriber::Subscriber<msg::Ipc, GoalStatus, ()>;
type Factory<M> = msg::iceoryx2::service::port_factory::publish_subscribe::PortFactory<msg::Ipc, M, ()>;

/// The goal topics' ports (dropped ports first, then services, then the node).
struct Link {
    publ: Publisher,
    sub: Subscriber,
    _goal_svc: Factory<Goal>,
    _status_svc: Factory<GoalStatus>,
    _node: msg::iceoryx2::node::Node<msg::Ipc>,
}

fn link(names: &ServiceNames) -> Result<Link, String> {
    let e = |e: msg::IpcError| e.to_string();
    let node = msg::node("soak-goals", names).map_err(e)?;
    // The status subscriber first, so that no outcome can be missed.
    let status_svc = msg::open_service::<GoalStatus>(&node, names, Qos::GOAL_STATUS).map_err(e)?;
    let sub = msg::subscriber(&status_svc, Qos::GOAL_STATUS).map_err(e)?;
    let goal_svc = msg::open_service::<Goal>(&node, names, Qos::GOAL).map_err(e)?;
    let publ = msg::publisher(&goal_svc).map_err(e)?;
    Ok(Link { publ, sub, _goal_svc: goal_svc, _status_svc: status_svc, _node: node })
}

/// Sends the goals and reads their outcomes.
pub struct Driver {
    source: GoalSource,
    names: ServiceNames,
    link: Option<Link>,
    timeout_s: f64,
    n: usize,
    next_id: u64,
    /// Run time of the next try when no clear goal was found or the link failed.
    retry_at: f64,
    /// Why the link could not be opened (said once).
    said: bool,
}

/// The planner's reason for a refusal, in words.
pub fn refusal(state: u32) -> String {
    match state {
        goal_state::REFUSED_UNREACHABLE => "refused_unreachable: the deadline cannot be met".into(),
        goal_state::REFUSED_COLLISION => "refused_collision: the target collides where it comes to rest".into(),
        goal_state::REFUSED_INVALID => "refused_invalid: wrong joint count, non-finite or outside the limits".into(),
        other => goal_state::name(other).into(),
    }
}

impl Driver {
    /// A driver for set `names` with `arm`; a goal not reached within `timeout_s` has failed.
    pub fn new(seed: u64, arm: &Arm, names: &ServiceNames, timeout_s: f64) -> Driver {
        Driver {
            source: GoalSource::new(seed, arm),
            names: names.clone(),
            link: None,
            timeout_s,
            n: arm.n(),
            // Ids above the file's goal (1) and `horizon goal`'s (a send time).
            next_id: 100,
            retry_at: 0.0,
            said: false,
        }
    }

    /// At run time `t`: reads outcomes into `book`; sends the next goal
    /// when none is pending.
    pub fn step(&mut self, t: f64, script: &ObstacleScript, book: &mut Book) {
        if self.link.is_none() {
            match link(&self.names) {
                Ok(l) => self.link = Some(l),
                Err(e) => {
                    if !self.said {
                        eprintln!("horizon soak: goals: cannot open the goal topics: {e}");
                        self.said = true;
                    }
                    return;
                }
            }
        }
        let Some(l) = &self.link else { return };
        let _ = l.publ.update_connections();
        while let Ok(Some(sample)) = l.sub.receive() {
            let s = *sample;
            match s.state {
                goal_state::REACHED => book.settle(s.goal_id, Outcome::Reached(s.elapsed_s)),
                x if goal_state::is_refusal(x) => book.settle(s.goal_id, Outcome::Refused(refusal(x))),
                goal_state::FAILED => {
                    book.settle(s.goal_id, Outcome::Failed("failed: deadline passed unreached".into()))
                }
                goal_state::SUPERSEDED => {
                    book.settle(s.goal_id, Outcome::Failed("superseded before it was reached".into()))
                }
                _ => {}
            }
        }
        if let Some(p) = book.pending() {
            if t - p.t < self.timeout_s {
                return;
            }
            let id = p.id;
            book.settle(id, Outcome::Failed(format!("not reached within --goal-timeout {:.0} s", self.timeout_s)));
        }
        if t < self.retry_at {
            return;
        }
        let Some(q) = self.source.draw(script, t, self.timeout_s) else {
            self.retry_at = t + 1.0;
            return;
        };
        let header = Header::source(self.next_id);
        let mut g = Goal { header, goal_id: self.next_id, n: self.n as u32, ..Default::default() };
        g.q[..self.n].copy_from_slice(&q);
        // No deadline: the planner paces the goal as it paces the file's
        // task and never calls it failed; the driver's timeout does.
        if msg::publish(&l.publ, g) {
            book.goals.push(Sent { id: self.next_id, t, q, outcome: Outcome::Pending });
            self.next_id += 1;
        } else {
            self.retry_at = t + 1.0;
        }
    }

    /// Drops the ports (before the set's resources are checked).
    pub fn close(&mut self) {
        self.link = None;
    }
}
