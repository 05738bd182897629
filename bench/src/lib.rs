//! Shared fixtures for horizon's benchmarks.
#![warn(missing_docs)]

use horizon_arm::{Arm, Ellipse, Joints, Limits, Link};

/// The thesis's 2-link arm (Table 4.1), no gravity: [`Arm::thesis_two_link`].
pub fn two_link() -> Arm {
    Arm::thesis_two_link(0.0)
}

/// A uniform n-link arm (lengths 0.5/n·2, like the thesis's 3-link arm
/// scaled): limits |q| ≤ 3.1416, |q̇| ≤ 10, |τ| ≤ 50, gravity 9.81.
pub fn uniform_arm(n: usize) -> Arm {
    uniform_arm_with(n, 50.0, 9.81, 3.1416, 10.0)
}

/// [`uniform_arm`] with the torque limit, gravity and joint limits given.
pub fn uniform_arm_with(n: usize, tau_max: f64, gravity: f64, q_max: f64, qd_max: f64) -> Arm {
    equal_links(n, 2.06, tau_max, gravity, q_max, qd_max)
}

/// One 1.5 m, 4.12 kg arm (the thesis arm's length and mass) cut into `n`
/// equal links of 4.12/n kg, gravity 9.81, ±50 Nm, ±π, ±10 rad/s: the same
/// physical object for every n, so the base joint's static gravity torque
/// stays 30.3 Nm (inside the limit) and an n-scaling benchmark measures the
/// solver and the model, not a task that gets harder with n (the
/// [`uniform_arm`] gains 2.06 kg per link: 15.2·n Nm of gravity torque at
/// the base, beyond the limit for n ≥ 4).
pub fn split_arm(n: usize) -> Arm {
    equal_links(n, 4.12 / n as f64, 50.0, 9.81, 3.1416, 10.0)
}

/// `n` equal links over 1.5 m of `mass` kg each (uniform rods).
fn equal_links(n: usize, mass: f64, tau_max: f64, gravity: f64, q_max: f64, qd_max: f64) -> Arm {
    let l = 1.5 / n as f64;
    let links: Vec<Link> = (0..n)
        .map(|_| Link {
            length: l,
            mass,
            inertia: mass * l * l / 12.0,
            com: l / 2.0,
            ellipse: Ellipse { center: l / 2.0, a: 0.32 * l / 0.5, b: 0.02 * l / 0.5 },
            q: Limits::new(-q_max, q_max),
            qd: Limits::new(-qd_max, qd_max),
            tau: Limits::new(-tau_max, tau_max),
        })
        .collect();
    Arm::new(&links, gravity).expect("uniform arm is valid")
}

/// A fixed, non-trivial joint vector.
pub fn joints(n: usize, seed: f64) -> Joints {
    let mut v = Joints::zeros();
    for i in 0..n {
        v[i] = (seed * (i as f64 + 1.0)).sin();
    }
    v
}

// ---------------------------------------------------------------------------
// Solver fixtures shared by the solve benchmarks and the profiling examples.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use horizon_arm::{ArmState, Integrator};
use horizon_nlp::{Info, NlpProblem, Settings, Solution, Solver, Start};
use horizon_ocp::{
    guess, transcribe, transcribe_with, CheckPlan, GoalPenalty, Method, Ocp, TranscribeOptions, Transcription,
};
use horizon_scenario::{Goal, Scenario};

/// The workspace's `data/` directory.
pub fn data_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..").join("data")
}

/// Loads `data/scenarios/<name>.toml`.
pub fn scenario(name: &str) -> Scenario {
    let p = data_dir().join("scenarios").join(format!("{name}.toml"));
    horizon_scenario::load(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Loads `data/experiments/exp2.toml`.
pub fn experiment2() -> Scenario {
    let p = data_dir().join("experiments").join("exp2.toml");
    horizon_scenario::load(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Solver settings of the receding-horizon benchmark (tolerance 1e-6).
/// `HORIZON_WARM_MU` overrides `warm_start_mu` (for experiments).
pub fn rh_settings() -> Settings {
    let mut s = Settings { tolerance: 1e-6, ..Default::default() };
    if let Some(mu) = std::env::var("HORIZON_WARM_MU").ok().and_then(|v| v.parse().ok()) {
        s.warm_start_mu = mu;
    }
    s
}

/// The solver's warm re-solve loop on Experiment 2, the fixture of the
/// `receding_horizon` bench (the figure RESULTS gives for "warm re-solve")
/// and of `rh_profile`: N = 16 trapezoidal, 0.6 s horizon, soft goal
/// penalty (like `crates/ocp/tests/realtime.rs`), the experiment's moving
/// obstacle, 2 clearance checks per interval; every step advances the plant
/// by `dt` along the plan, updates the transcription
/// (`Transcription::update`, rebuilding if the passive set changed) and
/// re-solves warm from the shifted solution.
///
/// It drives the transcription and the solver directly, not the planner
/// ([`horizon_receding::RecedingHorizon`], which the `window_objective` bench
/// and `rh_profile planner` run), because it measures something else: one
/// warm `Solver::solve` of a problem that is the same every step but for
/// the start state, the time and the obstacle's place. What the planner
/// does besides, and this loop does not:
/// * obstacles: the planner gets estimates (position and velocity) and plans
///   against their constant-velocity prediction plus a 2 cm margin; this
///   loop gives the solver the experiment's scripted motion itself (exp2's
///   obstacle stops at 0.6 s and moves off again at 1.2 s, where a
///   constant-velocity prediction is wrong);
/// * timing: `Plan::solve_time` covers the update, the warm-start shift, the
///   plan's extraction and the elastic and clear-of-obstacles checks; here
///   only the solve is timed ([`Self::resolve`]);
/// * after a rebuild the planner starts from the shifted primal point
///   (`Start::Cold`), this loop warm with zero multipliers; the planner
///   rebuilds at most once (`AllLinks::AfterFirstChange`), this loop each
///   time the passive set changes (or never, with `all_links`);
/// * the planner solves within a 50 ms budget and at most 200 iterations,
///   with an elastic retry; this loop has no budget, the solver's default
///   3000 iterations and no retry, and asserts that every solve succeeds;
/// * the plant here follows the plan's torque open loop (no controller).
pub struct WarmResolveLoop {
    /// Experiment 2 as loaded from `data/experiments/exp2.toml`.
    pub scenario: Scenario,
    /// Nodes of the window (both ends included).
    pub nodes: usize,
    /// Length of the window (s).
    pub horizon: f64,
    /// Time the plant advances between re-solves (s).
    pub dt: f64,
    /// Clearance check points per interval.
    pub checks: usize,
    /// The window's transcription, updated in place between re-solves.
    pub tr: Transcription,
    /// The solver, its symbolic analysis kept across re-solves.
    pub solver: Solver,
    /// The plant's state at [`Self::time`].
    pub state: ArmState,
    /// Simulated time of the current window's start (s).
    pub time: f64,
    /// Times the passive-link set changed and the transcription was rebuilt.
    pub rebuilds: usize,
    /// Clearance rows for every link (`TranscribeOptions::all_links`).
    pub all_links: bool,
    cancel: AtomicBool,
}

impl WarmResolveLoop {
    /// The window's problem from `start` at `time`: the thesis arm's soft
    /// goal penalty (weights 50, 200, 10) towards the experiment's goal.
    pub fn ocp(scenario: &Scenario, start: ArmState, time: f64, horizon: f64) -> Ocp {
        let goal = scenario.task.goal.q.expect("exp2 has a goal q");
        let penalty = GoalPenalty::soft(goal, horizon_arm::Joints::zeros(), 50.0, 200.0, 10.0);
        Ocp::from_parts(
            scenario.arm.clone(),
            start,
            Goal::default(),
            Some(penalty),
            scenario.task.w_u,
            0.0,
            None,
            scenario.obstacles.clone(),
            time,
            horizon,
        )
    }

    /// Builds the problem at t = 0 and solves it cold; clearance rows for all
    /// links if the environment variable `HORIZON_ALL_LINKS` is `1`.
    pub fn new(settings: Settings, dt: f64) -> Self {
        Self::new_with(settings, dt, std::env::var("HORIZON_ALL_LINKS").is_ok_and(|v| v == "1"))
    }

    fn transcribe(ocp: &Ocp, nodes: usize, checks: usize, all_links: bool) -> Transcription {
        let opts = TranscribeOptions { node_rows: true, all_links };
        transcribe_with(ocp, Method::Trapezoidal, nodes, &CheckPlan::uniform(nodes - 1, checks), opts).unwrap()
    }

    /// [`Self::new`] with the all-links option given.
    pub fn new_with(settings: Settings, dt: f64, all_links: bool) -> Self {
        let scenario = experiment2();
        let (nodes, horizon, checks) = (16, 0.6, 2);
        let state = scenario.task.start;
        let ocp = Self::ocp(&scenario, state, 0.0, horizon);
        let mut tr = Self::transcribe(&ocp, nodes, checks, all_links);
        let mut solver = Solver::new(&tr, settings).unwrap();
        let cancel = AtomicBool::new(false);
        let x0 = guess::straight_line(&tr, &ocp);
        let info = solver.solve(&mut tr, &Start::Cold(&x0), &cancel);
        assert!(info.status.is_success(), "cold solve: {:?}", info.status);
        WarmResolveLoop {
            scenario,
            nodes,
            horizon,
            dt,
            checks,
            tr,
            solver,
            state,
            time: 0.0,
            rebuilds: 0,
            all_links,
            cancel,
        }
    }

    /// Advances the plant by dt and prepares the shifted warm start (not timed).
    pub fn advance(&mut self) -> Solution {
        let sol = self.solver.solution().clone();
        let arm = &self.scenario.arm;
        let tr = &self.tr;
        self.state = Integrator::new(20).step_with(arm, &self.state, 0.0, self.dt, |t| tr.torque_at(&sol.x, t));
        self.time += self.dt;
        let ocp = Self::ocp(&self.scenario, self.state, self.time, self.horizon);
        if self.tr.update(&ocp).is_err() {
            // Passive set changed: rebuild (structure and symbolic analysis).
            self.rebuilds += 1;
            self.tr = Self::transcribe(&ocp, self.nodes, self.checks, self.all_links);
            let settings = self.solver.settings().clone();
            self.solver = Solver::new(&self.tr, settings).unwrap();
            let mut warm = Solution::zeros(self.tr.num_vars(), self.tr.num_cons());
            warm.x = self.tr.shifted(&sol.x, self.dt);
            return warm;
        }
        let mut warm = sol;
        warm.x = self.tr.shifted(&warm.x, self.dt);
        warm
    }

    /// The timed part: one warm re-solve.
    pub fn resolve(&mut self, warm: &Solution) -> (Duration, Info) {
        let t = Instant::now();
        let info = self.solver.solve(&mut self.tr, &Start::Warm(warm), &self.cancel);
        (t.elapsed(), info)
    }

    /// advance + resolve.
    pub fn step(&mut self) -> (Duration, Info) {
        let warm = self.advance();
        self.resolve(&warm)
    }
}

/// p-th percentile (0..=100) of a sorted slice (nearest rank).
pub fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let k = ((p / 100.0) * sorted.len() as f64).ceil() as usize;
    sorted[k.clamp(1, sorted.len()) - 1]
}

/// A 2-link trapezoidal problem for the scaling benchmark: S4's task (point
/// to point past an obstacle) with `nodes` nodes, nodes-only clearance.
pub fn scaling_problem_2link(nodes: usize) -> (Ocp, Transcription, Vec<f64>) {
    let s = scenario("s4");
    let ocp = Ocp::from_scenario(&s);
    let tr = transcribe(&ocp, Method::Trapezoidal, nodes, &CheckPlan::nodes_only(nodes - 1), true).unwrap();
    let x0 = guess::straight_line(&tr, &ocp);
    (ocp, tr, x0)
}
