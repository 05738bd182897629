//! zenoh → iceoryx2: one zenoh subscriber per received topic whose callback
//! (on zenoh's receive thread, so nothing waits for a poll) checks the
//! payload ([`wire::check`]) and copies it into a loaned iceoryx2 sample,
//! timing receive → published. The header is published as it arrived.

use std::sync::{Arc, Mutex};

use horizon_messages::iceoryx2::node::Node;
use horizon_messages::iceoryx2::port::publisher::Publisher;
use horizon_messages::iceoryx2::service::port_factory::publish_subscribe::PortFactory;
use horizon_messages::{
    self as msg, monotonic_ns, services, Goal, GoalStatus, Header, Horizon, JointState, Message, ObstacleSet,
    ServiceNames,
};
use horizon_rt::Latency;
use zenoh::{Session, Wait};

use crate::summary::{Counters, TopicSummary};
use crate::topics::Direction;
use crate::wire::{self, Reject};
use crate::Shared;

/// What the callback of one topic works on.
struct Lane<M: Message + Send> {
    counters: Counters,
    /// Received from zenoh → published into the domain (ns).
    forward: Latency,
    // The port before its service: dropped in this order.
    publisher: Publisher<Shared, M, ()>,
    _svc: PortFactory<Shared, M, ()>,
}

/// A received topic, whatever its message type.
pub trait Inlet: Send {
    /// The topic and its counters so far.
    fn summary(&self) -> TopicSummary;
    /// Its counters so far (for the live status: no allocation; a brief
    /// lock shared with zenoh's receive thread).
    fn counters(&self) -> Counters;
    /// Stops receiving (undeclares the zenoh subscriber); the counters stay.
    fn close(&mut self);
    /// Hands the forwarding-time histogram out (after [`Inlet::close`]).
    fn take_latency(&mut self) -> Latency;
}

struct TypedInlet<M: Message + Send> {
    topic: &'static str,
    lane: Arc<Mutex<Lane<M>>>,
    sub: Option<zenoh::pubsub::Subscriber<()>>,
}

/// The first `size_of::<Header>()` bytes of a payload given as slices.
fn head_of<'a>(slices: impl Iterator<Item = &'a [u8]>) -> ([u8; core::mem::size_of::<Header>()], usize) {
    let mut head = [0u8; core::mem::size_of::<Header>()];
    let mut at = 0;
    for s in slices {
        let n = s.len().min(head.len() - at);
        head[at..at + n].copy_from_slice(&s[..n]);
        at += n;
        if at == head.len() {
            break;
        }
    }
    (head, at)
}

impl<M: Message + Send> TypedInlet<M> {
    fn open(
        node: &Node<Shared>,
        names: &ServiceNames,
        session: &Session,
        topic: &'static str,
        qos: msg::Qos,
    ) -> Result<TypedInlet<M>, String> {
        let svc = msg::open_service_on::<Shared, M>(node, names, qos).map_err(|e| format!("{topic}: {e}"))?;
        let publisher = msg::publisher(&svc).map_err(|e| format!("{topic}: {e}"))?;
        let lane = Arc::new(Mutex::new(Lane {
            counters: Counters::default(),
            forward: Latency::new("forward"),
            publisher,
            _svc: svc,
        }));
        let in_cb = lane.clone();
        let sub = session
            .declare_subscriber(names.full(topic))
            .callback(move |sample| {
                let now = monotonic_ns();
                let payload = sample.payload();
                let (head, got) = head_of(payload.slices());
                let mut lane = in_cb.lock().unwrap_or_else(|e| e.into_inner());
                lane.counters.received += 1;
                match wire::check::<M>(payload.len(), &head[..got]) {
                    Err(Reject::Size) => lane.counters.rejected_size += 1,
                    Err(Reject::Unpublished) => lane.counters.rejected_unpublished += 1,
                    Ok(h) => {
                        if wire::publish_bytes(&lane.publisher, payload.slices()) {
                            let done = monotonic_ns();
                            lane.forward.record(done.saturating_sub(now));
                            lane.counters.forwarded(h.seq, now);
                        } else {
                            lane.counters.failures += 1;
                        }
                    }
                }
            })
            .wait()
            .map_err(|e| format!("{topic}: zenoh subscriber: {e}"))?;
        Ok(TypedInlet { topic, lane, sub: Some(sub) })
    }
}

impl<M: Message + Send> Inlet for TypedInlet<M> {
    fn summary(&self) -> TopicSummary {
        let lane = self.lane.lock().unwrap_or_else(|e| e.into_inner());
        TopicSummary {
            topic: self.topic.into(),
            direction: Direction::In,
            counters: lane.counters,
            latency_us: lane.forward.summary(),
        }
    }
    fn counters(&self) -> Counters {
        self.lane.lock().unwrap_or_else(|e| e.into_inner()).counters
    }
    fn close(&mut self) {
        if let Some(sub) = self.sub.take() {
            let _ = sub.undeclare().wait();
        }
    }
    fn take_latency(&mut self) -> Latency {
        let mut lane = self.lane.lock().unwrap_or_else(|e| e.into_inner());
        std::mem::replace(&mut lane.forward, Latency::new("forward"))
    }
}

/// Opens the received side of `topic`: its iceoryx2 publisher (with the
/// topic's QoS, as the domain's own processes open it) and its zenoh subscriber.
pub fn open(
    node: &Node<Shared>,
    names: &ServiceNames,
    session: &Session,
    topic: &'static str,
) -> Result<Box<dyn Inlet>, String> {
    Ok(match topic {
        services::ARM_STATE => Box::new(TypedInlet::<JointState>::open(node, names, session, topic, JointState::QOS)?),
        services::WORLD_OBSTACLES => {
            Box::new(TypedInlet::<ObstacleSet>::open(node, names, session, topic, ObstacleSet::QOS)?)
        }
        services::PLAN_HORIZON => Box::new(TypedInlet::<Horizon>::open(node, names, session, topic, Horizon::QOS)?),
        services::PLAN_GOAL => Box::new(TypedInlet::<Goal>::open(node, names, session, topic, msg::Qos::GOAL)?),
        services::PLAN_GOAL_STATUS => {
            Box::new(TypedInlet::<GoalStatus>::open(node, names, session, topic, msg::Qos::GOAL_STATUS)?)
        }
        other => return Err(format!("topic {other:?} does not cross hosts")),
    })
}
