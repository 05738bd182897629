//! The message layouts other languages' bindings rely on, pinned at compile
//! time: a change of a size, an offset or an alignment is a build error, not
//! a test failure found later. The derived iceoryx2 type names are checked
//! by `tests/messages.rs` (`ZeroCopySend::type_name` is not a `const fn`).

use core::mem::{align_of, offset_of, size_of};

use crate::{
    Goal, GoalStatus, Header, Horizon, JointState, ObstacleSet, ObstacleState, SeriesStatus, ServiceStatus,
    StatusCounters, StatusPercentiles, TorqueCommand, MAX_GAINS, MAX_NODES, MAX_SERIES,
};

const _: () = {
    assert!(size_of::<Header>() == 24);
    assert!(size_of::<JointState>() == 24 + 8 + 8 + 8 + 3 * 64);
    assert!(offset_of!(JointState, q) == 48);
    assert!(size_of::<TorqueCommand>() == 24 + 8 + 24 + 64);
    assert!(offset_of!(TorqueCommand, tau) == 56);
    assert!(size_of::<ObstacleState>() == 40);
    assert!(size_of::<ObstacleSet>() == 24 + 16 + 16 * 40);
    assert!(offset_of!(Horizon, q0) == 88);
    assert!(offset_of!(Horizon, t) == 88 + 128);
    assert!(offset_of!(Horizon, q) == 88 + 128 + 8 * MAX_NODES);
    assert!(offset_of!(Horizon, gains) == 88 + 128 + 8 * MAX_NODES + 3 * 64 * MAX_NODES);
    assert!(offset_of!(Horizon, gains) == 25_816);
    assert!(MAX_GAINS == 128);
    assert!(size_of::<Horizon>() == 25_816 + 8 * MAX_GAINS * MAX_NODES);
    assert!(size_of::<Horizon>() == 156_888);
    assert!(size_of::<JointState>() == 240);
    assert!(size_of::<TorqueCommand>() == 120);
    assert!(size_of::<ObstacleSet>() == 680);
    assert!(align_of::<JointState>() == 8);
    assert!(align_of::<Horizon>() == 8);
    assert!(align_of::<ObstacleSet>() == 8);
    assert!(offset_of!(Goal, goal_id) == 24);
    assert!(offset_of!(Goal, n) == 32);
    assert!(offset_of!(Goal, flags) == 36);
    assert!(offset_of!(Goal, deadline_ns) == 40);
    assert!(offset_of!(Goal, q) == 48);
    assert!(offset_of!(Goal, qd) == 48 + 64);
    assert!(size_of::<Goal>() == 176);
    assert!(align_of::<Goal>() == 8);
    assert!(offset_of!(GoalStatus, goal_id) == 24);
    assert!(offset_of!(GoalStatus, state) == 32);
    assert!(offset_of!(GoalStatus, t) == 40);
    assert!(offset_of!(GoalStatus, elapsed_s) == 48);
    assert!(offset_of!(GoalStatus, distance) == 56);
    assert!(size_of::<GoalStatus>() == 64);
    assert!(align_of::<GoalStatus>() == 8);
    assert!(size_of::<StatusPercentiles>() == 40);
    assert!(size_of::<SeriesStatus>() == 24 + 2 * 40);
    assert!(size_of::<StatusCounters>() == 56);
    assert!(MAX_SERIES == 8);
    assert!(offset_of!(ServiceStatus, pid) == 24);
    assert!(offset_of!(ServiceStatus, service) == 32);
    assert!(offset_of!(ServiceStatus, start_ns) == 56);
    assert!(offset_of!(ServiceStatus, window_start_ns) == 72);
    assert!(offset_of!(ServiceStatus, counters) == 88);
    assert!(offset_of!(ServiceStatus, n_series) == 144);
    assert!(offset_of!(ServiceStatus, series) == 152);
    assert!(size_of::<ServiceStatus>() == 152 + 8 * 104);
    assert!(size_of::<ServiceStatus>() == 984);
    assert!(align_of::<ServiceStatus>() == 8);
};
