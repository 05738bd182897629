//! iceoryx2 → zenoh: one subscriber per sent topic, polled by the bridge's
//! loop (horizon's publishers do not signal), every sample taken put on
//! zenoh as its bytes. zenoh's publishers are "express" (no batching: one
//! message is one TCP write, the latency figure that matters) and drop
//! under congestion rather than block the loop.

use horizon_messages::iceoryx2::node::Node;
use horizon_messages::iceoryx2::port::subscriber::Subscriber;
use horizon_messages::iceoryx2::service::port_factory::publish_subscribe::PortFactory;
use horizon_messages::{
    self as msg, monotonic_ns, services, Goal, GoalStatus, Horizon, JointState, Message, ObstacleSet, ServiceNames,
};
use horizon_rt::Latency;
use zenoh::qos::{CongestionControl, Priority};
use zenoh::{Session, Wait};

use crate::summary::{Counters, TopicSummary};
use crate::topics::Direction;
use crate::wire;
use crate::Shared;

/// How often a sticky topic checks whether a peer (re)appeared (ns).
const MATCH_CHECK_NS: u64 = 50_000_000;

/// A sent topic, whatever its message type.
pub trait Outlet: Send {
    /// Takes every queued sample and sends it; returns how many.
    fn poll(&mut self) -> usize;
    /// The topic and its counters so far.
    fn summary(&self) -> TopicSummary;
    /// Its counters so far (for the live status: no allocation).
    fn counters(&self) -> Counters;
    /// Hands the pickup-delay histogram out.
    fn take_latency(&mut self) -> Latency;
}

struct TypedOutlet<M: Message + Send> {
    topic: &'static str,
    counters: Counters,
    /// Publish stamp → taken by the bridge (ns, this host's clock).
    taken: Latency,
    /// Resend the newest message when a peer subscriber appears (goals:
    /// one sent before the link was up, or before the planner's host came
    /// back, would otherwise be lost; the planner ignores a goal it has).
    sticky: bool,
    newest: Option<Box<M>>,
    matched: bool,
    next_match_check_ns: u64,
    zpub: zenoh::pubsub::Publisher<'static>,
    // The port before its service: dropped in this order.
    sub: Subscriber<Shared, M, ()>,
    _svc: PortFactory<Shared, M, ()>,
}

impl<M: Message + Send> TypedOutlet<M> {
    fn open(
        node: &Node<Shared>,
        names: &ServiceNames,
        session: &Session,
        topic: &'static str,
        qos: msg::Qos,
        priority: Priority,
        sticky: bool,
    ) -> Result<TypedOutlet<M>, String> {
        let svc = msg::open_service_on::<Shared, M>(node, names, qos).map_err(|e| format!("{topic}: {e}"))?;
        let sub = msg::subscriber(&svc, qos).map_err(|e| format!("{topic}: {e}"))?;
        let zpub = session
            .declare_publisher(names.full(topic))
            .express(true)
            .priority(priority)
            .congestion_control(CongestionControl::Drop)
            .wait()
            .map_err(|e| format!("{topic}: zenoh publisher: {e}"))?;
        Ok(TypedOutlet {
            topic,
            counters: Counters::default(),
            taken: Latency::new("pickup"),
            sticky,
            newest: None,
            matched: false,
            next_match_check_ns: 0,
            zpub,
            sub,
            _svc: svc,
        })
    }

    fn put(&mut self, m: &M, now: u64) {
        if self.zpub.put(wire::bytes_of(m)).wait().is_ok() {
            self.counters.forwarded(m.header().seq, now);
        } else {
            self.counters.failures += 1;
        }
    }
}

impl<M: Message + Send> Outlet for TypedOutlet<M> {
    fn poll(&mut self) -> usize {
        let mut n = 0;
        while let Ok(Some(sample)) = self.sub.receive() {
            let now = monotonic_ns();
            n += 1;
            self.counters.received += 1;
            self.taken.record_since(sample.payload().header().publish_ns, now);
            self.put(sample.payload(), now);
            if self.sticky {
                self.newest = Some(Box::new(*sample));
            }
        }
        if self.sticky {
            let now = monotonic_ns();
            if now >= self.next_match_check_ns {
                self.next_match_check_ns = now + MATCH_CHECK_NS;
                let matched = self.zpub.matching_status().wait().map(|s| s.matching()).unwrap_or(false);
                if matched && !self.matched {
                    if let Some(m) = self.newest.take() {
                        self.put(&m, now);
                        self.newest = Some(m);
                    }
                }
                self.matched = matched;
            }
        }
        n
    }
    fn summary(&self) -> TopicSummary {
        TopicSummary {
            topic: self.topic.into(),
            direction: Direction::Out,
            counters: self.counters,
            latency_us: self.taken.summary(),
        }
    }
    fn counters(&self) -> Counters {
        self.counters
    }
    fn take_latency(&mut self) -> Latency {
        std::mem::replace(&mut self.taken, Latency::new("pickup"))
    }
}

/// Opens the sent side of `topic`: its iceoryx2 subscriber (the topic's
/// QoS, as the domain's own processes open it) and its zenoh publisher.
pub fn open(
    node: &Node<Shared>,
    names: &ServiceNames,
    session: &Session,
    topic: &'static str,
) -> Result<Box<dyn Outlet>, String> {
    let rt = Priority::RealTime;
    let hi = Priority::InteractiveHigh;
    Ok(match topic {
        services::ARM_STATE => {
            Box::new(TypedOutlet::<JointState>::open(node, names, session, topic, JointState::QOS, rt, false)?)
        }
        services::WORLD_OBSTACLES => {
            Box::new(TypedOutlet::<ObstacleSet>::open(node, names, session, topic, ObstacleSet::QOS, rt, false)?)
        }
        services::PLAN_HORIZON => {
            Box::new(TypedOutlet::<Horizon>::open(node, names, session, topic, Horizon::QOS, rt, false)?)
        }
        services::PLAN_GOAL => {
            Box::new(TypedOutlet::<Goal>::open(node, names, session, topic, msg::Qos::GOAL, hi, true)?)
        }
        services::PLAN_GOAL_STATUS => {
            Box::new(TypedOutlet::<GoalStatus>::open(node, names, session, topic, msg::Qos::GOAL_STATUS, hi, false)?)
        }
        other => return Err(format!("topic {other:?} does not cross hosts")),
    })
}
