"""The topics of a set and the quality of service every one is opened with.

These must be exactly what the Rust side opens (crates/messages/src/qos.rs,
``Message::OBSERVER_BUFFER``, port.rs): iceoryx2 refuses to open a service
with other settings. ``tests/test_layout.py`` compares them with
``horizon messages --json``.
"""

from dataclasses import dataclass

from . import messages as m

#: The iceoryx2 version of the Rust side (pyproject pins the same).
ICEORYX2_VERSION = "0.10.0"
#: Every service name is ``ROOT/<set>/<topic>``.
ROOT = "horizon"


@dataclass(frozen=True)
class Qos:
    """iceoryx2 publish-subscribe settings (horizon_messages::Qos::LATEST_VALUE)."""

    history: int = 1
    buffer: int = 1
    safe_overflow: bool = True
    max_publishers: int = 2
    max_subscribers: int = 8
    max_nodes: int = 12
    max_borrowed: int = 4


#: The loop's preset (newest value only): the loop topics but the control path's, and the status topics.
LATEST_VALUE = Qos()
#: ``arm/state`` and ``arm/torque`` (horizon_messages::Qos::CONTROL_PATH): the
#: control path's own receivers queue 64 samples, so that one frozen a while
#: finds every sample (``lost`` then means lost).
CONTROL_PATH = Qos(buffer=64)
#: ``plan/goal`` (horizon_messages::Qos::GOAL).
GOAL = Qos(history=1, buffer=4, max_publishers=8, max_subscribers=8, max_nodes=16)
#: ``plan/goal_status`` (horizon_messages::Qos::GOAL_STATUS).
GOAL_STATUS = Qos(history=8, buffer=16, max_publishers=4, max_subscribers=8, max_nodes=16)


@dataclass(frozen=True)
class Topic:
    """One topic: its relative name, its message type and the deepest
    subscriber queue its service admits (what this client asks for, so that
    it sees every sample although Python is scheduled far less predictably
    than the 1 kHz publishers)."""

    name: str
    type: type
    observer_buffer: int
    qos: Qos = LATEST_VALUE


#: The loop's topics, by relative name.
TOPICS = {
    t.name: t
    for t in (
        Topic("arm/state", m.JointState, 256, CONTROL_PATH),
        Topic("arm/torque", m.TorqueCommand, 256, CONTROL_PATH),
        Topic("world/obstacles", m.ObstacleSet, 64),
        Topic("plan/horizon", m.Horizon, 1),
        Topic("plan/goal", m.Goal, 4, GOAL),
        Topic("plan/goal_status", m.GoalStatus, 16, GOAL_STATUS),
    )
}

#: Each service's status topic is ``status/<service>``.
STATUS_TOPIC = Topic("status/<service>", m.ServiceStatus, 1)
#: The services of a set (each has a status topic).
SERVICES = ("plant", "obstacles", "planner", "controller")


def topic(name: str) -> Topic:
    """The topic ``name`` (``arm/state``, ..., or ``status/<service>``)."""
    if name in TOPICS:
        return TOPICS[name]
    if name.startswith("status/") and name[len("status/") :] in SERVICES:
        return Topic(name, m.ServiceStatus, 1)
    known = ", ".join(list(TOPICS) + [f"status/{s}" for s in SERVICES])
    raise ValueError(f"unknown topic {name!r}: expected one of {known}")


def full_name(set_name: str, name: str) -> str:
    """The iceoryx2 service name of topic ``name`` in set ``set_name``."""
    return f"{ROOT}/{set_name}/{name}"
