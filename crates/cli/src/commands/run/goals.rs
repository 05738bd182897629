//! `horizon run`'s side of the goal topic: it publishes the file's goal as
//! goal id 1 on `plan/goal` (so the planner takes it from the topic like any
//! other), republishes each goal the planner accepts on its own long-lived
//! publisher (the goal topic keeps each publisher's newest goal for a late
//! subscriber, and a `horizon goal` that has exited keeps nothing: a
//! restarted planner must still find its task; a refused goal is not
//! relayed, so the history holds the newest accepted goal), and collects
//! the planner's [`GoalStatus`] reports for the run's report.

use horizon_messages::iceoryx2::node::Node;
use horizon_messages::iceoryx2::port::publisher::Publisher;
use horizon_messages::iceoryx2::port::subscriber::Subscriber;
use horizon_messages::iceoryx2::port::update_connections::UpdateConnections;
use horizon_messages::iceoryx2::service::port_factory::publish_subscribe::PortFactory;
use horizon_messages::{
    self as msg, goal_flags, goal_state, Goal, GoalStatus, Header, Ipc, IpcError, Qos, ServiceNames,
};
use serde_json::{json, Value};

/// Most goals awaiting the planner's decision that the relay remembers.
const PENDING: usize = 16;

/// The file's goal's id on `plan/goal`.
pub const FILE_GOAL_ID: u64 = 1;

/// The run's goal publisher (relay) and status subscriber.
pub struct GoalRelay {
    newest_ns: u64,
    /// Goals seen from other senders, not yet decided by the planner (at
    /// most [`PENDING`], oldest dropped).
    pending: Vec<Goal>,
    statuses: Vec<Value>,
    epoch_ns: u64,
    // The ports before their services.
    goal_pub: Publisher<Ipc, Goal, ()>,
    goal_sub: Subscriber<Ipc, Goal, ()>,
    status_sub: Subscriber<Ipc, GoalStatus, ()>,
    _goal_svc: PortFactory<Ipc, Goal, ()>,
    _status_svc: PortFactory<Ipc, GoalStatus, ()>,
}

impl GoalRelay {
    /// Opens the goal services of run `names` on `node` and publishes the
    /// file's goal (`q`, and `qd` if the file gives one) as goal id 1 (none
    /// without `q`: the planner then holds the start pose until a goal comes).
    pub fn start(
        node: &Node<Ipc>,
        names: &ServiceNames,
        q: Option<&[f64]>,
        qd: Option<&[f64]>,
        epoch_ns: u64,
    ) -> Result<GoalRelay, IpcError> {
        let goal_svc = msg::open_service::<Goal>(node, names, Qos::GOAL)?;
        let status_svc = msg::open_service::<GoalStatus>(node, names, Qos::GOAL_STATUS)?;
        let mut relay = GoalRelay {
            newest_ns: 0,
            pending: Vec::new(),
            statuses: Vec::new(),
            epoch_ns,
            goal_pub: msg::publisher(&goal_svc)?,
            goal_sub: msg::subscriber(&goal_svc, Qos::GOAL)?,
            status_sub: msg::subscriber(&status_svc, Qos::GOAL_STATUS)?,
            _goal_svc: goal_svc,
            _status_svc: status_svc,
        };
        let Some(q) = q else { return Ok(relay) };
        let mut g = Goal { goal_id: FILE_GOAL_ID, n: q.len() as u32, ..Default::default() };
        g.q[..q.len()].copy_from_slice(q);
        if let Some(qd) = qd {
            g.flags |= goal_flags::HAS_QD;
            g.qd[..qd.len()].copy_from_slice(qd);
        }
        g.header = Header::source(1);
        relay.newest_ns = g.header.publish_ns;
        if !msg::publish(&relay.goal_pub, g) {
            return Err(IpcError("publish the file's goal on plan/goal".into()));
        }
        Ok(relay)
    }

    /// Relays newer goals, collects statuses; returns lines for the log.
    pub fn poll(&mut self) -> Vec<String> {
        // Delivers the publisher's history (the newest goal) to a planner
        // that has (re)started since.
        let _ = self.goal_pub.update_connections();
        let mut lines = Vec::new();
        while let Ok(Some(sample)) = self.goal_sub.receive() {
            let g = *sample;
            drop(sample);
            if g.header.publish_ns > self.newest_ns {
                self.newest_ns = g.header.publish_ns;
                if self.pending.len() == PENDING {
                    self.pending.remove(0);
                }
                self.pending.push(g);
                lines.push(format!(
                    "goal {} received (q = {:?})",
                    g.goal_id,
                    &g.q[..(g.n as usize).min(msg::MAX_JOINTS)]
                ));
            }
        }
        while let Ok(Some(sample)) = self.status_sub.receive() {
            let s = *sample;
            drop(sample);
            let name = goal_state::name(s.state);
            if let Some(i) = self.pending.iter().position(|g| g.goal_id == s.goal_id) {
                let g = self.pending.remove(i);
                if s.state == goal_state::ACCEPTED {
                    // The planner's task now: keep it in this publisher's
                    // history. The copy keeps the sender's header, so the
                    // planner orders it by its publish stamp and ignores it
                    // as seen.
                    msg::publish(&self.goal_pub, g);
                }
            }
            let to_go =
                if s.distance.is_finite() { format!("{:.3} rad to go", s.distance) } else { "no state yet".into() };
            lines.push(format!("goal {} {name} (after {:.2} s, {to_go})", s.goal_id, s.elapsed_s));
            self.statuses.push(json!({
                "goal_id": s.goal_id,
                "state": name,
                "t_s": (s.header.publish_ns as f64 - self.epoch_ns as f64) * 1e-9,
                "elapsed_s": s.elapsed_s,
                "distance": if s.distance.is_finite() { json!(s.distance) } else { Value::Null },
            }));
        }
        lines
    }

    /// The statuses seen, in order.
    pub fn statuses(&self) -> &[Value] {
        &self.statuses
    }
}
