//! A service's iceoryx2 node and the ports it opens on the run's services
//! (latest-value QoS); every error exits through [`fail`].

use horizon_messages as msg;

use crate::setup::fail;

/// A service's iceoryx2 node, and opening its ports on the run's services
/// with the message's QoS ([`msg::Message::QOS`]; exits through [`fail`] on any error).
/// Keep the returned service factories alive as long as their ports; drop
/// ports, then factories, then this.
pub struct Ports {
    /// The service's short name (the node is `<service>@<run id>`).
    pub service: &'static str,
    /// The run's iceoryx2 service names.
    pub names: msg::ServiceNames,
    /// The node every port of this process hangs off.
    pub node: msg::iceoryx2::node::Node<msg::Ipc>,
}

/// The factory of an opened publish-subscribe service of message `M`.
pub type Factory<M> = msg::iceoryx2::service::port_factory::publish_subscribe::PortFactory<msg::Ipc, M, ()>;

impl Ports {
    /// The node `<service>@<run id>` (see [`msg::node`]).
    pub fn new(service: &'static str, names: &msg::ServiceNames) -> Ports {
        let node = msg::node(service, names).unwrap_or_else(|e| fail(service, e));
        Ports { service, names: names.clone(), node }
    }
    /// Opens (or creates) the service of `M`.
    pub fn open<M: msg::Message>(&self) -> Factory<M> {
        msg::open_service::<M>(&self.node, &self.names, M::QOS).unwrap_or_else(|e| fail(self.service, e))
    }
    /// Opens the service of `M` and a publisher on it.
    pub fn publisher<M: msg::Message>(
        &self,
    ) -> (Factory<M>, msg::iceoryx2::port::publisher::Publisher<msg::Ipc, M, ()>) {
        let svc = self.open::<M>();
        let port = msg::publisher(&svc).unwrap_or_else(|e| fail(self.service, e));
        (svc, port)
    }
    /// Opens the service of `M` and a subscriber on it.
    pub fn subscriber<M: msg::Message>(
        &self,
    ) -> (Factory<M>, msg::iceoryx2::port::subscriber::Subscriber<msg::Ipc, M, ()>) {
        let svc = self.open::<M>();
        // The message's own depth: the control path's receivers queue every sample.
        let port = msg::subscriber(&svc, M::QOS).unwrap_or_else(|e| fail(self.service, e));
        (svc, port)
    }
    /// Opens the service of `M` with `qos` (the goal services' presets,
    /// [`msg::Qos::GOAL`], [`msg::Qos::GOAL_STATUS`]) and a publisher on it.
    pub fn publisher_with<M: msg::Message>(
        &self,
        qos: msg::Qos,
    ) -> (Factory<M>, msg::iceoryx2::port::publisher::Publisher<msg::Ipc, M, ()>) {
        let svc = msg::open_service::<M>(&self.node, &self.names, qos).unwrap_or_else(|e| fail(self.service, e));
        let port = msg::publisher(&svc).unwrap_or_else(|e| fail(self.service, e));
        (svc, port)
    }
    /// Opens the service of `M` with `qos` and a subscriber on it.
    pub fn subscriber_with<M: msg::Message>(
        &self,
        qos: msg::Qos,
    ) -> (Factory<M>, msg::iceoryx2::port::subscriber::Subscriber<msg::Ipc, M, ()>) {
        let svc = msg::open_service::<M>(&self.node, &self.names, qos).unwrap_or_else(|e| fail(self.service, e));
        let port = msg::subscriber(&svc, qos).unwrap_or_else(|e| fail(self.service, e));
        (svc, port)
    }
}
