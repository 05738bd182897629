//! The receding-horizon planner.

use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use horizon_arm::{Arm, ArmState, Joints};
use horizon_nlp::{Barrier, NlpProblem, Settings, Solution, Solver, Start, Status};
use horizon_ocp::{guess, transcribe_with, CheckPlan, GoalPenalty, Method, Ocp, OcpError, TranscribeOptions, Transcription};
use horizon_scenario::{Goal, Scenario};

use crate::plan::{Plan, PlanOutcome, PlanStats};
use crate::prediction::ObstacleEstimate;

/// How the planner plans.

/// Samples per interval of the check that a `SolvedElastic` plan stays clear
/// of the obstacles themselves ([`Plan::clear_of_obstacles`]).
const CLEAR_CHECKS_PER_INTERVAL: usize = 8;

#[derive(Clone, Debug)]
pub struct PlannerSettings {
    pub method: Method,
    /// Nodes over the prediction horizon (both ends included).
    pub nodes: usize,
    /// Prediction horizon (s).
    pub prediction: f64,
    /// Extra clearance check points per interval (fixed: the shape must not
    /// change between replans).
    pub clearance_points: usize,
    pub tolerance: f64,
    pub max_iterations: usize,
    /// Wall-clock budget of one replan (the solve, and the elastic retry if
    /// there is one).
    pub budget: Duration,
    /// Share of `budget` kept for the elastic retry (0 ≤ share < 1; 0: no
    /// retry). When the problem as posed fails — infeasible, out of
    /// iterations or out of time — from a start state that is clear of every
    /// obstacle, the planner solves it once more in the solver's elastic
    /// (ℓ1 least-violation) mode, from the same starting point, within what
    /// is left of the budget; the first solve gets `budget · (1 − share)`.
    /// A retry whose point violates no clearance row is an ordinary solved
    /// plan; otherwise the plan is published with status `SolvedElastic`
    /// ([`Plan::retried`](crate::Plan::retried)), which no controller executes.
    pub retry_share: f64,
    /// Soft goal weights: running, terminal position, terminal velocity.
    pub w_goal_path: f64,
    pub w_goal_terminal: f64,
    pub w_goal_terminal_qd: f64,
    /// Obstacle data that moves a predicted obstacle by more than this (m)
    /// makes a solve in flight stale.
    pub preempt_distance: f64,
    /// Safety margin (m) added to every obstacle's radius in the plan, so
    /// that tracking error and prediction error do not turn a tangent plan
    /// into a collision of the executed motion.
    pub clearance_margin: f64,
    /// When to keep clearance rows for every link, passive or not
    /// ([`horizon_ocp::TranscribeOptions::all_links`]).
    pub all_links: AllLinks,
    /// The solver's barrier update rule for every replan
    /// ([`horizon_nlp::Barrier`]; default `Monotone`).
    pub barrier: Barrier,
}

/// When the planner keeps clearance rows for passive links too. Rows for all
/// links make the structure independent of where the obstacles are, so it
/// never changes and the planner never rebuilds (a rebuild is a new
/// transcription, a new symbolic analysis and a cold start); but they make
/// every solve larger (2-link N = 16: 182 instead of 92–137 rows).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AllLinks {
    /// Drop passive links' rows; rebuild whenever the passive set changes.
    Never,
    /// Rows for every link from the start: never rebuild.
    Always,
    /// Start without passive links' rows; the first time the passive set
    /// changes, rebuild with rows for every link, so a run rebuilds at most
    /// once and runs whose passive set never changes pay nothing.
    AfterFirstChange,
}

impl PlannerSettings {
    /// Settings from an experiment's `[rhc]` and `[solver]` sections.
    pub fn from_scenario(s: &Scenario) -> Result<Self, PlannerError> {
        let rhc = s.rhc.ok_or_else(|| {
            PlannerError::Config(format!("{}: an experiment needs an [rhc] table", s.source.display()))
        })?;
        Ok(PlannerSettings {
            method: s.solver.method,
            nodes: rhc.nodes,
            prediction: rhc.prediction,
            clearance_points: s.solver.clearance_points.unwrap_or(2),
            tolerance: s.solver.tolerance.max(1e-6),
            max_iterations: s.solver.max_iterations.min(200),
            budget: Duration::from_millis(50),
            // Measured on orbit-walk: the retries took 10–22 iterations,
            // 2–9 ms on a loaded 2-core machine; 30 % of 50 ms is 15 ms.
            retry_share: 0.3,
            w_goal_path: 50.0,
            w_goal_terminal: 200.0,
            w_goal_terminal_qd: 10.0,
            preempt_distance: 0.01,
            clearance_margin: 0.02,
            all_links: AllLinks::AfterFirstChange,
            barrier: Barrier::Monotone,
        })
    }
}

/// Why a planner could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum PlannerError {
    #[error("planner configuration: {0}")]
    Config(String),
    #[error(transparent)]
    Ocp(#[from] OcpError),
    #[error("solver setup: {0}")]
    Solver(#[from] horizon_nlp::SetupError),
}

/// A receding-horizon planner for one experiment.
pub struct RecedingHorizon {
    settings: PlannerSettings,
    arm: Arm,
    goal: Joints,
    goal_qd: Joints,
    w_u: f64,
    tr: Transcription,
    solver: Solver,
    /// The last successful solution and the absolute time of its first node.
    previous: Option<(Solution, f64)>,
    /// The last successful plan's primal point and time, kept after a failed
    /// solve: its multipliers may be what failed, its trajectory is still a
    /// far better start than the straight line.
    last_good: Option<(Vec<f64>, f64)>,
    stats: PlanStats,
}

impl RecedingHorizon {
    /// Builds the planner (transcription and solver, symbolic analysis
    /// included) for an experiment, shaped around its start state.
    pub fn new(scenario: &Scenario, settings: PlannerSettings) -> Result<Self, PlannerError> {
        let goal = scenario.task.goal.q.ok_or_else(|| {
            PlannerError::Config(format!("{}: task.goal.q is needed to plan towards a goal", scenario.source.display()))
        })?;
        let goal_qd = scenario.task.goal.qd.unwrap_or_else(Joints::zeros);
        let estimates: Vec<ObstacleEstimate> = scenario
            .obstacles
            .iter()
            .map(|o| ObstacleEstimate::fixed(o.position(0.0), o.radius))
            .collect();
        let ocp = Self::ocp_for(
            &scenario.arm,
            &settings,
            goal,
            goal_qd,
            scenario.task.w_u,
            &scenario.task.start,
            0.0,
            &estimates,
        );
        let tr = Self::build(&ocp, &settings, false)?;
        let solver = Solver::new(&tr, Self::solver_settings(&settings))?;
        Ok(RecedingHorizon {
            arm: scenario.arm.clone(),
            goal,
            goal_qd,
            w_u: scenario.task.w_u,
            tr,
            solver,
            previous: None,
            last_good: None,
            stats: PlanStats::default(),
            settings,
        })
    }

    fn solver_settings(s: &PlannerSettings) -> Settings {
        Settings {
            tolerance: s.tolerance,
            max_iter: s.max_iterations,
            max_time: Some(s.budget),
            barrier: s.barrier,
            ..Default::default()
        }
    }

    /// `changed`: the passive set has changed before (a rebuild).
    fn build(ocp: &Ocp, s: &PlannerSettings, changed: bool) -> Result<Transcription, OcpError> {
        let all_links = match s.all_links {
            AllLinks::Never => false,
            AllLinks::Always => true,
            AllLinks::AfterFirstChange => changed,
        };
        // Every method has nodes − 1 intervals (LGL: between its LGL points).
        let opts = TranscribeOptions { node_rows: true, all_links };
        transcribe_with(ocp, s.method, s.nodes, &CheckPlan::uniform(s.nodes - 1, s.clearance_points), opts)
    }

    #[allow(clippy::too_many_arguments)]
    fn ocp_for(
        arm: &Arm,
        s: &PlannerSettings,
        goal: Joints,
        goal_qd: Joints,
        w_u: f64,
        state: &ArmState,
        t_now: f64,
        obstacles: &[ObstacleEstimate],
    ) -> Ocp {
        let mut start = *state;
        // The measured state may sit a hair outside a limit; the OCP's start
        // is a fixed variable and must lie within its bounds.
        for i in 0..arm.n() {
            let l = arm.link(i);
            start.q[i] = l.q.clamp(start.q[i]);
            start.qd[i] = l.qd.clamp(start.qd[i]);
        }
        Ocp::from_parts(
            arm.clone(),
            start,
            Goal::default(),
            Some(GoalPenalty {
                q: goal,
                qd: goal_qd,
                w_path: s.w_goal_path,
                w_terminal: s.w_goal_terminal,
                w_terminal_qd: s.w_goal_terminal_qd,
            }),
            w_u,
            0.0,
            None,
            obstacles
                .iter()
                .map(|o| ObstacleEstimate { radius: o.radius + s.clearance_margin, ..*o }.predict(t_now, s.prediction))
                .collect(),
            t_now,
            s.prediction,
        )
    }

    /// Counters so far.
    pub fn stats(&self) -> PlanStats {
        self.stats
    }

    pub fn settings(&self) -> &PlannerSettings {
        &self.settings
    }

    /// NLP size (variables, constraints).
    pub fn size(&self) -> (usize, usize) {
        (self.solver.num_vars(), self.solver.num_cons())
    }

    /// Plans from `state` measured at absolute time `t_now` with the given
    /// obstacle estimates. `cancel` preempts the solve (checked every iteration).
    pub fn plan(&mut self, t_now: f64, state: &ArmState, obstacles: &[ObstacleEstimate], cancel: &AtomicBool) -> PlanOutcome {
        self.stats.replans += 1;
        let started = Instant::now();
        let ocp = Self::ocp_for(&self.arm, &self.settings, self.goal, self.goal_qd, self.w_u, state, t_now, obstacles);
        match self.tr.update(&ocp) {
            Ok(()) => {}
            Err(_) => {
                // The passive set changed (or the shape): rebuild once.
                match Self::build(&ocp, &self.settings, true)
                    .map_err(PlannerError::from)
                    .and_then(|tr| Ok((Solver::new(&tr, Self::solver_settings(&self.settings))?, tr)))
                {
                    Ok((solver, tr)) => {
                        self.tr = tr;
                        self.solver = solver;
                        self.previous = None;
                        self.stats.rebuilds += 1;
                    }
                    Err(_) => {
                        self.stats.failed += 1;
                        return PlanOutcome::Failed { status: Status::NumericalError, iterations: 0 };
                    }
                }
            }
        }
        // An obstacle already inside an ellipse makes the problem infeasible
        // as posed: solve the elastic problem to get the least-violating escape.
        let invaded = self.arm.clearance(&ocp.start.q, &ocp.obstacles_at(0.0)).value < 0.0;
        self.solver.settings_mut().elastic = invaded;

        let warm = self.previous.as_ref().and_then(|(sol, t_prev)| {
            let dt = t_now - t_prev;
            (dt >= 0.0 && dt < self.settings.prediction).then(|| {
                let mut w = sol.clone();
                w.x = self.tr.shifted(&sol.x, dt);
                w
            })
        });
        // No multipliers to carry over (after a rebuild the rows are new;
        // after a failure they may be what failed), but the variables are laid
        // out the same: start from the last good plan's primal point, shifted,
        // rather than from the straight line.
        let primal = match &warm {
            Some(_) => None,
            None => self.last_good.as_ref().and_then(|(x, t_prev)| {
                let dt = t_now - t_prev;
                (dt >= 0.0 && dt < self.settings.prediction && x.len() == self.tr.num_vars()).then(|| self.tr.shifted(x, dt))
            }),
        };
        let retry = !invaded && self.settings.retry_share > 0.0;
        self.solver.settings_mut().max_time =
            Some(if retry { self.settings.budget.mul_f64(1.0 - self.settings.retry_share.min(0.9)) } else { self.settings.budget });
        let mut x0_cold = None;
        let info = match (&warm, &primal) {
            (Some(w), _) => self.solver.solve(&mut self.tr, &Start::Warm(w), cancel),
            (None, Some(x0)) => {
                self.stats.primal_warm_starts += 1;
                self.solver.solve(&mut self.tr, &Start::Cold(x0), cancel)
            }
            (None, None) => {
                self.stats.cold_starts += 1;
                let x0 = guess::straight_line(&self.tr, &ocp);
                let info = self.solver.solve(&mut self.tr, &Start::Cold(&x0), cancel);
                x0_cold = Some(x0);
                info
            }
        };
        let mut info = info;
        let mut iterations = info.iterations;
        let mut retried = false;
        if retry && info.status != Status::Cancelled && !info.status.is_success() {
            // The problem as posed has no solution the solver could find
            // (typically: the arm is committed to a passage by its speed and
            // the torque limits, and the newest prediction closes the
            // margin). Solve the ℓ1-elastic problem from the same start for
            // the least-violating plan, in what is left of the budget.
            let x0 = match (&warm, &primal, &x0_cold) {
                (Some(w), _, _) => &w.x,
                (None, Some(x), _) | (None, None, Some(x)) => x,
                (None, None, None) => unreachable!("every solve above has a start"),
            };
            let left = self.settings.budget.saturating_sub(started.elapsed());
            let s = self.solver.settings_mut();
            s.elastic = true;
            s.max_time = Some(left);
            let first = info.status;
            info = self.solver.solve(&mut self.tr, &Start::Cold(x0), cancel);
            self.solver.settings_mut().elastic = false;
            self.stats.retries += 1;
            iterations += info.iterations;
            retried = true;
            if !(info.status.is_success() || info.status == Status::SolvedElastic || info.status == Status::Cancelled) {
                // Report why the problem as posed failed.
                info.status = first;
            }
        }
        let usable = info.status.is_success() || ((invaded || retried) && info.status == Status::SolvedElastic);
        if info.status == Status::Cancelled {
            self.stats.preempted += 1;
            return PlanOutcome::Preempted { iterations };
        }
        if !usable {
            self.stats.failed += 1;
            // A failed warm start must not poison the next one.
            self.previous = None;
            return PlanOutcome::Failed { status: info.status, iterations };
        }
        let x = self.solver.solution().x.clone();
        let nodes = self.tr.node_states(&x);
        // A least-violating plan is a good primal start for the next replan,
        // but its multipliers (≈ the elastic penalty on the violated rows)
        // are not those of the problem as posed.
        let relaxed = retried && info.status == Status::SolvedElastic;
        self.previous = if relaxed { None } else { Some((self.solver.solution().clone(), t_now)) };
        self.last_good = Some((x.clone(), t_now));
        self.stats.planned += 1;
        if invaded {
            self.stats.escapes += 1;
        }
        if relaxed {
            self.stats.relaxed += 1;
        }
        // A least-violating plan may still be executable: if it cuts only
        // into the safety margin, i.e. along its dense trajectory every link
        // stays clear of every predicted obstacle's own radius.
        let clear_of_obstacles = info.status.is_success() || {
            let mut bare = ocp.clone();
            for o in &mut bare.obstacles {
                o.radius -= self.settings.clearance_margin;
            }
            horizon_ocp::report::continuous_clearance(&self.tr, &bare, &x, CLEAR_CHECKS_PER_INTERVAL) >= 0.0
        };
        PlanOutcome::Planned(Plan {
            t0: t_now,
            t: nodes.iter().map(|n| n.0).collect(),
            q: nodes.iter().map(|n| n.1).collect(),
            qd: nodes.iter().map(|n| n.2).collect(),
            tau: nodes.iter().map(|n| n.3).collect(),
            from: *state,
            status: info.status,
            escape: invaded,
            retried,
            violation: info.primal_infeasibility,
            clear_of_obstacles,
            objective: info.objective,
            iterations,
            solve_time: started.elapsed().as_secs_f64(),
        })
    }
}
