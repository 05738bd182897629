//! Quality of service of horizon's publish-subscribe services: the preset
//! [`Qos::LATEST_VALUE`] for every service of the loop, its deeper variant
//! [`Qos::CONTROL_PATH`] for the two topics whose every sample counts (the
//! state into the controller, the torque into the plant), and two for the
//! goal services outside it ([`Qos::GOAL`], [`Qos::GOAL_STATUS`]).

/// Quality of service of a publish-subscribe service.
///
/// Every service of the loop is opened with [`Qos::LATEST_VALUE`]: a consumer
/// only ever wants the newest state, torque, obstacle set or horizon, never a
/// backlog. History 1 lets a late subscriber get the current value at once;
/// buffer 1 with safe overflow means a publisher never blocks on a slow
/// subscriber (the oldest unread sample is overwritten), so the 1 kHz plant
/// and controller can never be stalled by the planner.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Qos {
    /// Samples kept for a subscriber that connects late.
    pub history: usize,
    /// Samples a subscriber's queue holds (what horizon's own subscribers ask for).
    pub buffer: usize,
    /// The deepest queue a subscriber may ask for (the service's
    /// `subscriber_max_buffer_size`; at least `buffer`). Per message type:
    /// [`open_service`](crate::open_service) sets it from
    /// [`Message::OBSERVER_BUFFER`](crate::Message::OBSERVER_BUFFER).
    pub max_buffer: usize,
    /// Overwrite the oldest unread sample when a queue is full, instead of
    /// blocking or failing the publisher.
    pub safe_overflow: bool,
    /// Publishers the service admits.
    pub max_publishers: usize,
    /// Subscribers the service admits.
    pub max_subscribers: usize,
    /// Nodes (processes) that may open the service.
    pub max_nodes: usize,
    /// Samples a subscriber may hold at once.
    pub max_borrowed: usize,
}

impl Qos {
    /// Newest value only: history 1, buffer 1, overwrite on overflow.
    pub const LATEST_VALUE: Qos = Qos {
        history: 1,
        buffer: 1,
        max_buffer: 1,
        safe_overflow: true,
        max_publishers: 2,
        max_subscribers: 8,
        max_nodes: 12,
        max_borrowed: 4,
    };

    /// The control path (`arm/state`, `arm/torque`): latest value as seen
    /// by the receiver (it drains its queue every tick and acts on the
    /// newest sound sample), but a queue of [`CONTROL_PATH_BUFFER`] samples,
    /// so that a receiver frozen for a while (a host that stops its vCPU,
    /// a stall) finds every sample of the freeze on waking instead of only
    /// the last: its `lost` counter (gaps in the sequence numbers) then
    /// means samples really lost, not overwritten while it was not
    /// running. 64 samples are 64 ms at 1 kHz; the memory is the
    /// publisher's data segment, a few hundred bytes a sample. Never blocks
    /// the publisher either (safe overflow past the depth).
    pub const CONTROL_PATH: Qos = Qos { buffer: CONTROL_PATH_BUFFER, ..Qos::LATEST_VALUE };
    /// `plan/goal`: the newest goal of each publisher is kept for a late
    /// subscriber (history 1), so a planner that restarts picks its task up
    /// again at once (the publisher must still be alive: `horizon run`
    /// republishes every goal it sees on its own long-lived publisher). A
    /// buffer of 4 keeps a goal sent right after another; the planner
    /// orders goals by their publish stamps. Up to 8 senders at once
    /// (`horizon run` and `horizon goal` clients).
    pub const GOAL: Qos = Qos {
        history: 1,
        buffer: 4,
        max_buffer: 4,
        safe_overflow: true,
        max_publishers: 8,
        max_subscribers: 8,
        max_nodes: 16,
        max_borrowed: 4,
    };
    /// `plan/goal_status`: a history of 8 reports, so that a `horizon goal`
    /// that subscribes just after sending (or a late reader) still gets the
    /// outcome of its goal; a buffer of 16 so that no report is lost between
    /// two polls.
    pub const GOAL_STATUS: Qos = Qos {
        history: 8,
        buffer: 16,
        max_buffer: 16,
        safe_overflow: true,
        max_publishers: 4,
        max_subscribers: 8,
        max_nodes: 16,
        max_borrowed: 4,
    };

    /// This preset admitting subscriber queues of up to `max_buffer` samples.
    pub const fn observed(self, max_buffer: usize) -> Qos {
        Qos { max_buffer, ..self }
    }
}

/// Samples a control-path subscriber's queue holds ([`Qos::CONTROL_PATH`]).
pub const CONTROL_PATH_BUFFER: usize = 64;
