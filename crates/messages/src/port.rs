//! Opening the iceoryx2 plumbing of one process: its node, the services of
//! its run with a [`Qos`], publishers and subscribers on them, and the two
//! ways to send ([`publish`] by move, [`loan_horizon`] in place) and the one
//! way to receive ([`drain_latest`]). Everything except `publish`,
//! `loan_horizon` and `drain_latest` is setup-time (it allocates).

use core::fmt::Debug;

use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;
use iceoryx2::sample_mut::SampleMut;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSubFactory;

use crate::{Horizon, Message, Qos, ServiceNames};

/// The service type every horizon process uses (inter-process, shared memory).
pub type Ipc = ipc::Service;

/// Any failure of the iceoryx2 plumbing, as text (setup-time only).
#[derive(Debug, Clone)]
pub struct IpcError(pub String);
impl core::fmt::Display for IpcError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for IpcError {}

fn err(what: &str, e: impl Debug) -> IpcError {
    IpcError(format!("{what}: {e:?}"))
}

/// Creates the node of one process of run `names`, named `<service>@<run id>`
/// (so that [`leftover_nodes`](crate::leftover_nodes) can find it), in the
/// process's iceoryx2 domain ([`domain::config`](crate::domain::config):
/// `HORIZON_IOX2_CONFIG`, else iceoryx2's own lookup). Signal handling is
/// left to the caller (`horizon_rt::shutdown`), so the node installs no
/// handler of its own.
pub fn node(service: &str, names: &ServiceNames) -> Result<Node<Ipc>, IpcError> {
    node_in(crate::domain::config()?, service, names)
}

/// [`node`] in the domain of iceoryx2 configuration `config`, of service
/// type `S` ([`Ipc`], or `ipc_threadsafe::Service` for ports shared between
/// threads, as the bridge's): the same shared memory either way.
pub fn node_in<S: iceoryx2::service::Service>(
    config: &Config,
    service: &str,
    names: &ServiceNames,
) -> Result<Node<S>, IpcError> {
    // iceoryx2 logs to the console; keep it to errors unless IOX2_LOG_LEVEL says otherwise.
    set_log_level_from_env_or(LogLevel::Error);
    let node_name = NodeName::new(&format!("{service}@{}", names.run_id())).map_err(|e| err("node name", e))?;
    NodeBuilder::new()
        .name(&node_name)
        .config(config)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<S>()
        .map_err(|e| err("create node", e))
}

/// Opens (or creates) the service of message type `M` in run `names` with `qos`.
pub fn open_service<M: Message>(
    node: &Node<Ipc>,
    names: &ServiceNames,
    qos: Qos,
) -> Result<PubSubFactory<Ipc, M, ()>, IpcError> {
    open_service_on::<Ipc, M>(node, names, qos)
}

/// [`open_service`] on a node of service type `S` (see [`node_in`]).
pub fn open_service_on<S: iceoryx2::service::Service, M: Message>(
    node: &Node<S>,
    names: &ServiceNames,
    qos: Qos,
) -> Result<PubSubFactory<S, M, ()>, IpcError> {
    open_named_on::<S, M>(node, &names.full(M::SERVICE), qos.observed(M::OBSERVER_BUFFER))
}

/// Opens (or creates) the publish-subscribe service `full` (a whole name,
/// e.g. [`ServiceNames::status`]) of message type `M` with `qos`.
pub fn open_named<M: Debug + ZeroCopySend + Copy + 'static>(
    node: &Node<Ipc>,
    full: &str,
    qos: Qos,
) -> Result<PubSubFactory<Ipc, M, ()>, IpcError> {
    open_named_on::<Ipc, M>(node, full, qos)
}

/// [`open_named`] on a node of service type `S` (see [`node_in`]).
pub fn open_named_on<S: iceoryx2::service::Service, M: Debug + ZeroCopySend + Copy + 'static>(
    node: &Node<S>,
    full: &str,
    qos: Qos,
) -> Result<PubSubFactory<S, M, ()>, IpcError> {
    let name = ServiceName::new(full).map_err(|e| err("service name", e))?;
    node.service_builder(&name)
        .publish_subscribe::<M>()
        .history_size(qos.history)
        .subscriber_max_buffer_size(qos.max_buffer.max(qos.buffer))
        .enable_safe_overflow(qos.safe_overflow)
        .max_publishers(qos.max_publishers)
        .max_subscribers(qos.max_subscribers)
        .max_nodes(qos.max_nodes)
        .subscriber_max_borrowed_samples(qos.max_borrowed)
        .open_or_create()
        .map_err(|e| err(&format!("open service {full}"), e))
}

/// Opens the existing service `full` of message type `M`, never creating it
/// (a reader that must not leave a service behind, or revive one whose
/// owner has gone). Whatever QoS it was created with is accepted.
pub fn open_existing<M: Debug + ZeroCopySend + Copy + 'static>(
    node: &Node<Ipc>,
    full: &str,
) -> Result<PubSubFactory<Ipc, M, ()>, IpcError> {
    let name = ServiceName::new(full).map_err(|e| err("service name", e))?;
    node.service_builder(&name).publish_subscribe::<M>().open().map_err(|e| err(&format!("open service {full}"), e))
}

/// A publisher on an opened service.
pub fn publisher<S: iceoryx2::service::Service, M: Debug + ZeroCopySend + Copy + 'static>(
    service: &PubSubFactory<S, M, ()>,
) -> Result<Publisher<S, M, ()>, IpcError> {
    service.publisher_builder().max_loaned_samples(2).create().map_err(|e| err("create publisher", e))
}

/// A subscriber on an opened service with the preset's buffer.
pub fn subscriber<S: iceoryx2::service::Service, M: Debug + ZeroCopySend + Copy + 'static>(
    service: &PubSubFactory<S, M, ()>,
    qos: Qos,
) -> Result<Subscriber<S, M, ()>, IpcError> {
    service.subscriber_builder().buffer_size(qos.buffer).create().map_err(|e| err("create subscriber", e))
}

/// Publishes a small message by moving it into a loaned slot
/// (`loan_uninit` + `write_payload`). Returns whether it was sent.
pub fn publish<S: iceoryx2::service::Service, M: Debug + ZeroCopySend + Copy + 'static>(
    publisher: &Publisher<S, M, ()>,
    msg: M,
) -> bool {
    match publisher.loan_uninit() {
        Ok(sample) => sample.write_payload(msg).send().is_ok(),
        Err(_) => false,
    }
}

/// Loans a [`Horizon`] sample, zeroed in place; fill it through
/// `payload_mut()` and `send()` it. Never builds a `Horizon` on the stack.
pub fn loan_horizon(publisher: &Publisher<Ipc, Horizon, ()>) -> Result<SampleMut<Ipc, Horizon, ()>, IpcError> {
    let mut sample = publisher.loan_uninit().map_err(|e| err("loan horizon", e))?;
    // SAFETY: the all-zero bit pattern is a valid Horizon (integers, floats
    // and arrays of them only); after write_bytes the payload is initialised.
    unsafe {
        core::ptr::write_bytes(sample.payload_mut().as_mut_ptr(), 0, 1);
        Ok(sample.assume_init())
    }
}

/// Receives everything queued and calls `each` on every sample, in the
/// order received; returns how many. Never blocks, allocates nothing. For
/// a receiver that judges every message: with one queue per publisher, a
/// lie from a second publisher may be received before the newest sound
/// sample of the first, and [`drain_latest`] would drop it unseen.
pub fn drain_each<M: Message>(subscriber: &Subscriber<Ipc, M, ()>, mut each: impl FnMut(&M)) -> usize {
    let mut count = 0;
    while let Ok(Some(sample)) = subscriber.receive() {
        count += 1;
        each(&sample);
    }
    count
}

/// Receives everything queued and keeps the newest sample that `keep`
/// accepts; `keep` sees every sample, in the order received (so that a
/// receiver counts each lie, see [`drain_each`]). Returns `(newest kept,
/// number of samples received)`. Never blocks, allocates nothing.
pub fn drain_latest_kept<M: Message>(
    subscriber: &Subscriber<Ipc, M, ()>,
    mut keep: impl FnMut(&M) -> bool,
) -> (Option<Sample<Ipc, M, ()>>, usize) {
    let mut newest = None;
    let mut count = 0;
    while let Ok(Some(sample)) = subscriber.receive() {
        count += 1;
        if keep(&sample) {
            newest = Some(sample);
        }
    }
    (newest, count)
}

/// Receives everything queued and keeps only the newest sample ("drain to
/// newest"). Never blocks. With [`Qos::LATEST_VALUE`] at most one sample is
/// queued, but the drain makes the result independent of the buffer size.
/// Returns `(newest, number of samples received)`.
pub fn drain_latest<S: iceoryx2::service::Service, M: Debug + ZeroCopySend + Copy + 'static>(
    subscriber: &Subscriber<S, M, ()>,
) -> (Option<Sample<S, M, ()>>, usize) {
    let mut newest = None;
    let mut count = 0;
    while let Ok(Some(sample)) = subscriber.receive() {
        count += 1;
        newest = Some(sample);
    }
    (newest, count)
}
