//! Torque commands that lie (issue 15): one for another joint count or
//! stamped in the future is refused by the plant's tick when received,
//! counted by reason, never applied, and the drive brakes as without a
//! command. Simulated time: every stamp is set by hand.

use horizon_arm::{ArmState, Joints};
use horizon_messages::{Header, TorqueCommand, MAX_JOINTS};
use horizon_plant_model::{Plant, PlantConfig, PlantLoop};
use horizon_scenario::experiment;
use horizon_world::ObstacleScript;

const MS: u64 = 1_000_000;
/// The service's command timeout (5 ms).
const TIMEOUT: u64 = 5 * MS;
const EPOCH: u64 = 1_000_000 * MS;

/// The 2-link arm of the builtin experiment, at rest at its start pose, in
/// a loop of 1 ms ticks from `EPOCH`.
fn plant_loop() -> PlantLoop {
    let s = experiment::load("builtin:safe").unwrap();
    let plant = Plant::new(
        s.arm.clone(),
        ObstacleScript::default(),
        ArmState::new(s.task.start.q, Joints::zeros()),
        PlantConfig::default(),
    );
    PlantLoop::new(plant, TIMEOUT, EPOCH, MS)
}

/// A command answering state `state_seq`, published at `publish_ns`, with
/// torques within the arm's limits (|τ₁| ≤ 30, |τ₂| ≤ 6 N m).
fn command(seq: u64, state_seq: u64, publish_ns: u64, tau: [f64; 2]) -> TorqueCommand {
    let mut c = TorqueCommand {
        header: Header { seq, publish_ns, origin_ns: publish_ns },
        n: 2,
        mode: 0,
        state_seq,
        horizon_seq: 0,
        seen_horizon_seq: 0,
        tau: [0.0; MAX_JOINTS],
    };
    c.tau[..2].copy_from_slice(&tau);
    c
}

#[test]
fn the_tolerance_on_future_stamps_is_one_millisecond() {
    assert_eq!(PlantLoop::FUTURE_TOLERANCE_NS, MS);
}

/// A sound command is applied; each lie after it is refused, counted once,
/// answers nothing, and is not applied — nor is the sound command held
/// before it: the plant integrates as without a command (its drive brakes).
#[test]
fn a_command_that_lies_is_refused_counted_and_not_applied() {
    let mut p = plant_loop();
    let mut now = EPOCH;
    let st = p.next_state();
    assert!(p.receive(&command(1, st.header.seq, now, [1.0, 0.5]), 1, now));
    p.step(now);
    assert_eq!(p.plant.stats.commanded_steps, 1);
    assert_eq!(p.plant.applied_torque()[0], 1.0);

    let mut three = command(2, 0, 0, [20.0, 5.0]);
    three.n = 3;
    three.tau[2] = 1.0;
    let mut huge_n = command(3, 0, 0, [20.0, 5.0]);
    huge_n.n = u32::MAX;
    // (The lie and its publish stamp after now: 1 ms + 1 ns is just past
    // the tolerance, 0 is honest, u64::MAX is the end of time.)
    let lies = [
        (three, 0, "wrong_joints"),
        (huge_n, 0, "wrong_joints"),
        (command(4, 0, 0, [20.0, 5.0]), PlantLoop::FUTURE_TOLERANCE_NS + 1, "future_stamp"),
        (command(5, 0, 0, [20.0, 5.0]), u64::MAX, "future_stamp"),
    ];
    for (mut lie, ahead, reason) in lies {
        now += MS;
        let st = p.next_state();
        lie.state_seq = st.header.seq;
        lie.header.publish_ns = now.saturating_add(ahead);
        let (commanded, zero) = (p.plant.stats.commanded_steps, p.plant.stats.zero_torque_steps);
        assert!(!p.receive(&lie, 1, now), "{reason}: a lie answers no state");
        assert_eq!(p.held_torque(now), (None, 0), "{reason}: nothing held, not even the command before");
        p.step(now);
        assert_eq!(p.plant.stats.commanded_steps, commanded, "{reason}: not applied");
        assert_eq!(p.plant.stats.zero_torque_steps, zero + 1, "{reason}: as without a command");
        let applied = p.plant.applied_torque();
        assert!(applied[0] != 20.0 && applied[1] != 5.0, "{reason}: {applied:?}");
        assert_eq!(p.next_state().applied_torque_seq, 0, "{reason}: no command applied");
    }
    assert_eq!(p.rejected_wrong_joints, 2);
    assert_eq!(p.rejected_future_stamp, 2);
    assert_eq!(p.rejected_by_reason(), [("wrong_joints", 2), ("future_stamp", 2), ("non_finite", 0)]);
    assert_eq!(p.torque_received, 5);
    assert_eq!(p.plant.stats.rejected_commands, 0, "the non-finite counter is the plant's own");
    assert_eq!(p.plant.stats.over_limit_commands, 0);

    // Exactly at the tolerance is not a lie; the next sound command is applied.
    now += MS;
    let st = p.next_state();
    assert!(p.receive(&command(6, st.header.seq, now + PlantLoop::FUTURE_TOLERANCE_NS, [2.0, -1.0]), 1, now));
    p.step(now);
    assert_eq!(p.plant.applied_torque()[0], 2.0);
    assert_eq!(p.next_state().applied_torque_seq, 6);
    assert_eq!(p.rejected_wrong_joints + p.rejected_future_stamp, 4);
}

/// The legacy schedule and the catch-up after skipped ticks use what was
/// received too: a refused command is not integrated over any of them.
#[test]
fn a_refused_command_is_not_integrated_over_skipped_ticks() {
    let mut p = plant_loop();
    let now = EPOCH + 3 * MS;
    let mut lie = command(1, 0, now + 2 * MS, [20.0, 5.0]);
    assert!(!p.receive(&lie, 1, now));
    p.step_ticks(now, 3);
    p.catch_up(now + 5 * MS, || now + 5 * MS);
    lie.header.publish_ns = now;
    lie.n = 1;
    p.receive(&lie, 1, now + 5 * MS);
    p.step_ticks(now + 5 * MS, 2);
    assert_eq!(p.plant.stats.commanded_steps, 0);
    assert!(p.plant.stats.zero_torque_steps >= 5);
    assert_eq!((p.rejected_future_stamp, p.rejected_wrong_joints), (1, 1));
    // The drive started locked and, never released, is still locked.
    assert!(p.plant.brake_locked());
}

/// A controller without a fresh state marks its command `NO_STATE`: the
/// drive does not apply it (it cannot be a control law's answer) and brakes
/// as without a command; the next sound command is applied again.
#[test]
fn a_command_from_a_controller_without_state_makes_the_drive_brake() {
    let mut p = plant_loop();
    let now = EPOCH;
    let st = p.next_state();
    assert!(p.receive(&command(1, st.header.seq, now, [1.0, 0.5]), 1, now));
    p.step(now);
    assert_eq!(p.plant.stats.commanded_steps, 1);
    let mut blind = command(2, 0, now + MS, [3.0, 1.0]);
    blind.mode = horizon_messages::mode::NO_STATE;
    p.next_state();
    p.receive(&blind, 1, now + MS);
    p.step(now + MS);
    assert_eq!(p.plant.stats.commanded_steps, 1, "the blind command was not applied");
    assert_eq!(p.plant.stats.zero_torque_steps, 1, "the drive braked (or held) instead");
    let st = p.next_state();
    assert!(p.receive(&command(3, st.header.seq, now + 2 * MS, [1.0, 0.5]), 1, now + 2 * MS));
    p.step(now + 2 * MS);
    assert_eq!(p.plant.stats.commanded_steps, 2);
}

/// After a stall of the plant (SIGSTOP, a vCPU frozen) the loop catches up
/// the steps it missed. The command it holds is applied only to the steps
/// at whose time it was fresh: a command published as the plant woke
/// (computed from the state of the moment it froze) does not drive the
/// 190 steps before it; the drive brakes over those.
#[test]
fn a_stall_is_caught_up_braking_not_on_a_command_from_after_it() {
    let mut p = plant_loop();
    // Moving, with a sound command, up to 1.65 s.
    let mut now = EPOCH;
    for k in 0..1650u64 {
        now = EPOCH + k * MS;
        let st = p.next_state();
        p.receive(&command(k + 1, st.header.seq, now, [30.0, -6.0]), 1, now);
        p.step(now);
    }
    let before = p.plant.stats.commanded_steps;
    // Frozen for 190 ms; on waking, a saturated command arrives at once.
    let woke = now + 190 * MS;
    p.receive(&command(5000, 0, woke, [30.0, -6.0]), 1, woke);
    p.catch_up(woke, || woke);
    let caught_up = p.plant.stats.commanded_steps - before;
    assert!(caught_up <= 6, "the command drove {caught_up} of the 190 steps caught up (≤ the 5 ms timeout)");
    // The same for the legacy schedule's skipped ticks.
    let mut p = plant_loop();
    let now = EPOCH + 500 * MS;
    p.receive(&command(1, 0, now, [30.0, -6.0]), 1, now);
    p.step_ticks(now, 190);
    assert!(p.plant.stats.commanded_steps <= 6, "legacy: {} of 190", p.plant.stats.commanded_steps);
}
