//! The control law must not touch the heap after setup: a counting global
//! allocator is armed while the controller ticks with horizons arriving,
//! being accepted, rejected for every reason, expiring and braking; and
//! while the service's loop ([`ControlLoop`]) checks joint states, lying
//! ones among them.

use horizon_arm::{Arm, ArmState, Integrator, Joints};
use horizon_control::{plan, ControlLoop, Controller, ControllerConfig, Law, Reject, StateReject};
use horizon_messages::{horizon_flags, mode, status, Header, Horizon, JointState};

#[global_allocator]
static ALLOC: horizon_alloc_count::CountingAlloc = horizon_alloc_count::CountingAlloc;

fn arm() -> Arm {
    Arm::thesis_two_link(9.81)
}

#[test]
fn control_law_ticks_without_allocating() {
    const MS: u64 = 1_000_000;
    for law in [Law::Joint, Law::Workspace, Law::PlannedGains] {
        let arm = arm();
        let mut c =
            Controller::new(arm.clone(), ControllerConfig { law, plan_acceleration: true, ..Default::default() });
        let integ = Integrator::new(4);
        let from = Joints::from_column_slice(&[0.0, 1.0, 0., 0., 0., 0., 0., 0.]);
        let to = Joints::from_column_slice(&[0.6, 0.4, 0., 0., 0., 0., 0., 0.]);
        let t0 = 1_000 * MS;
        let mut s = ArmState::new(from, Joints::zeros());
        // Setup: every buffer is made here.
        let mut h = Horizon::boxed_zeroed();
        let mut bad = Horizon::boxed_zeroed();
        let mut modes = 0u32;
        let ((), allocations) = horizon_alloc_count::count(|| {
            for k in 0..4000u64 {
                let now = t0 + k * MS;
                if k % 50 == 0 && k < 1500 {
                    // A valid window of the move.
                    plan::fill_move(&mut h, &arm, k + 1, t0, (now - t0) as f64 * 1e-9, &from, &to, 1.2, 0.6, 16);
                    if law == Law::PlannedGains {
                        // Feedback gains K = [kp·I, kd·I] on every node.
                        h.flags |= horizon_flags::HAS_GAINS;
                        for node in 0..16 {
                            for r in 0..2 {
                                h.gains[node][r * 4 + r] = 150.0;
                                h.gains[node][r * 4 + 2 + r] = 25.0;
                            }
                        }
                    }
                    let _ = c.offer(&h, &s.q, &s.qd, now);
                }
                if k % 50 == 25 {
                    // Every rejection reason in turn.
                    plan::fill_move(&mut bad, &arm, k + 1, t0, (now - t0) as f64 * 1e-9, &from, &to, 1.2, 0.6, 16);
                    match (k / 50) % 5 {
                        0 => bad.status = status::INFEASIBLE,
                        1 => bad.valid_until_ns = now - 1,
                        2 => bad.q[0][0] += 1.0,
                        3 => bad.tau[2][1] = f64::INFINITY,
                        _ => bad.nodes = 0,
                    }
                    let _ = c.offer(&bad, &s.q, &s.qd, now);
                }
                let out = c.tick(&s.q, &s.qd, now);
                modes |= out.mode;
                s = integ.step(&arm, &s, &out.tau, 1e-3);
            }
            let _ = c.no_state(Some(&s.q));
        });
        assert_eq!(allocations, 0, "{law:?}: heap allocations in the control loop");
        let k = c.counters;
        assert!(k.accepted > 10, "{k:?}");
        for r in [Reject::Status, Reject::Stale, Reject::FarState, Reject::NonFinite, Reject::BadNodes] {
            assert!(k.rejected(r) > 0, "{law:?} {r:?}: {k:?}");
        }
        assert!(k.tracking_ticks > 0 && k.holding_ticks > 0, "{k:?}");
        assert_eq!(modes & mode::GAINS != 0, law == Law::PlannedGains, "{law:?}: gains law applied iff selected");
    }
}

/// The loop's state checks and the horizon's stamp checks, every reason of
/// both in turn, on the tick path the service runs (`ControlLoop::step`).
#[test]
fn the_loop_rejects_lies_without_allocating() {
    const MS: u64 = 1_000_000;
    let arm = arm();
    let mut c = ControlLoop::new(Controller::new(arm.clone(), ControllerConfig::default()), 5 * MS);
    let integ = Integrator::new(4);
    let from = Joints::from_column_slice(&[0.0, 1.0, 0., 0., 0., 0., 0., 0.]);
    let to = Joints::from_column_slice(&[0.6, 0.4, 0., 0., 0., 0., 0., 0.]);
    let t0 = 1_000 * MS;
    let mut s = ArmState::new(from, Joints::zeros());
    let mut h = Horizon::boxed_zeroed();
    let mut pending = false;
    let ((), allocations) = horizon_alloc_count::count(|| {
        for k in 0..3000u64 {
            let now = t0 + k * MS;
            let mut st = JointState {
                header: Header { seq: k + 1, publish_ns: now, origin_ns: now },
                n: 2,
                ..Default::default()
            };
            for i in 0..2 {
                st.q[i] = s.q[i];
                st.qd[i] = s.qd[i];
            }
            match k % 40 {
                5 => st.q[1] = f64::NAN,
                12 => st.n = 7,
                19 => st.header.publish_ns = now + 3 * MS,
                26 => st.header.publish_ns = now - 6 * MS,
                _ => {}
            }
            if k % 25 == 0 && k < 1500 {
                plan::fill_move(&mut h, &arm, k + 1, t0, (now - t0) as f64 * 1e-9, &from, &to, 1.2, 0.6, 16);
                h.header.publish_ns = now;
                match (k / 25) % 4 {
                    1 => h.header.publish_ns = now + 2 * MS,
                    2 => h.t0_ns = now + 10_000 * MS,
                    _ => {}
                }
                pending = true;
            }
            let out = c.step(Some(&st), pending.then_some(&*h), now);
            if out.took_horizon {
                pending = false;
            }
            let tau = Joints::from_fn(|i, _| out.cmd.tau[i]);
            s = integ.step(&arm, &s, &tau, 1e-3);
        }
    });
    assert_eq!(allocations, 0, "heap allocations in the loop's checks");
    for r in StateReject::ALL {
        assert!(c.state_rejected(r) > 0, "{r:?}");
    }
    let k = c.ctl.counters;
    for r in [Reject::FutureStamp, Reject::FutureStart] {
        assert!(k.rejected(r) > 0, "{r:?}: {k:?}");
    }
    assert!(k.accepted > 10 && k.tracking_ticks > 0 && k.no_state_ticks > 0, "{k:?}");
}
