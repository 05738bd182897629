"""ctypes mirrors of horizon's message types (crates/messages).

Each class has the Rust type's field names, types and order; ``type_name()``
returns the iceoryx2 type name the Rust side registers (``#[type_name]``),
which iceoryx2 compares (with size and alignment) when a service is opened.
The layouts are checked, not trusted: ``tests/test_layout.py`` compares every
class here with ``horizon messages --json``.
"""

import ctypes

MAX_JOINTS = 8
MAX_OBSTACLES = 16
MAX_NODES = 128
MAX_GAINS = 2 * MAX_JOINTS * MAX_JOINTS
MAX_SERIES = 8
NAME_BYTES = 24

_f64 = ctypes.c_double
_u64 = ctypes.c_uint64
_u32 = ctypes.c_uint32
_i32 = ctypes.c_int32
_u8 = ctypes.c_uint8


class _Message(ctypes.Structure):
    """A horizon message: a ``#[repr(C)]`` struct with an iceoryx2 type name."""

    _type_name = ""

    @classmethod
    def type_name(cls) -> str:
        """The iceoryx2 type name (``horizon::JointState``, ...)."""
        return cls._type_name

    def copy(self):
        """A copy that outlives the shared-memory sample it was read from."""
        out = type(self)()
        ctypes.memmove(ctypes.byref(out), ctypes.byref(self), ctypes.sizeof(self))
        return out


class Header(_Message):
    """Sequence number and the publish and origin stamps (CLOCK_MONOTONIC ns)."""

    _type_name = "horizon::Header"
    _fields_ = [("seq", _u64), ("publish_ns", _u64), ("origin_ns", _u64)]


class JointState(_Message):
    """The arm's state, plant -> controller, planner, at 1 kHz (``arm/state``)."""

    _type_name = "horizon::JointState"
    _fields_ = [
        ("header", Header),
        ("n", _u32),
        ("_pad", _u32),
        ("t", _f64),
        ("applied_torque_seq", _u64),
        ("q", _f64 * MAX_JOINTS),
        ("qd", _f64 * MAX_JOINTS),
        ("tau", _f64 * MAX_JOINTS),
    ]


class TorqueCommand(_Message):
    """The controller's joint torques for the plant, at 1 kHz (``arm/torque``)."""

    _type_name = "horizon::TorqueCommand"
    _fields_ = [
        ("header", Header),
        ("n", _u32),
        ("mode", _u32),
        ("state_seq", _u64),
        ("horizon_seq", _u64),
        ("seen_horizon_seq", _u64),
        ("tau", _f64 * MAX_JOINTS),
    ]


class ObstacleState(_Message):
    """One round obstacle: centre (m), velocity (m/s), radius (m)."""

    _type_name = "horizon::ObstacleState"
    _fields_ = [("x", _f64), ("y", _f64), ("vx", _f64), ("vy", _f64), ("radius", _f64)]


class ObstacleSet(_Message):
    """Where the obstacles are at run time ``t`` (``world/obstacles``)."""

    _type_name = "horizon::ObstacleSet"
    _fields_ = [
        ("header", Header),
        ("count", _u32),
        ("_pad", _u32),
        ("t", _f64),
        ("obstacles", ObstacleState * MAX_OBSTACLES),
    ]


class Horizon(_Message):
    """The planner's trajectory for the controller (``plan/horizon``, 157 kB)."""

    _type_name = "horizon::Horizon"
    _fields_ = [
        ("header", Header),
        ("n", _u32),
        ("nodes", _u32),
        ("status", _i32),
        ("flags", _u32),
        ("state_seq", _u64),
        ("obstacle_seq", _u64),
        ("t0_ns", _u64),
        ("valid_until_ns", _u64),
        ("solve_ns", _u64),
        ("iterations", _u32),
        ("_pad", _u32),
        ("q0", _f64 * MAX_JOINTS),
        ("qd0", _f64 * MAX_JOINTS),
        ("t", _f64 * MAX_NODES),
        ("q", (_f64 * MAX_JOINTS) * MAX_NODES),
        ("qd", (_f64 * MAX_JOINTS) * MAX_NODES),
        ("tau", (_f64 * MAX_JOINTS) * MAX_NODES),
        ("gains", (_f64 * MAX_GAINS) * MAX_NODES),
    ]


class Goal(_Message):
    """A goal for the planner (``plan/goal``): reach ``q`` (with ``qd`` when
    ``flags & GOAL_HAS_QD``, at rest otherwise) by ``deadline_ns`` (0: none)."""

    _type_name = "horizon::Goal"
    _fields_ = [
        ("header", Header),
        ("goal_id", _u64),
        ("n", _u32),
        ("flags", _u32),
        ("deadline_ns", _u64),
        ("q", _f64 * MAX_JOINTS),
        ("qd", _f64 * MAX_JOINTS),
    ]


#: Goal.flags: ``qd`` is given.
GOAL_HAS_QD = 1


class GoalStatus(_Message):
    """The planner's report on one goal (``plan/goal_status``)."""

    _type_name = "horizon::GoalStatus"
    _fields_ = [
        ("header", Header),
        ("goal_id", _u64),
        ("state", _u32),
        ("_pad", _u32),
        ("t", _f64),
        ("elapsed_s", _f64),
        ("distance", _f64),
    ]


#: GoalStatus.state codes (horizon_messages::goal_state), by code.
GOAL_STATES = {
    0: "none",
    1: "accepted",
    2: "reached",
    3: "refused_unreachable",
    4: "refused_collision",
    5: "refused_invalid",
    6: "superseded",
    7: "failed",
}


class StatusPercentiles(_Message):
    """Count and p50/p99/p99.9/max (ns) of one latency series."""

    _type_name = "horizon::StatusPercentiles"
    _fields_ = [("count", _u64), ("p50_ns", _u64), ("p99_ns", _u64), ("p999_ns", _u64), ("max_ns", _u64)]


class SeriesStatus(_Message):
    """One named series: its last window's and its whole run's percentiles."""

    _type_name = "horizon::SeriesStatus"
    _fields_ = [("name", _u8 * NAME_BYTES), ("window", StatusPercentiles), ("run", StatusPercentiles)]


class StatusCounters(_Message):
    """A service's counters since it started."""

    _type_name = "horizon::StatusCounters"
    _fields_ = [
        ("ticks", _u64),
        ("deadline_misses", _u64),
        ("published", _u64),
        ("received", _u64),
        ("rejected", _u64),
        ("lost", _u64),
        ("collisions", _u64),
    ]


class ServiceStatus(_Message):
    """A service's live status, about once a second (``status/<service>``)."""

    _type_name = "horizon::ServiceStatus"
    _fields_ = [
        ("header", Header),
        ("pid", _u32),
        ("incarnation", _u32),
        ("service", _u8 * NAME_BYTES),
        ("start_ns", _u64),
        ("epoch_ns", _u64),
        ("window_start_ns", _u64),
        ("window_end_ns", _u64),
        ("counters", StatusCounters),
        ("n_series", _u32),
        ("_pad", _u32),
        ("series", SeriesStatus * MAX_SERIES),
    ]


#: Every mirror, by Rust type name (what ``horizon messages --json`` calls ``name``).
TYPES = {
    cls.__name__: cls
    for cls in (
        Header,
        JointState,
        TorqueCommand,
        ObstacleState,
        ObstacleSet,
        Horizon,
        Goal,
        GoalStatus,
        StatusPercentiles,
        SeriesStatus,
        StatusCounters,
        ServiceStatus,
    )
}
