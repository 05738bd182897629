//! The `planned-gains` law in closed loop on simulated time: the receding-
//! horizon planner replans every 10 ms, each plan gets its time-varying LQR
//! gains ([`TvLqr`]), the real controller (`horizon_control::Controller`
//! with `Law::PlannedGains`) tracks the newest horizon at 1 kHz with
//! τ = τ_plan + K·e and saturates, an RK4 plant integrates. Judged by what
//! cannot flake: no collision of the executed motion, goal reached and held,
//! and the gains law (not the PD fallback) did the tracking.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use horizon_arm::{ArmState, Integrator};
use horizon_control::{Controller, ControllerConfig, Law};
use horizon_messages::{mode, status, Header, Horizon};
use horizon_receding::{ObstacleEstimate, Plan, PlanOutcome, PlannerSettings, RecedingHorizon, TvLqr};
use horizon_scenario::{Scenario, TrackingLaw};

fn data(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../data").join(path)
}

fn estimates(s: &Scenario, t: f64) -> Vec<ObstacleEstimate> {
    s.obstacles.iter().map(|o| ObstacleEstimate::sampled(o, t, 0.01)).collect()
}

const BASE_NS: u64 = 1_000_000_000_000;

/// Fills `h` as the planner service does (with the gains when given).
fn fill(h: &mut Horizon, plan: &Plan, gains: Option<&TvLqr>, seq: u64, control: f64, n: usize) {
    h.clear();
    plan.write_horizon(h, n, gains, BASE_NS + (plan.t0 * 1e9).round() as u64, (control * 1e9) as u64);
    h.header = Header { seq, publish_ns: 0, origin_ns: 0 };
    h.status = if plan.status.is_success() { status::SOLVED } else { status::SOLVED_ELASTIC };
}

fn run(file: &str, duration: f64) {
    let s = horizon_scenario::load(data(file)).expect("shipped experiment loads");
    let rhc = s.rhc.unwrap();
    let settings = PlannerSettings::from_scenario(&s).unwrap();
    let mut planner = RecedingHorizon::new(&s, settings).unwrap();
    let mut lqr = TvLqr::new(&s.arm, rhc.controller.lqr, horizon_messages::MAX_NODES);
    let arm = s.arm.clone();
    let n = arm.n();
    let goal = s.task.goal.q.unwrap();
    let cfg = ControllerConfig {
        law: Law::PlannedGains,
        default_validity_ns: (rhc.control * 1e9) as u64,
        ..ControllerConfig::default()
    };
    let mut ctl = Controller::new(arm.clone(), cfg);
    let mut h = Horizon::boxed_zeroed();
    let cancel = AtomicBool::new(false);
    let integ = Integrator::new(4);
    let mut state: ArmState = s.task.start;
    let mut min_clearance = f64::INFINITY;
    let mut goal_reached_at = None;
    let mut held = true;
    let (mut gains_ticks, mut tracking_ticks, mut gains_computed) = (0u64, 0u64, 0u64);
    let mut seq = 0;
    let mut gains_time = std::time::Duration::ZERO;
    let steps = (duration / 1e-3).round() as usize;
    for k in 0..steps {
        let t = k as f64 * 1e-3;
        let now = BASE_NS + k as u64 * 1_000_000;
        if k % 10 == 0 {
            match planner.plan(t, &state, &estimates(&s, t), &cancel) {
                PlanOutcome::Planned(p) => {
                    let t_g = std::time::Instant::now();
                    let ok = lqr.compute(&p.t, &p.q, &p.qd, &p.tau).is_ok();
                    gains_time += t_g.elapsed();
                    gains_computed += ok as u64;
                    seq += 1;
                    fill(&mut h, &p, ok.then_some(&lqr), seq, rhc.control, n);
                    let _ = ctl.offer(&h, &state.q, &state.qd, now);
                }
                PlanOutcome::Preempted { .. } => panic!("nothing raised the flag"),
                PlanOutcome::Failed { status, .. } => eprintln!("t={t:.3}: replan failed: {status:?}"),
            }
        }
        let out = ctl.tick(&state.q, &state.qd, now);
        if out.mode & mode::TRACKING != 0 {
            tracking_ticks += 1;
            gains_ticks += (out.mode & mode::GAINS != 0) as u64;
        }
        state = integ.step(&arm, &state, &out.tau, 1e-3);
        assert!(state.is_finite());
        min_clearance = min_clearance.min(arm.clearance(&state.q, &s.obstacles_at(t + 1e-3)).value);
        let err = (0..n).map(|i| (state.q[i] - goal[i]).abs()).fold(0.0, f64::max);
        let at_rest = (0..n).all(|i| state.qd[i].abs() < 0.05);
        match goal_reached_at {
            None if err < 0.02 && at_rest => goal_reached_at = Some(t),
            Some(_) if err > 0.05 => held = false,
            _ => {}
        }
    }
    eprintln!(
        "{file}: min clearance {min_clearance:.4}, goal at {goal_reached_at:?}, {gains_computed} gain schedules \
         ({:.1} µs each, this build), {gains_ticks}/{tracking_ticks} tracking ticks with gains, {:?}",
        gains_time.as_secs_f64() * 1e6 / gains_computed.max(1) as f64,
        ctl.counters
    );
    assert!(gains_computed as f64 >= 0.9 * seq as f64, "gains failed too often: {gains_computed} of {seq}");
    assert!(tracking_ticks > steps as u64 / 2, "tracked only {tracking_ticks} of {steps} ticks");
    assert_eq!(gains_ticks, tracking_ticks, "every tracking tick used the gains law");
    assert!(min_clearance >= 0.0, "collision: min clearance {min_clearance}");
    assert!(goal_reached_at.is_some(), "goal not reached");
    assert!(held, "goal not held");
}

#[test]
fn gains_law_reaches_the_goal_of_the_gains_experiment_without_collision() {
    let s = horizon_scenario::load(data("experiments/gains.toml")).unwrap();
    assert_eq!(s.rhc.unwrap().controller.law, TrackingLaw::PlannedGains);
    run("experiments/gains.toml", 6.0);
}

#[test]
fn gains_law_reaches_the_goal_of_experiment_2_without_collision() {
    run("experiments/exp2.toml", 5.0);
}
