//! The messages' behaviour through the public API: stable iceoryx2 type
//! names, zeroed and copied horizons, run namespaces, the clock, and a
//! round trip through shared memory that leaves nothing behind. (Sizes and
//! offsets are compile-time assertions in `src/layout.rs`.)

use horizon_messages::iceoryx2::prelude::ZeroCopySend;
use horizon_messages::*;

#[test]
fn stable_type_names() {
    unsafe {
        assert_eq!(<JointState as ZeroCopySend>::type_name(), "horizon::JointState");
        assert_eq!(<TorqueCommand as ZeroCopySend>::type_name(), "horizon::TorqueCommand");
        assert_eq!(<ObstacleSet as ZeroCopySend>::type_name(), "horizon::ObstacleSet");
        assert_eq!(<Horizon as ZeroCopySend>::type_name(), "horizon::Horizon");
        assert_eq!(<ServiceStatus as ZeroCopySend>::type_name(), "horizon::ServiceStatus");
        assert_eq!(<SeriesStatus as ZeroCopySend>::type_name(), "horizon::SeriesStatus");
    }
}

#[test]
fn status_names_round_trip_and_the_status_topic_is_per_service() {
    use horizon_messages::service_status::{name_bytes, name_str};
    assert_eq!(name_str(&name_bytes("controller")), "controller");
    assert_eq!(name_str(&name_bytes("a-name-longer-than-24-bytes-is-cut")).len(), 24);
    let names = ServiceNames::new("lab").unwrap();
    assert_eq!(names.status("plant"), "horizon/lab/status/plant");
    assert_eq!(ServiceStatus::default().series().len(), 0, "all-zero is a status with no series");
}

#[test]
fn zeroed_horizon_is_not_a_success() {
    let h = Horizon::boxed_zeroed();
    assert!(!status::is_success(h.status));
    assert_eq!(h.nodes, 0);
}

#[test]
fn copy_used_from_copies_the_used_rows_and_gains_only_when_flagged() {
    let mut src = Horizon::boxed_zeroed();
    src.header.seq = 7;
    src.n = 2;
    src.nodes = 3;
    src.status = status::SOLVED;
    src.flags = horizon_flags::HAS_TORQUE | horizon_flags::HAS_GAINS;
    for k in 0..4 {
        src.t[k] = k as f64;
        src.q[k][1] = 10.0 + k as f64;
        src.tau[k][0] = 20.0 + k as f64;
        src.gains[k][3] = 30.0 + k as f64;
    }
    let mut dst = Horizon::boxed_zeroed();
    dst.copy_used_from(&src);
    assert_eq!((dst.header.seq, dst.n, dst.nodes, dst.flags), (7, 2, 3, src.flags));
    assert_eq!(dst.q[2][1], 12.0);
    assert_eq!(dst.tau[2][0], 22.0);
    assert_eq!(dst.gains[2][3], 32.0);
    assert_eq!(dst.gain(2, 2, 0, 3), 32.0);
    assert_eq!(dst.q[3][1], 0.0, "rows past `nodes` are not copied");
    assert_eq!(dst.gains[3][3], 0.0);
    // Without HAS_GAINS the gains are not copied.
    src.flags = horizon_flags::HAS_TORQUE;
    src.gains[0][0] = 99.0;
    dst.copy_used_from(&src);
    assert_eq!(dst.gains[0][0], 0.0);
    assert_eq!(dst.flags, horizon_flags::HAS_TORQUE);
}

#[test]
fn names_are_namespaced_and_checked() {
    let n = ServiceNames::new("t-1").unwrap();
    assert_eq!(n.arm_state(), "horizon/t-1/arm/state");
    assert_eq!(n.plan_horizon(), "horizon/t-1/plan/horizon");
    assert!(ServiceNames::new("a/b").is_err());
    assert!(ServiceNames::new("").is_err());
    assert_ne!(ServiceNames::unique_run_id("x"), "");
}

#[test]
fn clock_is_monotonic() {
    let a = monotonic_ns();
    let b = monotonic_ns();
    assert!(b >= a && a > 0);
}

#[test]
fn in_process_round_trip_and_cleanup() {
    let names = ServiceNames::new(&ServiceNames::unique_run_id("msgtest")).unwrap();
    {
        let node = node("msgtest", &names).unwrap();
        let svc = open_service::<Horizon>(&node, &names, Qos::LATEST_VALUE).unwrap();
        let publ = publisher(&svc).unwrap();
        let sub = subscriber(&svc, Qos::LATEST_VALUE).unwrap();
        for k in 1..=3u64 {
            let mut s = loan_horizon(&publ).unwrap();
            let h = s.payload_mut();
            h.header = Header::source(k);
            h.nodes = 2;
            h.q[1][0] = k as f64;
            s.send().unwrap();
        }
        let (newest, _) = drain_latest(&sub);
        let newest = newest.expect("a sample");
        assert_eq!(newest.header.seq, 3, "latest value wins");
        assert_eq!(newest.q[1][0], 3.0);
        assert_eq!(leftover_services(&names).len(), 1);
        assert_eq!(leftover_nodes(&names).len(), 1);
    }
    assert!(leftover_services(&names).is_empty(), "service removed with its last node");
    assert!(leftover_nodes(&names).is_empty());
}

#[test]
fn goal_type_names_services_and_states() {
    unsafe {
        assert_eq!(<Goal as ZeroCopySend>::type_name(), "horizon::Goal");
        assert_eq!(<GoalStatus as ZeroCopySend>::type_name(), "horizon::GoalStatus");
    }
    let n = ServiceNames::new("t-1").unwrap();
    assert_eq!(n.plan_goal(), "horizon/t-1/plan/goal");
    assert_eq!(n.plan_goal_status(), "horizon/t-1/plan/goal_status");
    assert!(services::ALL.contains(&services::PLAN_GOAL));
    let zero = GoalStatus::default();
    assert_eq!(goal_state::name(zero.state), "none");
    assert!(!goal_state::is_final(goal_state::ACCEPTED));
    assert!(goal_state::is_final(goal_state::REACHED) && goal_state::is_final(goal_state::FAILED));
    assert!(goal_state::is_refusal(goal_state::REFUSED_INVALID));
    assert!(!goal_state::is_refusal(goal_state::SUPERSEDED));
    assert!(!Goal::default().has_qd());
}
