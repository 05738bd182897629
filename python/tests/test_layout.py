"""The ctypes mirrors and the topic settings against `horizon messages --json`:
type names, sizes, alignments, every field's name, offset, size, element type
and shape, each topic's type and observer buffer, the QoS and the iceoryx2
version. A layout is checked, never trusted."""

import ctypes
import importlib.metadata
import json
import subprocess

import iceoryx2 as iox2

from horizon_client import messages as m
from horizon_client.topics import ICEORYX2_VERSION, LATEST_VALUE, TOPICS, STATUS_TOPIC


def catalog(horizon):
    out = subprocess.run([horizon, "messages", "--json"], check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def element_and_shape(t):
    shape = []
    while issubclass(t, ctypes.Array):
        shape.append(t._length_)
        t = t._type_
    name = t.type_name() if hasattr(t, "type_name") else iox2.get_type_name(t)
    return name, shape


def test_every_type_has_a_mirror_with_the_same_layout(horizon):
    types = catalog(horizon)["types"]
    assert {t["name"] for t in types} == set(m.TYPES), "a message type without a mirror, or a mirror without a type"
    for t in types:
        cls = m.TYPES[t["name"]]
        assert cls.type_name() == t["type_name"], t["name"]
        assert ctypes.sizeof(cls) == t["size"], t["name"]
        assert ctypes.alignment(cls) == t["align"], t["name"]
        assert [f[0] for f in cls._fields_] == [f["name"] for f in t["fields"]], t["name"]
        for f in t["fields"]:
            ours = getattr(cls, f["name"])
            where = f"{t['name']}.{f['name']}"
            assert ours.offset == f["offset"], where
            assert ours.size == f["size"], where
            ftype = dict(cls._fields_)[f["name"]]
            assert element_and_shape(ftype) == (f["type"], f["shape"]), where


def qos_of(q):
    return {
        "history": q.history,
        "buffer": q.buffer,
        "safe_overflow": q.safe_overflow,
        "max_publishers": q.max_publishers,
        "max_subscribers": q.max_subscribers,
        "max_nodes": q.max_nodes,
        "max_borrowed": q.max_borrowed,
    }


def test_topics_and_qos_are_the_rust_sides(horizon):
    c = catalog(horizon)
    by_service = {t["service"]: t for t in c["types"] if t["service"]}
    assert set(by_service) == set(TOPICS) | {STATUS_TOPIC.name}
    for name, topic in list(TOPICS.items()) + [(STATUS_TOPIC.name, STATUS_TOPIC)]:
        rust = by_service[name]
        assert topic.type.type_name() == rust["type_name"], name
        assert topic.observer_buffer == rust["observer_buffer"] == rust["qos"]["max_buffer"], name
        theirs = {k: v for k, v in rust["qos"].items() if k != "max_buffer"}
        assert qos_of(topic.qos) == theirs, name
    assert qos_of(LATEST_VALUE) == {k: v for k, v in c["qos"].items() if k != "max_buffer"}


def test_the_installed_iceoryx2_is_the_rust_sides(horizon):
    assert catalog(horizon)["iceoryx2"] == ICEORYX2_VERSION == importlib.metadata.version("iceoryx2")
