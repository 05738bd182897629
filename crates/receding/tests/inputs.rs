//! The planner's input checks: lying states and obstacle sets are refused
//! by reason, honest ones pass, and the timeouts say when data is too old.

use horizon_messages::{Header, JointState, ObstacleSet, MAX_OBSTACLES};
use horizon_receding::inputs::{check_obstacles, check_state, too_old, Lie, FUTURE_TOLERANCE_NS, WORLD_TIMEOUT_NS};

const NOW: u64 = 10_000_000_000;

fn state(n: u32) -> JointState {
    let mut s = JointState { header: Header::source(1), n, ..Default::default() };
    s.header.publish_ns = NOW - 1_000;
    s.q[0] = 0.3;
    s
}

fn obstacles() -> ObstacleSet {
    let mut o = ObstacleSet { header: Header::source(1), count: 1, ..Default::default() };
    o.header.publish_ns = NOW - 1_000;
    o.obstacles[0].x = 0.4;
    o.obstacles[0].radius = 0.05;
    o
}

#[test]
fn an_honest_state_and_world_pass() {
    assert_eq!(check_state(&state(2), 2, NOW), Ok(()));
    assert_eq!(check_obstacles(&obstacles(), NOW), Ok(()));
}

#[test]
fn lying_states_are_refused_by_reason() {
    assert_eq!(check_state(&state(3), 2, NOW), Err(Lie::WrongJoints));
    assert_eq!(check_state(&state(99), 99, NOW), Err(Lie::WrongJoints), "past the message's capacity");
    for bad in [f64::NAN, f64::INFINITY] {
        let mut s = state(2);
        s.qd[1] = bad;
        assert_eq!(check_state(&s, 2, NOW), Err(Lie::NonFinite));
    }
    // A NaN past the arm's joints is not data: not a lie.
    let mut s = state(2);
    s.q[5] = f64::NAN;
    assert_eq!(check_state(&s, 2, NOW), Ok(()));
    let mut s = state(2);
    s.header.publish_ns = NOW + FUTURE_TOLERANCE_NS + 1;
    assert_eq!(check_state(&s, 2, NOW), Err(Lie::FutureStamp));
    s.header.publish_ns = NOW + FUTURE_TOLERANCE_NS;
    assert_eq!(check_state(&s, 2, NOW), Ok(()), "within the tolerance");
}

#[test]
fn lying_obstacle_sets_are_refused_by_reason() {
    let mut o = obstacles();
    o.count = MAX_OBSTACLES as u32 + 1;
    assert_eq!(check_obstacles(&o, NOW), Err(Lie::BadCount));
    for field in 0..5 {
        let mut o = obstacles();
        let b = &mut o.obstacles[0];
        match field {
            0 => b.x = f64::NAN,
            1 => b.y = f64::INFINITY,
            2 => b.vx = f64::NAN,
            3 => b.vy = f64::NEG_INFINITY,
            _ => b.radius = -0.1,
        }
        assert_eq!(check_obstacles(&o, NOW), Err(Lie::NonFinite), "field {field}");
    }
    let mut o = obstacles();
    o.header.publish_ns = NOW + 2 * FUTURE_TOLERANCE_NS;
    assert_eq!(check_obstacles(&o, NOW), Err(Lie::FutureStamp));
}

#[test]
fn data_older_than_the_timeout_is_too_old() {
    assert!(!too_old(NOW - WORLD_TIMEOUT_NS, NOW, WORLD_TIMEOUT_NS));
    assert!(too_old(NOW - WORLD_TIMEOUT_NS - 1, NOW, WORLD_TIMEOUT_NS));
    assert!(!too_old(NOW + 5, NOW, WORLD_TIMEOUT_NS), "a stamp just ahead is not old");
}
