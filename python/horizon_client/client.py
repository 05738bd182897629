"""A connection to a running set: typed subscriptions with numpy views,
an obstacle publisher, and the set's run clock.

A *set* is what ``horizon up --set NAME`` (or ``horizon run --set NAME``)
runs; its services are ``horizon/NAME/<topic>``. Every service is opened
with the settings the Rust side uses (:mod:`horizon_client.topics`), so
either side may create it.
"""

import os
import time
from typing import Iterator, Optional, Sequence

import iceoryx2 as iox2
import numpy as np

from . import messages as m
from .topics import Topic, full_name, topic as find_topic


def monotonic_ns() -> int:
    """CLOCK_MONOTONIC in ns: the clock of every stamp of every message."""
    return time.clock_gettime_ns(time.CLOCK_MONOTONIC)


class HorizonClientError(RuntimeError):
    """A service could not be opened or a port created (the message says which and why)."""


def _view(array, n: Optional[int] = None) -> np.ndarray:
    """A read-only numpy view of a ctypes array (shared memory is mapped
    read-only for a subscriber: writing through the view would crash)."""
    a = np.ctypeslib.as_array(array)
    if n is not None:
        a = a[:n]
    a.flags.writeable = False
    return a


class Received:
    """One received sample: ``msg`` is the ctypes message *in shared memory*
    (zero-copy), valid while this object lives. A subscription may hold at
    most 4 samples at once (the services' ``max_borrowed``): keep ``copy()``
    of a message, not the ``Received`` itself, beyond the next few."""

    __slots__ = ("_sample", "msg")

    def __init__(self, sample, msg):
        self._sample = sample
        self.msg = msg

    @property
    def seq(self) -> int:
        """The publisher's sequence number."""
        return self.msg.header.seq

    @property
    def header(self) -> m.Header:
        """Sequence number and stamps."""
        return self.msg.header

    def age_ns(self) -> int:
        """Now minus the publish stamp (ns)."""
        return monotonic_ns() - self.msg.header.publish_ns

    def copy(self):
        """A copy of the message that outlives the sample."""
        return self.msg.copy()

    # numpy views of the used part of each array, by message type.
    def _n(self) -> int:
        return min(int(self.msg.n), m.MAX_JOINTS)

    @property
    def q(self) -> np.ndarray:
        """Joint angles (JointState: n; Horizon: nodes x n)."""
        if isinstance(self.msg, m.Horizon):
            return _view(self.msg.q, self.nodes)[:, : self._n()]
        return _view(self.msg.q, self._n())

    @property
    def qd(self) -> np.ndarray:
        """Joint velocities (JointState: n; Horizon: nodes x n)."""
        if isinstance(self.msg, m.Horizon):
            return _view(self.msg.qd, self.nodes)[:, : self._n()]
        return _view(self.msg.qd, self._n())

    @property
    def tau(self) -> np.ndarray:
        """Torques (JointState, TorqueCommand: n; Horizon: nodes x n)."""
        if isinstance(self.msg, m.Horizon):
            return _view(self.msg.tau, self.nodes)[:, : self._n()]
        return _view(self.msg.tau, self._n())

    @property
    def nodes(self) -> int:
        """A Horizon's node count."""
        return min(int(self.msg.nodes), m.MAX_NODES)

    @property
    def t(self):
        """Run time (s) of a JointState or ObstacleSet; a Horizon's node times (s after t0_ns)."""
        if isinstance(self.msg, m.Horizon):
            return _view(self.msg.t, self.nodes)
        return self.msg.t

    @property
    def obstacles(self) -> np.ndarray:
        """An ObstacleSet's obstacles as a (count, 5) array of x, y, vx, vy, radius."""
        count = min(int(self.msg.count), m.MAX_OBSTACLES)
        return _view(self.msg.obstacles).view(np.float64).reshape(m.MAX_OBSTACLES, 5)[:count]


class Subscription:
    """A subscriber on one topic of a set. Iterate it for samples, in order;
    the queue is the topic's observer buffer (256 samples on the 1 kHz
    topics), so a Python loop that falls behind for less than that loses
    nothing."""

    def __init__(self, port, topic: Topic, service):
        self._port = port
        self._service = service
        self.topic = topic

    def receive(self) -> Optional[Received]:
        """The next queued sample, or None (never blocks)."""
        sample = self._port.receive()
        if sample is None:
            return None
        return Received(sample, sample.payload().contents)

    def samples(self, timeout: Optional[float] = None, poll: float = 0.0005) -> Iterator[Received]:
        """Samples as they arrive; stops after ``timeout`` seconds without
        one (never, when None). Between empty polls it sleeps ``poll`` s."""
        last = time.monotonic()
        while True:
            r = self.receive()
            if r is not None:
                last = time.monotonic()
                yield r
                continue
            if timeout is not None and time.monotonic() - last > timeout:
                return
            time.sleep(poll)

    def __iter__(self) -> Iterator[Received]:
        return self.samples()

    def close(self):
        """Releases the subscriber and its service."""
        if self._port is not None:
            self._port.delete()
        self._port = None
        self._service = None


class ObstaclePublisher:
    """Publishes obstacle sets on ``world/obstacles``: the world of a set run
    with external obstacles (``[obstacles] external = true`` in the graph).
    The planner refuses a world older than 250 ms: publish at 10 Hz or more
    (the built-in source publishes at 100 Hz)."""

    def __init__(self, port, service, client: "Set"):
        self._port = port
        self._service = service
        self._client = client
        self.seq = 0

    def publish(self, obstacles: Sequence[Sequence[float]], t: Optional[float] = None) -> int:
        """Publishes ``obstacles`` (rows of x, y, vx, vy, radius; at most 16)
        as the world at run time ``t`` (s since the run's epoch; now, when
        None). Returns the sequence number sent."""
        rows = np.asarray(obstacles, dtype=np.float64).reshape(-1, 5)
        if len(rows) > m.MAX_OBSTACLES:
            raise ValueError(f"{len(rows)} obstacles: at most {m.MAX_OBSTACLES}")
        if not np.all(np.isfinite(rows)) or np.any(rows[:, 4] <= 0):
            raise ValueError("obstacles must be finite with a radius > 0")
        self.seq += 1
        msg = m.ObstacleSet()
        now = monotonic_ns()
        msg.header.seq = self.seq
        msg.header.publish_ns = now
        msg.header.origin_ns = now
        msg.count = len(rows)
        msg.t = self._client.run_time(now) if t is None else t
        for i, (x, y, vx, vy, r) in enumerate(rows):
            msg.obstacles[i] = m.ObstacleState(x, y, vx, vy, r)
        sample = self._port.loan_uninit()
        sample = sample.write_payload(msg)
        sample.send()
        return self.seq

    def close(self):
        """Releases the publisher and its service."""
        if self._port is not None:
            self._port.delete()
        self._port = None
        self._service = None


class GoalOutcome:
    """What became of a goal: ``state`` (``reached``, ``refused_invalid``,
    ``refused_collision``, ``refused_unreachable``, ``superseded``,
    ``failed``; ``timeout`` when no outcome came in time), whether it was
    accepted, seconds from its publication to the report, and the largest
    joint distance to it then (rad)."""

    def __init__(self, goal_id: int, state: str, accepted: bool, elapsed_s=None, distance=None):
        self.goal_id = goal_id
        self.state = state
        self.accepted = accepted
        self.elapsed_s = elapsed_s
        self.distance = distance

    @property
    def reached(self) -> bool:
        """Whether the arm reached the goal."""
        return self.state == "reached"

    def __repr__(self) -> str:
        return (
            f"GoalOutcome(goal_id={self.goal_id}, state={self.state!r}, accepted={self.accepted}, "
            f"elapsed_s={self.elapsed_s}, distance={self.distance})"
        )


class GoalHandle:
    """A goal sent; :meth:`wait` for its outcome."""

    def __init__(self, client: "Set", goal_id: int, status: Subscription):
        self._client = client
        self.goal_id = goal_id
        self._status = status
        self.accepted = False

    def wait(self, timeout: float = 30.0) -> GoalOutcome:
        """Waits up to ``timeout`` s for the planner's outcome (the goal
        publisher is kept, so a planner that starts late gets the goal from
        its history)."""
        until = time.monotonic() + timeout
        while time.monotonic() < until:
            r = self._status.receive()
            if r is None:
                time.sleep(0.01)
                continue
            s = r.msg
            if s.goal_id != self.goal_id:
                continue
            state = m.GOAL_STATES.get(int(s.state), "none")
            if state == "accepted":
                self.accepted = True
            elif state != "none":
                accepted = self.accepted or state == "reached"
                distance = s.distance if s.distance == s.distance else None  # NaN: no state
                return GoalOutcome(self.goal_id, state, accepted, s.elapsed_s, distance)
        return GoalOutcome(self.goal_id, "timeout", self.accepted)


class Set:
    """A connection to the running set ``name`` (one iceoryx2 node, named
    ``python-<pid>@<name>``)."""

    def __init__(self, name: str = "default"):
        iox2.set_log_level_from_env_or(iox2.LogLevel.Error)
        self.name = name
        try:
            self.node = (
                iox2.NodeBuilder.new()
                .name(iox2.NodeName.new(f"python-{os.getpid()}@{name}"))
                .signal_handling_mode(iox2.SignalHandlingMode.Disabled)
                .create(iox2.ServiceType.Ipc)
            )
        except Exception as e:  # iceoryx2 raises its own exception types
            raise HorizonClientError(f"set {name!r}: cannot create an iceoryx2 node: {e!r}") from e
        self._epoch_ns: Optional[int] = None
        self._opened: list = []
        self._goal_pub = None

    def service(self, name: str, create: bool = True):
        """Opens (``create``: or creates) topic ``name``'s service with the
        Rust side's settings."""
        t = find_topic(name)
        full = full_name(self.name, name)
        q = t.qos
        builder = (
            self.node.service_builder(iox2.ServiceName.new(full))
            .publish_subscribe(t.type)
            .history_size(q.history)
            .subscriber_max_buffer_size(max(q.buffer, t.observer_buffer))
            .enable_safe_overflow(q.safe_overflow)
            .max_publishers(q.max_publishers)
            .max_subscribers(q.max_subscribers)
            .max_nodes(q.max_nodes)
            .subscriber_max_borrowed_samples(q.max_borrowed)
        )
        try:
            return builder.open_or_create() if create else builder.open()
        except Exception as e:
            hint = "" if create else f" (is set {self.name!r} running? `horizon status --set {self.name}`)"
            raise HorizonClientError(f"cannot open service {full}: {e!r}{hint}") from e

    def subscribe(self, name: str, create: bool = True) -> Subscription:
        """A subscription to topic ``name`` (``arm/state``, ``arm/torque``,
        ``plan/horizon``, ``world/obstacles``, ``status/<service>``)."""
        t = find_topic(name)
        service = self.service(name, create)
        try:
            port = service.subscriber_builder().buffer_size(max(1, t.observer_buffer)).create()
        except Exception as e:
            raise HorizonClientError(f"cannot subscribe to {full_name(self.name, name)}: {e!r}") from e
        sub = Subscription(port, t, service)
        self._opened.append(sub)
        return sub

    def obstacle_publisher(self) -> ObstaclePublisher:
        """A publisher of obstacle sets on ``world/obstacles``."""
        service = self.service("world/obstacles")
        try:
            port = service.publisher_builder().max_loaned_samples(2).create()
        except Exception as e:
            raise HorizonClientError(f"cannot publish on {full_name(self.name, 'world/obstacles')}: {e!r}") from e
        pub = ObstaclePublisher(port, service, self)
        self._opened.append(pub)
        return pub

    def epoch_ns(self, timeout: float = 10.0) -> int:
        """The run's epoch (CLOCK_MONOTONIC ns of run time 0), from the
        plant's state: publish stamp minus run time, from the first state of
        a tick (run time > 0; the plant's state before its first tick says
        t = 0 and is published during its set-up, before the epoch). Waits
        up to ``timeout`` s (``horizon run`` starts the clock 2 s after it
        starts the services)."""
        if self._epoch_ns is None:
            sub = self.subscribe("arm/state")
            deadline = time.monotonic() + timeout
            while self._epoch_ns is None and time.monotonic() < deadline:
                r = sub.receive()
                if r is None:
                    time.sleep(0.001)
                elif r.msg.t > 0:
                    self._epoch_ns = int(r.msg.header.publish_ns - round(r.msg.t * 1e9))
            sub.close()
            if self._epoch_ns is None:
                raise HorizonClientError(f"set {self.name!r}: no state of a running plant on arm/state within {timeout} s")
        return self._epoch_ns

    def run_time(self, now_ns: Optional[int] = None) -> float:
        """Run time (s since the epoch) at ``now_ns`` (now, when None)."""
        return ((monotonic_ns() if now_ns is None else now_ns) - self.epoch_ns()) / 1e9

    def send_goal(
        self,
        q: Sequence[float],
        qd: Optional[Sequence[float]] = None,
        deadline_s: Optional[float] = None,
    ) -> "GoalHandle":
        """Sends a goal to the set's planner on ``plan/goal``: reach joint
        angles ``q`` (rad; one per joint of the set's arm), at rest or with
        velocities ``qd``, within ``deadline_s`` seconds from now (None: no
        deadline). The planner checks it (joint count, limits, collision at
        rest, reachability by the deadline) and reports on
        ``plan/goal_status``; :meth:`GoalHandle.wait` waits for the outcome.
        As ``horizon goal`` does."""
        q = [float(v) for v in q]
        if not 1 <= len(q) <= m.MAX_JOINTS:
            raise ValueError(f"q: {len(q)} angles, expected 1 to {m.MAX_JOINTS}")
        if qd is not None and len(qd) != len(q):
            raise ValueError(f"qd: {len(qd)} velocities for {len(q)} angles")
        if deadline_s is not None and not deadline_s > 0:
            raise ValueError(f"deadline_s {deadline_s}: expected a time > 0 s")
        # The status subscriber first, so that no outcome can be missed.
        status = self.subscribe("plan/goal_status")
        if self._goal_pub is None:
            service = self.service("plan/goal")
            try:
                self._goal_pub = (service.publisher_builder().max_loaned_samples(2).create(), service)
            except Exception as e:
                raise HorizonClientError(f"cannot publish on {full_name(self.name, 'plan/goal')}: {e!r}") from e
        g = m.Goal()
        now = monotonic_ns()
        g.header.seq = 1
        g.header.publish_ns = now
        g.header.origin_ns = now
        # Goal ids: the send time, unique on the machine and > 1 (goal 1 is
        # `horizon run`'s file goal), as `horizon goal` makes them.
        g.goal_id = max(now, 2)
        g.n = len(q)
        for i, v in enumerate(q):
            g.q[i] = v
        if qd is not None:
            g.flags |= m.GOAL_HAS_QD
            for i, v in enumerate(qd):
                g.qd[i] = float(v)
        if deadline_s is not None:
            g.deadline_ns = now + int(deadline_s * 1e9)
        sample = self._goal_pub[0].loan_uninit()
        sample.write_payload(g).send()
        return GoalHandle(self, g.goal_id, status)

    def close(self):
        """Releases the node (and with it every service this object opened,
        with every subscription and publisher made from it): a run checks
        that nothing of its set is left in shared memory when it ends, so an
        observer of a ``horizon run`` closes before the run's end."""
        for p in self._opened:
            p.close()
        self._opened = []
        if self._goal_pub is not None:
            self._goal_pub[0].delete()
            self._goal_pub = None
        self.node = None

    def __enter__(self) -> "Set":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def topics(self):
        """The services of this set that exist now: (full name, type name)."""
        prefix = full_name(self.name, "")
        out = []
        for details in iox2.Service.list(iox2.config.global_config(), iox2.ServiceType.Ipc):
            name = details.name().to_string()
            if name.startswith(prefix):
                out.append(name)
        return sorted(out)

