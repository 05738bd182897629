//! Goals from outside: the planner's `plan/goal` subscriber and
//! `plan/goal_status` publisher around the book of goals
//! ([`horizon_receding::goals::Goals`]). A goal that passes the checks
//! becomes the planner's task ([`RecedingHorizon::set_goal`]); every
//! decision and outcome is published as a [`GoalStatus`] for the goal's id.

use horizon_arm::{Joints, Obstacle};
use horizon_messages::iceoryx2::port::update_connections::UpdateConnections;
use horizon_messages::iceoryx2::service::port_factory::PortFactory;
use horizon_messages::{self as msg, goal_state, Goal, GoalStatus, Header, JointState, Qos};
use horizon_receding::goals::{Decision, GoalCheck, Goals};
use horizon_receding::RecedingHorizon;
use horizon_rt::monotonic_ns;
use horizon_scenario::{reach, Scenario};
use horizon_service::summary::GoalCounts;
use horizon_service::{Factory, Ports};

/// The planner's goal ports and book.
pub(crate) struct GoalPort {
    book: Goals,
    epoch_ns: u64,
    seq: u64,
    last_update_ns: u64,
    /// Whether any goal message has arrived, and when this port was opened.
    heard: bool,
    opened_ns: u64,
    // The ports before their services: dropped in this order.
    sub: msg::iceoryx2::port::subscriber::Subscriber<msg::Ipc, Goal, ()>,
    publ: msg::iceoryx2::port::publisher::Publisher<msg::Ipc, GoalStatus, ()>,
    _sub_svc: Factory<Goal>,
    _pub_svc: Factory<GoalStatus>,
}

impl GoalPort {
    /// Opens the goal services on `ports`; goals are checked against the
    /// experiment's arm and its obstacles where they come to rest, enlarged
    /// by the planner's safety margin `margin`.
    pub(crate) fn new(ports: &Ports, scenario: &Scenario, margin: f64, epoch_ns: u64) -> GoalPort {
        let resting = scenario
            .obstacles
            .iter()
            .map(|o| {
                let rest = o.at_time(f64::INFINITY);
                Obstacle { at: rest.at, radius: rest.radius + margin }
            })
            .collect();
        let (sub_svc, sub) = ports.subscriber_with::<Goal>(Qos::GOAL);
        let (pub_svc, publ) = ports.publisher_with::<GoalStatus>(Qos::GOAL_STATUS);
        GoalPort {
            book: Goals::new(GoalCheck { arm: scenario.arm.clone(), resting }),
            epoch_ns,
            seq: 0,
            last_update_ns: 0,
            heard: false,
            opened_ns: monotonic_ns(),
            sub,
            publ,
            _sub_svc: sub_svc,
            _pub_svc: pub_svc,
        }
    }

    fn report(&mut self, goal_id: u64, state: u32, goal_publish_ns: u64, distance: f64) {
        self.seq += 1;
        let now = monotonic_ns();
        let status = GoalStatus {
            header: Header::derived(self.seq, goal_publish_ns),
            goal_id,
            state,
            _pad: 0,
            t: (now as f64 - self.epoch_ns as f64) * 1e-9,
            elapsed_s: now.saturating_sub(goal_publish_ns) as f64 * 1e-9,
            distance,
        };
        if !msg::publish(&self.publ, status) {
            eprintln!("planner: goal {goal_id}: could not publish its status {}", goal_state::name(state));
        }
    }

    /// Takes every goal received since the last call (oldest first) and
    /// follows the pursued goal with the newest state `state`; a goal
    /// accepted now is set on `planner`.
    pub(crate) fn poll(&mut self, planner: &mut RecedingHorizon, state: Option<&JointState>, now_ns: u64) {
        // A late `horizon goal` gets this publisher's status history only
        // once it is connected; connections are made on send or here.
        if now_ns.saturating_sub(self.last_update_ns) > 50_000_000 {
            self.last_update_ns = now_ns;
            let _ = self.publ.update_connections();
        }
        let n = self.book.check().arm.n();
        while let Ok(Some(sample)) = self.sub.receive() {
            let g = *sample;
            drop(sample);
            self.heard = true;
            let q_now = state.map(|s| &s.q[..n]);
            let distance = |q: &[f64]| q_now.map_or(f64::NAN, |qn| reach::distance(qn, q));
            let before = self.book.active().copied();
            match self.book.receive(&g, q_now, now_ns) {
                Decision::Ignored => {}
                Decision::Refused(r) => {
                    eprintln!("planner: goal {} refused ({}): {}", g.goal_id, goal_state::name(r.state), r.reason);
                    let d = if g.n as usize == n { distance(&g.q[..n]) } else { f64::NAN };
                    self.report(g.goal_id, r.state, g.header.publish_ns, d);
                }
                Decision::Accepted { target, superseded } => {
                    if let (Some(old), Some(b)) = (superseded, before) {
                        eprintln!("planner: goal {old} superseded by goal {}", g.goal_id);
                        self.report(old, goal_state::SUPERSEDED, b.publish_ns, distance(&b.target.q.as_slice()[..n]));
                    }
                    let (q, qd, _) = planner.goal();
                    // The file's goal again (`horizon run` publishes it as
                    // goal 1): the planner is already on it, paced by the
                    // task; setting it anew would move its deadline.
                    if !same(&q, &target.q, n) || !same(&qd, &target.qd, n) {
                        let t_now = state.map_or((now_ns as f64 - self.epoch_ns as f64) * 1e-9, |s| s.t).max(0.0);
                        let arrive_by = (g.deadline_ns != 0)
                            .then(|| t_now + ARRIVAL_SHARE * g.deadline_ns.saturating_sub(now_ns) as f64 * 1e-9);
                        planner.set_goal(target.q, target.qd, t_now, arrive_by);
                    }
                    eprintln!("planner: goal {} accepted", g.goal_id);
                    self.report(g.goal_id, goal_state::ACCEPTED, g.header.publish_ns, distance(&g.q[..n]));
                }
            }
        }
        if let Some(s) = state {
            if let Some(outcome) = self.book.follow(&s.q[..n], &s.qd[..n], now_ns) {
                if let Some(a) = self.book.active().copied() {
                    eprintln!("planner: goal {} {}", a.id, goal_state::name(outcome));
                    let d = reach::distance(&s.q[..n], &a.target.q.as_slice()[..n]);
                    self.report(a.id, outcome, a.publish_ns, d);
                }
            }
        }
    }

    /// Whether the planner may plan: once the goal topic's history has
    /// had its chance to arrive. A planner that (re)starts while a goal
    /// publisher is alive (`horizon run`, which keeps the newest accepted
    /// goal) waits for it — planning towards the file's goal meanwhile
    /// would move the arm away from the goal it holds — at most
    /// [`HISTORY_WAIT_NS`]; with no publisher it plans at once.
    pub(crate) fn ready(&mut self, now_ns: u64) -> bool {
        if !self.heard {
            let waited = now_ns.saturating_sub(self.opened_ns) > HISTORY_WAIT_NS;
            if waited || self._sub_svc.dynamic_config().number_of_publishers() == 0 {
                if waited {
                    eprintln!(
                        "planner: no goal from the plan/goal history within 1 s: planning towards the file's goal"
                    );
                }
                self.heard = true;
            }
        }
        self.heard
    }

    /// The counts for the summary.
    pub(crate) fn counts(&self) -> GoalCounts {
        let c = self.book.counts();
        GoalCounts {
            received: c.received,
            accepted: c.accepted,
            refused: c.refused,
            reached: c.reached,
            superseded: c.superseded,
            failed: c.failed,
        }
    }
}

/// The longest a (re)started planner waits for the goal topic's history
/// when a goal publisher is alive (ns); its publisher delivers it within a
/// few ms (`horizon run` connects new subscribers every 20 ms).
const HISTORY_WAIT_NS: u64 = 1_000_000_000;

/// A goal with a deadline is paced to arrive by this share of the time
/// left (the planner's task pacing, `horizon_receding`'s arrival share).
const ARRIVAL_SHARE: f64 = 0.975;

fn same(a: &Joints, b: &Joints, n: usize) -> bool {
    (0..n).all(|i| a[i] == b[i])
}
