//! The whole loop on simulated time: planner, controller and plant as the
//! services run them, but stepped by one thread on a 1 ms clock, so that a
//! run is a pure function of the scenario and the options.

use std::collections::VecDeque;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use horizon_arm::{ArmState, Integrator, Joints};
use horizon_control::{Controller, ControllerConfig, Counters, Law};
use horizon_messages::{Header, Horizon};
use horizon_receding::{
    ObstacleEstimate, PlanOutcome, PlanStats, PlannerError, PlannerSettings, RecedingHorizon, TvLqr,
};
use horizon_scenario::{Scenario, TrackingLaw};

/// Plant and controller step (s): the services' 1 kHz.
pub const STEP: f64 = 1e-3;
const STEP_NS: u64 = 1_000_000;
/// Simulated monotonic clock at t = 0 (any large value: horizon times are
/// absolute nanoseconds at the controller).
const BASE_NS: u64 = 1_000_000_000_000;
/// Goal criterion of `horizon run` (crates/cli/src/commands/run.rs,
/// `goal_time`): reached when every joint is within `GOAL_REACH` rad and
/// every speed below `GOAL_REST` rad/s; left when a joint is off by more
/// than `GOAL_LEAVE`.
const GOAL_REACH: f64 = 0.02;
const GOAL_REST: f64 = 0.05;
const GOAL_LEAVE: f64 = 0.05;

/// How to run [`closed_loop`].
#[derive(Clone, Copy, Debug)]
pub struct SimOptions {
    /// Run length (s); `None`: the task's duration + 2 s.
    pub duration: Option<f64>,
    /// Simulated time between replans (s).
    pub replan_period: f64,
    /// Simulated time from the state a plan starts from to its delivery at
    /// the controller (s). Fixed, not the solve's wall time, so that the run
    /// does not depend on the machine.
    pub plan_delay: f64,
    /// Simulated time from a whole-task guide's request to its arrival at
    /// the planner (s), as the planner service solves it on a worker thread
    /// while the windows go on (`PlannerSettings::guide_inline` off);
    /// `None`: solved inside the replan that asks for it.
    pub guide_delay: Option<f64>,
    /// Applied to the planner settings after [`PlannerSettings::from_scenario`]
    /// and the unreachable budget: the hook to study other settings.
    pub tune: fn(&mut PlannerSettings),
    /// Keep the per-step trajectory in [`SimOutcome::trajectory`] (a suite
    /// of many runs turns it off to keep memory small).
    pub record: bool,
}

impl Default for SimOptions {
    fn default() -> Self {
        // 100 ms: a release-build whole-task solve of a 2–6 link task on this
        // kind of machine takes 20–300 ms.
        SimOptions {
            duration: None,
            replan_period: 0.01,
            plan_delay: 0.002,
            guide_delay: Some(0.1),
            tune: |_| {},
            record: true,
        }
    }
}

/// One plant step: the state at `t` and the (saturated) torque applied
/// over [t, t + 1 ms).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step {
    /// Simulated time of the step's start (s).
    pub t: f64,
    /// Joint angles at `t` (rad).
    pub q: Joints,
    /// Joint velocities at `t` (rad/s).
    pub qd: Joints,
    /// The controller's torque after saturation, held over the step (N m).
    pub tau: Joints,
}

/// What a closed-loop run did.
#[derive(Clone, Debug)]
pub struct SimOutcome {
    /// Simulated run length (s).
    pub duration: f64,
    /// Min normalised clearance of the executed motion against the true
    /// obstacles (their radii included); negative: a collision.
    pub min_clearance: f64,
    /// Plant steps that ended with a negative clearance.
    pub collisions: u64,
    /// When the goal was reached for the last time (the criterion of
    /// `horizon run`); `None`: not reached, or left again afterwards.
    pub time_to_goal: Option<f64>,
    /// The goal was reached and not left again until the end of the run.
    pub held: bool,
    /// How often the arm left the goal after reaching it.
    pub left_goal: u32,
    /// Max joint error to the goal at the end of the run (rad).
    pub final_error: f64,
    /// Executed effort ∫‖τ‖² dt of the applied (saturated) torque, rectangle
    /// rule over the plant steps.
    pub effort: f64,
    /// The planner's counters at the end (replans, plans, failures, guides…).
    pub planner: PlanStats,
    /// The controller's counters at the end (modes, accepted and rejected
    /// horizons by reason).
    pub controller: Counters,
    /// Mean window objective of the plans (`Plan::objective`).
    pub mean_objective: f64,
    /// Gain schedules that failed to compute (planned-gains law only).
    pub gains_failed: u64,
    /// Per-step trajectory (empty unless [`SimOptions::record`]).
    pub trajectory: Vec<Step>,
}

/// Runs the scenario in closed loop (see the crate docs). Fails only when
/// the planner cannot be set up (e.g. no `[rhc]` table).
pub fn closed_loop(s: &Scenario, opts: &SimOptions) -> Result<SimOutcome, PlannerError> {
    let mut settings = PlannerSettings::from_scenario(s)?;
    // No solve reaches it: iteration limits, not the machine's load, decide.
    settings.budget = Duration::from_secs(3600);
    if let Some(g) = settings.guide.as_mut() {
        g.max_time = None;
    }
    settings.guide_inline = opts.guide_delay.is_none();
    (opts.tune)(&mut settings);
    let mut planner = RecedingHorizon::new(s, settings)?;
    let rhc = s.rhc.ok_or_else(|| PlannerError::Config("no [rhc] table".into()))?;
    let arm = s.arm.clone();
    let n = arm.n();
    let law = Law::from_scenario(rhc.controller.law);
    let cfg = ControllerConfig { law, default_validity_ns: (rhc.control * 1e9) as u64, ..ControllerConfig::default() };
    let mut ctl = Controller::new(arm.clone(), cfg);
    let mut lqr = (rhc.controller.law == TrackingLaw::PlannedGains)
        .then(|| TvLqr::new(&arm, rhc.controller.lqr, horizon_messages::MAX_NODES));
    let cancel = AtomicBool::new(false);
    let integ = Integrator::new(4);

    let duration = opts.duration.unwrap_or(s.task.duration + 2.0);
    let steps = (duration / STEP).round() as usize;
    let period = ((opts.replan_period / STEP).round() as usize).max(1);
    let delay = (opts.plan_delay / STEP).round() as usize;
    let goal = s.task.goal.q;
    let mut state: ArmState = s.task.start;
    // Horizons in flight to the controller: (delivery step, message).
    let mut in_flight: VecDeque<(usize, Box<Horizon>)> = VecDeque::new();
    let (mut seq, mut objective_sum, mut plans, mut gains_failed) = (0u64, 0.0, 0u64, 0u64);
    let (mut min_clearance, mut collisions, mut effort) = (f64::INFINITY, 0u64, 0.0);
    let (mut reached, mut left_goal, mut final_error) = (None, 0u32, f64::NAN);
    let mut trajectory = Vec::with_capacity(if opts.record { steps } else { 0 });
    let guide_delay = opts.guide_delay.map(|d| (d / STEP).round() as usize).unwrap_or(0);
    // A guide solved at once, delivered `guide_delay` steps later.
    let mut guide_in_flight: Option<(usize, horizon_receding::GuideSolution)> = None;

    for k in 0..steps {
        let t = k as f64 * STEP;
        let now = BASE_NS + k as u64 * STEP_NS;
        if guide_in_flight.as_ref().is_some_and(|(due, _)| *due <= k) {
            if let Some((_, g)) = guide_in_flight.take() {
                planner.set_guide(g);
            }
        }
        if k % period == 0 {
            let obstacles: Vec<ObstacleEstimate> =
                s.obstacles.iter().map(|o| ObstacleEstimate::sampled(o, t, 0.01)).collect();
            let outcome = planner.plan(t, &state, &obstacles, &cancel);
            if let Some(req) = planner.take_guide_request() {
                guide_in_flight = Some((k + guide_delay, req.solve()));
            }
            if let PlanOutcome::Planned(p) = outcome {
                // Failed outcomes publish nothing (the planner's counters say
                // how many); nothing raises `cancel`, so nothing is preempted.
                objective_sum += p.objective;
                plans += 1;
                let gains = match lqr.as_mut() {
                    Some(g) => {
                        let ok = g.compute(&p.t, &p.q, &p.qd, &p.tau).is_ok();
                        gains_failed += !ok as u64;
                        ok.then_some(&*g)
                    }
                    None => None,
                };
                seq += 1;
                let mut h = Horizon::boxed_zeroed();
                p.write_horizon(&mut h, n, gains, BASE_NS + (p.t0 * 1e9).round() as u64, (rhc.control * 1e9) as u64);
                h.header = Header { seq, publish_ns: 0, origin_ns: 0 };
                h.status = horizon_receding::status_code(p.status);
                in_flight.push_back((k + delay, h));
            }
        }
        while in_flight.front().is_some_and(|(due, _)| *due <= k) {
            if let Some((_, h)) = in_flight.pop_front() {
                // A rejection is counted by the controller.
                let _ = ctl.offer(&h, &state.q, &state.qd, now);
            }
        }
        let tau = arm.saturate(&ctl.tick(&state.q, &state.qd, now).tau);
        if opts.record {
            trajectory.push(Step { t, q: state.q, qd: state.qd, tau });
        }
        effort += tau.norm_squared() * STEP;
        state = integ.step(&arm, &state, &tau, STEP);
        let t_next = t + STEP;
        let c = arm.clearance(&state.q, &s.obstacles_at(t_next)).value;
        min_clearance = min_clearance.min(c);
        collisions += (c < 0.0) as u64;
        if let Some(g) = goal {
            let err = (0..n).map(|i| (state.q[i] - g[i]).abs()).fold(0.0, f64::max);
            let at_rest = (0..n).all(|i| state.qd[i].abs() < GOAL_REST);
            match reached {
                None if err < GOAL_REACH && at_rest => reached = Some(t_next),
                Some(_) if err > GOAL_LEAVE => {
                    reached = None;
                    left_goal += 1;
                }
                _ => {}
            }
            final_error = err;
        }
    }
    Ok(SimOutcome {
        duration: steps as f64 * STEP,
        min_clearance,
        collisions,
        time_to_goal: reached,
        held: reached.is_some(),
        left_goal,
        final_error,
        effort,
        planner: planner.stats(),
        controller: ctl.counters,
        mean_objective: if plans > 0 { objective_sum / plans as f64 } else { f64::NAN },
        gains_failed,
        trajectory,
    })
}
