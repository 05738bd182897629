"""horizon_client: watch and drive a running horizon set from Python.

>>> from horizon_client import Set
>>> s = Set("lab")                          # the set of `horizon up --set lab`
>>> for r in s.subscribe("arm/state").samples(timeout=1.0):
...     print(r.seq, r.t, r.q)              # r.q: a numpy view into shared memory

See python/README.md and docs/observability.md.
"""

from . import messages
from .client import (
    GoalHandle,
    GoalOutcome,
    HorizonClientError,
    ObstaclePublisher,
    Received,
    Set,
    Subscription,
    monotonic_ns,
)
from .topics import ICEORYX2_VERSION, LATEST_VALUE, TOPICS, Qos, Topic, full_name, topic

__all__ = [
    "messages",
    "GoalHandle",
    "GoalOutcome",
    "HorizonClientError",
    "ObstaclePublisher",
    "Received",
    "Set",
    "Subscription",
    "monotonic_ns",
    "ICEORYX2_VERSION",
    "LATEST_VALUE",
    "TOPICS",
    "Qos",
    "Topic",
    "full_name",
    "topic",
]
