//! The receding-horizon planner: [`RecedingHorizon`] and its settings
//! ([`PlannerSettings`]); how it plans is told on [`RecedingHorizon`].

use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use horizon_arm::{Arm, ArmState, JointMatrix, Joints, MAX_LINKS};
use horizon_nlp::{Barrier, NlpProblem, Settings, Solution, Solver, Start, Status};
use horizon_ocp::{
    guess, transcribe_with, CheckPlan, Effort, GoalPenalty, Method, Ocp, OcpError, TerminalQuadratic,
    TranscribeOptions, Transcription,
};
use horizon_scenario::{Goal, Scenario, WindowObjective};

use crate::plan::{Plan, PlanOutcome, PlanStats};
use crate::prediction::ObstacleEstimate;

/// Samples per interval of the check that a `SolvedElastic` plan stays clear
/// of the obstacles themselves ([`Plan::clear_of_obstacles`]).
const CLEAR_CHECKS_PER_INTERVAL: usize = 8;

/// `EffortToGo` aims to arrive at this share of the task's duration: a
/// minimum-effort approach creeps onto the goal, and the report counts the
/// goal as reached only within 0.02 rad and at rest (|q̇| < 0.05 rad/s).
const ARRIVAL_SHARE: f64 = 0.975;

/// How the planner plans.
#[derive(Clone, Debug)]
pub struct PlannerSettings {
    /// Transcription method of every window.
    pub method: Method,
    /// Nodes over the prediction horizon (both ends included).
    pub nodes: usize,
    /// Prediction horizon (s).
    pub prediction: f64,
    /// Extra clearance check points per interval (fixed: the shape must not
    /// change between replans).
    pub clearance_points: usize,
    /// The solver's convergence tolerance.
    pub tolerance: f64,
    /// The solver's iteration limit per solve.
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
    /// What each window minimises ([`WindowObjective`]; the experiment's
    /// `[rhc] objective`, default `EffortToGo`).
    pub objective: WindowObjective,
    /// `EffortToGo`: absolute (run) time by which the plan aims to be at rest
    /// on the goal (97.5 % of the task's `duration`, the time the goal is
    /// due).
    pub deadline: f64,
    /// `EffortToGo`: the shortest time-to-go the cost-to-go is evaluated for
    /// (s). Once the deadline is closer than the window's end plus this, the
    /// window's end state is charged what reaching the goal in `settle`
    /// seconds would cost: a finite, stiff pull instead of 12/T³ → ∞.
    pub settle: f64,
    /// `EffortToGo`: bandwidth ω (rad/s) of the hold term ½·W_u·m²ω⁴‖q − q_g‖²
    /// on the points after the deadline (m: the largest eigenvalue of M at
    /// the goal), i.e. a position error costs what the torque M ω² e of an
    /// ω-bandwidth correction would.
    pub hold_bandwidth: f64,
    /// `EffortToGo`: the whole task solved once, at the first replan, from
    /// the measured state to the goal at the deadline (the thesis's one-shot
    /// problem, with these options, against the obstacles as first estimated
    /// and predicted at constant velocity); each window's cost-to-go then
    /// charges the deviation from this guide at its end rather than the
    /// distance to the goal. Without it, a window whose straight way to the
    /// goal is blocked settles in front of the obstacle (a local minimum of
    /// every 0.6 s window); the guide goes around. `None`, or a guide that is
    /// not solved and clear: the cost-to-go aims at the goal.
    pub guide: Option<horizon_ocp::SolveOptions>,
    /// Solve the guide inside the replan that needs it (true: deterministic,
    /// for simulated time; that replan then takes the guide's time too), or
    /// hand it out ([`RecedingHorizon::take_guide_request`]) for the caller
    /// to solve off its replan loop (the planner service: a worker thread),
    /// the windows aiming at the goal meanwhile.
    pub guide_inline: bool,
    /// How far ahead (s) a guide solved elsewhere starts on the current plan
    /// (its expected solve time; default 0.1 s).
    pub guide_lead: f64,
    /// `SoftGoal` weight of the running goal term.
    pub w_goal_path: f64,
    /// `SoftGoal` weight of the terminal position term.
    pub w_goal_terminal: f64,
    /// `SoftGoal` weight of the terminal velocity term.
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
            objective: rhc.objective,
            deadline: ARRIVAL_SHARE * s.task.duration,
            settle: 0.3,
            hold_bandwidth: 2.0 * std::f64::consts::PI * 3.0,
            guide: Some(horizon_ocp::SolveOptions {
                // The guide blocks its replan: a budget, not the scenario's
                // iteration count alone, bounds the wait.
                max_time: Some(Duration::from_millis(1000)),
                ..horizon_ocp::SolveOptions::from_section(&s.solver)
            }),
            guide_inline: true,
            guide_lead: 0.1,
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
    /// Settings that do not fit the experiment (the message says which).
    #[error("planner configuration: {0}")]
    Config(String),
    /// The transcription could not be built.
    #[error(transparent)]
    Ocp(#[from] OcpError),
    /// The solver could not be set up on the transcription.
    #[error("solver setup: {0}")]
    Solver(#[from] horizon_nlp::SetupError),
}

/// A receding-horizon planner for one experiment.
///
/// * **Problem shape is fixed** for a run (method, nodes, horizon length,
///   obstacle count), so the transcription and the solver — with its symbolic
///   KKT analysis — are built once and re-used by every replan
///   ([`horizon_ocp::Transcription::update`]). If an obstacle comes into reach
///   of a link that had no clearance rows, the transcription is rebuilt (counted)
///   — by default with rows for every link, so at most once per run ([`AllLinks`]).
/// * **Prediction**: obstacles move at constant velocity over the horizon
///   ([`ObstacleEstimate::predict`]).
/// * **Warm start**: the previous solution, primal and dual, shifted in time by
///   the time elapsed since it was planned.
/// * **The window's objective** ([`PlannerSettings::objective`], the
///   experiment's `[rhc] objective`; the one-shot problem of `horizon solve`
///   stays the thesis's). The horizon (0.6 s) is shorter than the motion, so
///   each window needs a stand-in for what lies beyond it. The thesis's
///   choice, ½W_u‖τ‖² with soft goal terms (`soft-goal`), fails as soon as
///   an arm has gravity: holding it up costs ‖g(q)‖² per second, more than
///   the soft goal pays, so the arm stops short (0.37 rad on the default
///   sweep in a vertical plane) or lets it swing. The default, `effort-to-go`:
///   - **effort beyond gravity compensation**, ½W_u‖τ − g(q)‖² (exact in q,
///     [`horizon_ocp::Effort::BeyondGravity`]): holding still costs
///     nothing, so the window has no reason to sag or to fall;
///   - **a cost-to-go at the window's end**: the least ½W_u∫‖τ − g‖² that
///     brings the end state to the goal at rest by the deadline (97.5 % of
///     the task's duration), for the arm linearised at the goal (M̄ q̈ =
///     τ − g): ½(x − x*)ᵀP(x − x*) with P = W_u[[12/T³, 6/T²], [6/T², 4/T]]
///     ⊗ M̄², the double integrator's inverse Gramian, T the time left after
///     the window (at least [`PlannerSettings::settle`]). M̄ gets an inertia
///     floor (10 % of its largest eigenvalue on the diagonal): otherwise a
///     long arm's light outer links cost nothing to misplace and flail;
///   - **a guide** ([`PlannerSettings::guide`]): the whole task solved as a
///     one-shot problem from the arm to the goal at the deadline, against
///     the obstacle estimates predicted at constant velocity. The windows'
///     cost-to-go then charges the end state's deviation from the guide
///     (T = `settle`), so they go around an obstacle the way the guide does
///     instead of settling in front of it (a local minimum every 0.6 s
///     window shares). Asked for at the first replan; again when the
///     obstacle data moves 5 cm off what it was planned with, when one
///     arrives more than 0.3 rad from the arm, and after a stall (at rest,
///     away from the goal, past the deadline: the deadline then moves on,
///     [`PlanStats::reguides`]). A guide is a route, not a promise: the
///     windows keep every clearance constraint. It takes 20 ms to a second,
///     so the planner service solves it on a worker thread
///     ([`RecedingHorizon::take_guide_request`], [`GuideRequest::solve`],
///     [`RecedingHorizon::set_guide`]), starting it `guide_lead` (0.1 s)
///     ahead on the current plan, and the windows aim at the goal until it
///     arrives; on simulated time it is solved inline or delivered after a
///     simulated delay (`horizon_sim::SimOptions::guide_delay`);
///   - **a hold term after the deadline**: ½·W_u·m²ω⁴‖q − q_g‖² on the
///     running points past it (m: M̄'s largest eigenvalue, ω = 3 Hz), so the
///     goal is held, not just approached.
///
///   Its results on the closed-loop random suite are on `bench/RESULTS.md`.
/// * **Preemption**: [`RecedingHorizon::plan`] takes a cancellation flag that
///   the solver checks every iteration; the caller raises it when new obstacle
///   data differs from what the solve started with by more than
///   [`PlannerSettings::preempt_distance`] ([`is_stale`](crate::is_stale)).
/// * **Escape**: when an obstacle is already inside a link's ellipse at the
///   start state the problem is infeasible as posed; the planner then solves
///   in the solver's elastic mode and marks the plan as an escape plan
///   (least-violating motion) rather than giving up.
/// * **Elastic retry**: when the problem as posed fails from a clear start
///   (infeasible, out of iterations or out of time) — e.g. the arm is carried
///   into a passage by its speed, the torque limits leave no motion that
///   keeps the clearance margin against the newest prediction, and the solver
///   either proves it or spends the budget in restoration — the planner
///   solves the same problem once more in elastic mode, from the same start,
///   in the share of the budget kept for it ([`PlannerSettings::retry_share`]).
///   A retry that violates nothing is an ordinary solved plan; otherwise it
///   is published as a least-violating plan with status `SolvedElastic`
///   ([`Plan::retried`], [`Plan::violation`]), never as solved: statuses
///   stay honest.
/// * **Which least-violating plans run**: every `SolvedElastic` plan (escape
///   or retry) is checked along its dense trajectory against the predicted
///   obstacles' own radii, without the safety margin
///   ([`Plan::clear_of_obstacles`], the `CLEAR_OF_OBSTACLES` horizon flag).
///   The controller executes such a plan only if it is clear — it then cuts
///   into the margin, never into an obstacle; braking in the path of a
///   moving obstacle would be worse — and brakes otherwise.
///
/// * **Feedback gains** ([`TvLqr`](crate::TvLqr), module `gains`): time-varying LQR gains
///   along a plan (linearised exact dynamics, sub-step discretisation,
///   backward Riccati), computed after the solve for the controller's
///   `planned-gains` law; allocation-free after setup.
pub struct RecedingHorizon {
    settings: PlannerSettings,
    arm: Arm,
    goal: Joints,
    goal_qd: Joints,
    w_u: f64,
    /// M̃² and λ_max(M̃), M̃ = M(q_g) with an inertia floor (the cost-to-go's
    /// and the hold term's inertia, [`goal_inertia`]).
    goal_inertia: (JointMatrix, f64),
    tr: Transcription,
    solver: Solver,
    /// The whole-task guide ([`PlannerSettings::guide`]) and whether it
    /// was tried.
    guide: Option<Guide>,
    guide_tried: bool,
    /// A guide request not yet taken by the caller, and whether one is out.
    guide_queued: Option<GuideRequest>,
    guide_pending: bool,
    /// When the last guide was asked for, and the obstacle estimates it used.
    guide_from: Option<(f64, Vec<ObstacleEstimate>)>,
    /// A guide solved elsewhere, not yet compared with the arm.
    guide_unchecked: bool,
    /// The time the windows aim to arrive by: `settings.deadline`, moved on
    /// by a re-guide after a stall.
    deadline: f64,
    /// Since when the arm has been at rest away from the goal, past the
    /// deadline (a stall), and when the last guide was solved.
    stalled_since: Option<f64>,
    last_guide: f64,
    /// The last successful solution and the absolute time of its first node.
    previous: Option<(Solution, f64)>,
    /// The last successful plan's primal point and time, kept after a failed
    /// solve: its multipliers may be what failed, its trajectory is still a
    /// far better start than the straight line.
    last_good: Option<(Vec<f64>, f64)>,
    /// How many times the goal has been set ([`RecedingHorizon::set_goal`]).
    goal_epoch: u64,
    stats: PlanStats,
}

impl RecedingHorizon {
    /// Builds the planner (transcription and solver, symbolic analysis
    /// included) for an experiment, shaped around its start state.
    pub fn new(scenario: &Scenario, settings: PlannerSettings) -> Result<Self, PlannerError> {
        let goal = scenario.task.goal.q.ok_or_else(|| {
            PlannerError::Config(format!("{}: task.goal.q is needed to plan towards a goal", scenario.source.display()))
        })?;
        Self::towards(scenario, settings, goal, scenario.task.goal.qd.unwrap_or_else(Joints::zeros))
    }

    /// A planner for an experiment that may have no goal (goals come from
    /// outside, `plan/goal`): towards the file's goal if it has one, else
    /// holding the start pose at rest until [`RecedingHorizon::set_goal`].
    pub fn holding(scenario: &Scenario, settings: PlannerSettings) -> Result<Self, PlannerError> {
        match scenario.task.goal.q {
            Some(_) => Self::new(scenario, settings),
            None => Self::towards(scenario, settings, scenario.task.start.q, Joints::zeros()),
        }
    }

    fn towards(
        scenario: &Scenario,
        settings: PlannerSettings,
        goal: Joints,
        goal_qd: Joints,
    ) -> Result<Self, PlannerError> {
        let estimates: Vec<ObstacleEstimate> =
            scenario.obstacles.iter().map(|o| ObstacleEstimate::fixed(o.position(0.0), o.radius)).collect();
        let goal_inertia = goal_inertia(&scenario.arm, &goal);
        let window = Window {
            arm: &scenario.arm,
            s: &settings,
            goal,
            goal_qd,
            w_u: scenario.task.w_u,
            inertia: &goal_inertia,
            guide: None,
            deadline: settings.deadline,
        };
        let ocp = window.ocp(&scenario.task.start, 0.0, &estimates);
        let tr = Self::build(&ocp, &settings, false)?;
        let solver = Solver::new(&tr, Self::solver_settings(&settings))?;
        Ok(RecedingHorizon {
            arm: scenario.arm.clone(),
            goal,
            goal_qd,
            goal_inertia,
            w_u: scenario.task.w_u,
            tr,
            solver,
            guide: None,
            guide_tried: false,
            guide_queued: None,
            guide_pending: false,
            guide_from: None,
            guide_unchecked: false,
            deadline: settings.deadline,
            stalled_since: None,
            last_guide: f64::NEG_INFINITY,
            previous: None,
            last_good: None,
            goal_epoch: 0,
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

    /// The straight-line guess. `SoftGoal` runs it to the goal within the
    /// window; `EffortToGo` only as far as an even pace to the deadline
    /// would get in the window: a whole motion squeezed into 0.6 s is far
    /// from the slow minimum-effort window and cost a 6-link arm its
    /// iteration limit.
    fn cold_guess(&self, ocp: &Ocp, t_now: f64) -> Vec<f64> {
        if self.settings.objective == WindowObjective::SoftGoal {
            return guess::straight_line(&self.tr, ocp);
        }
        let left = self.deadline - t_now;
        let share = if left > self.settings.prediction { self.settings.prediction / left } else { 1.0 };
        let mut paced = ocp.clone();
        if let Some(p) = paced.penalty.as_mut() {
            p.q = ocp.start.q + (self.goal - ocp.start.q) * share;
        }
        guess::straight_line(&self.tr, &paced)
    }

    fn window(&self) -> Window<'_> {
        Window {
            arm: &self.arm,
            s: &self.settings,
            goal: self.goal,
            goal_qd: self.goal_qd,
            w_u: self.w_u,
            inertia: &self.goal_inertia,
            guide: self.guide.as_ref(),
            deadline: self.deadline,
        }
    }

    /// Whether the arm is stalled: at rest away from the goal, past the
    /// deadline, for [`STALL_TIME`]; then a new guide from where it is
    /// (at most one per [`STALL_TIME`]·2.5) moves the deadline on.
    fn stalled(&mut self, t_now: f64, state: &ArmState) -> bool {
        let n = self.arm.n();
        let err = (0..n).map(|i| (state.q[i] - self.goal[i]).abs()).fold(0.0, f64::max);
        let at_rest = (0..n).all(|i| state.qd[i].abs() < STALL_SPEED);
        if t_now <= self.deadline || err <= STALL_ERROR || !at_rest {
            self.stalled_since = None;
            return false;
        }
        let since = *self.stalled_since.get_or_insert(t_now);
        t_now - since >= STALL_TIME && t_now - self.last_guide >= 2.5 * STALL_TIME
    }

    /// A guide that arrived from elsewhere must start near where the arm is:
    /// one that took longer than its lead leaves the arm behind it, and
    /// pulling the arm onto it costs more than it saves. It is dropped (and
    /// counted) and the next replan asks for a new one.
    fn check_new_guide(&mut self, t_now: f64, state: &ArmState) {
        if !std::mem::take(&mut self.guide_unchecked) {
            return;
        }
        let Some(g) = &self.guide else { return };
        let (q, _) = g.state_at(t_now);
        let off = (0..self.arm.n()).map(|i| (q[i] - state.q[i]).abs()).fold(0.0, f64::max);
        if off > GUIDE_ACCEPT {
            self.guide = None;
            self.stats.guide_dropped += 1;
            // Stale now: the next replan asks again (after `REGUIDE_GAP`).
            self.guide_from = self.guide_from.take().map(|(t, _)| (t, Vec::new()));
        }
    }

    /// Whether the obstacle data has moved on from what the last guide was
    /// planned with (by more than [`REGUIDE_DISTANCE`] now or
    /// [`REGUIDE_HORIZON`] ahead, [`is_stale`]): the guide may lead into an
    /// obstacle it did not foresee. Only while the deadline is a window or more away.
    fn guide_stale(&self, t_now: f64, obstacles: &[ObstacleEstimate]) -> bool {
        let Some((t0, planned)) = &self.guide_from else { return false };
        let left = self.deadline - t_now;
        left > self.settings.prediction
            && t_now - self.last_guide >= REGUIDE_GAP
            && crate::prediction::is_stale(planned, obstacles, t_now - t0, left.min(REGUIDE_HORIZON), REGUIDE_DISTANCE)
    }

    /// The guide due now ([`PlannerSettings::guide`]) from `state` at
    /// `t_now`, as a solve to run (here, or on another thread).
    /// `t_start`, `state`: where the guide starts (`t_now` and the measured
    /// state, or a little ahead on the current plan when it is solved
    /// elsewhere, [`PlannerSettings::guide_lead`]).
    fn guide_request(
        &mut self,
        t_now: f64,
        t_start: f64,
        state: &ArmState,
        obstacles: &[ObstacleEstimate],
    ) -> Option<GuideRequest> {
        let first = !self.guide_tried;
        self.guide_tried = true;
        let options = self.settings.guide.clone()?;
        if self.settings.objective != WindowObjective::EffortToGo {
            return None;
        }
        if !first {
            self.stats.reguides += 1;
        }
        if t_now >= self.deadline {
            // A re-guide after a stall: the remaining motion gets a share of
            // the task's time, at least `REGUIDE_MIN`.
            self.deadline = t_now + (REGUIDE_SHARE * self.settings.deadline).max(REGUIDE_MIN);
        }
        self.last_guide = t_now;
        self.stalled_since = None;
        self.guide_from = Some((t_now, obstacles.to_vec()));
        let duration = self.deadline - t_start;
        if duration < self.settings.prediction {
            return None;
        }
        let s = &self.settings;
        let start = within_limits(&self.arm, state);
        // The windows' safety margin, unless the arm is already inside it
        // (after an escape): the guide's start must be clear.
        let inflated: Vec<_> =
            obstacles.iter().map(|o| ObstacleEstimate { radius: o.radius + s.clearance_margin, ..*o }).collect();
        let now: Vec<_> = inflated.iter().map(|o| horizon_arm::Obstacle { at: o.at, radius: o.radius }).collect();
        let margin = if self.arm.clearance(&start.q, &now).value >= 0.0 { s.clearance_margin } else { 0.0 };
        let ocp = Ocp::from_parts(
            self.arm.clone(),
            start,
            Goal { q: Some(self.goal), qd: Some(self.goal_qd) },
            None,
            self.w_u,
            0.0,
            None,
            obstacles
                .iter()
                .map(|o| ObstacleEstimate { radius: o.radius + margin, ..*o }.predict(t_now, self.deadline - t_now))
                .collect(),
            t_start,
            duration,
        );
        Some(GuideRequest { goal_epoch: self.goal_epoch, ocp, options, t0: t_start, duration })
    }

    /// A guide solve handed out to the caller
    /// ([`PlannerSettings::guide_inline`] false): solve it
    /// ([`GuideRequest::solve`], on any thread) and give the result back
    /// with [`RecedingHorizon::set_guide`]. Until then the windows aim at the
    /// goal.
    pub fn take_guide_request(&mut self) -> Option<GuideRequest> {
        self.guide_queued.take()
    }

    /// A new goal (q, q̇), to arrive at by absolute time `arrive_by`
    /// (`None`: as the experiment's task paces it, its duration's arrival
    /// share from `t_now`). The transcription and the solver are kept (the
    /// goal is data, not structure); the whole-task guide led to the old goal
    /// and is dropped (a guide solving elsewhere is dropped when it comes
    /// back) and the next replan asks for one to the new goal. The warm
    /// start stays sound: the last plan's trajectory is still where the arm
    /// is going next, so the next solve starts from it (primal), but its
    /// multipliers belong to the old cost and are not carried over.
    pub fn set_goal(&mut self, goal: Joints, goal_qd: Joints, t_now: f64, arrive_by: Option<f64>) {
        self.goal_epoch += 1;
        self.goal = goal;
        self.goal_qd = goal_qd;
        self.goal_inertia = goal_inertia(&self.arm, &goal);
        let pace = self.settings.deadline.max(self.settings.settle);
        self.deadline = arrive_by.filter(|t| t.is_finite() && *t > t_now).unwrap_or(t_now + pace);
        self.guide = None;
        self.guide_tried = false;
        if self.guide_queued.take().is_some() {
            // Asked for but never handed out: nothing is solving it.
            self.guide_pending = false;
        }
        self.guide_from = None;
        self.guide_unchecked = false;
        self.stalled_since = None;
        if let Some((sol, t)) = self.previous.take() {
            if self.last_good.is_none() {
                self.last_good = Some((sol.x, t));
            }
        }
    }

    /// The goal the planner aims at (q, q̇) and the time it paces to arrive by.
    pub fn goal(&self) -> (Joints, Joints, f64) {
        (self.goal, self.goal_qd, self.deadline)
    }

    /// Installs a solved guide (or its failure). A guide solved elsewhere is
    /// checked against the arm at the next replan (dropped when the arm is more than 0.3 rad from it, `GUIDE_ACCEPT`).
    pub fn set_guide(&mut self, g: GuideSolution) {
        self.guide_pending = false;
        if g.0 != self.goal_epoch {
            // It leads to a goal that is no longer the task.
            return;
        }
        self.stats.guides += 1;
        match g.1 {
            Some(g) => {
                self.guide = Some(g);
                self.guide_unchecked = !self.settings.guide_inline;
            }
            None => {
                self.guide = None;
                self.stats.guide_failed += 1;
            }
        }
    }

    /// Counters so far.
    pub fn stats(&self) -> PlanStats {
        self.stats
    }

    /// The settings the planner was built with.
    pub fn settings(&self) -> &PlannerSettings {
        &self.settings
    }

    /// NLP size (variables, constraints).
    pub fn size(&self) -> (usize, usize) {
        (self.solver.num_vars(), self.solver.num_cons())
    }

    /// Plans from `state` measured at absolute time `t_now` with the given
    /// obstacle estimates. `cancel` preempts the solve (checked every iteration).
    pub fn plan(
        &mut self,
        t_now: f64,
        state: &ArmState,
        obstacles: &[ObstacleEstimate],
        cancel: &AtomicBool,
    ) -> PlanOutcome {
        self.stats.replans += 1;
        let started = Instant::now();
        self.check_new_guide(t_now, state);
        let want_guide = !self.guide_pending
            && (!self.guide_tried || self.stalled(t_now, state) || self.guide_stale(t_now, obstacles));
        if want_guide && self.settings.guide_inline {
            if let Some(req) = self.guide_request(t_now, t_now, state, obstacles) {
                self.set_guide(req.solve());
            }
        }
        let ocp = self.window().ocp(state, t_now, obstacles);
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
                (dt >= 0.0 && dt < self.settings.prediction && x.len() == self.tr.num_vars())
                    .then(|| self.tr.shifted(x, dt))
            }),
        };
        let retry = !invaded && self.settings.retry_share > 0.0;
        self.solver.settings_mut().max_time = Some(if retry {
            self.settings.budget.mul_f64(1.0 - self.settings.retry_share.min(0.9))
        } else {
            self.settings.budget
        });
        let x0_cold = match (&warm, &primal) {
            (None, None) => Some(self.cold_guess(&ocp, t_now)),
            _ => None,
        };
        let info = match (&warm, &primal, &x0_cold) {
            (Some(w), _, _) => self.solver.solve(&mut self.tr, &Start::Warm(w), cancel),
            (None, Some(x0), _) => {
                self.stats.primal_warm_starts += 1;
                self.solver.solve(&mut self.tr, &Start::Cold(x0), cancel)
            }
            (None, None, Some(x0)) => {
                self.stats.cold_starts += 1;
                self.solver.solve(&mut self.tr, &Start::Cold(x0), cancel)
            }
            (None, None, None) => unreachable!("every solve has a start"),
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
        if want_guide && !self.settings.guide_inline {
            // The guide will arrive about `guide_lead` from now: it starts
            // where this plan will have taken the arm by then.
            let lead = self.settings.guide_lead.clamp(0.0, self.settings.prediction);
            let (k, sk) = self.tr.locate(lead);
            let (q, qd, _) = self.tr.interpolate(&x, k, sk);
            if let Some(req) = self.guide_request(t_now, t_now + lead, &ArmState::new(q, qd), obstacles) {
                self.guide_queued = Some(req);
                self.guide_pending = true;
            }
        }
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

/// Added to M(q_g)'s diagonal, as a share of its largest eigenvalue, before
/// it weighs the cost-to-go. The light distal links of a long arm have
/// almost no inertia of their own, so M(q_g)² charged nearly nothing for
/// their errors: with the window's effort at a minimum they were left to
/// flail, driven by the inner links' motion (a 6-link arm swept its last
/// joints to their limits and back). 0.05–0.3 all cured it; 0.1 costs the
/// least effort on the shipped experiments.
const INERTIA_FLOOR: f64 = 0.1;

/// `state` clamped into the arm's joint and velocity limits: a measured
/// state may sit a hair outside one, and an OCP's start is a fixed variable
/// that must lie within its bounds.
fn within_limits(arm: &Arm, state: &ArmState) -> ArmState {
    let mut start = *state;
    for i in 0..arm.n() {
        let l = arm.link(i);
        start.q[i] = l.q.clamp(start.q[i]);
        start.qd[i] = l.qd.clamp(start.qd[i]);
    }
    start
}

/// (M̃², λ_max(M̃)) with M̃ = M(q_g) + [`INERTIA_FLOOR`]·λ_max(M(q_g))·I.
fn goal_inertia(arm: &Arm, goal: &Joints) -> (JointMatrix, f64) {
    let n = arm.n();
    let m = arm.mass_matrix(goal);
    // M is symmetric positive definite: its largest eigenvalue by power
    // iteration on the n × n block (M's padding past n is zero).
    let mut v = Joints::zeros();
    v.as_mut_slice()[..n].iter_mut().for_each(|x| *x = 1.0);
    let mut lambda = 0.0;
    for _ in 0..200 {
        let w = m * v;
        let norm = w.norm();
        if norm.is_nan() || norm <= 0.0 {
            break;
        }
        lambda = v.dot(&w) / v.dot(&v);
        v = w / norm;
    }
    let mut mt = m;
    for i in 0..n {
        mt[(i, i)] += INERTIA_FLOOR * lambda;
    }
    (mt * mt, lambda * (1.0 + INERTIA_FLOOR))
}

/// One window's problem: what [`RecedingHorizon::plan`] solves from a
/// measured state at a time.
struct Window<'a> {
    arm: &'a Arm,
    s: &'a PlannerSettings,
    goal: Joints,
    goal_qd: Joints,
    w_u: f64,
    inertia: &'a (JointMatrix, f64),
    guide: Option<&'a Guide>,
    deadline: f64,
}

/// A stall ([`RecedingHorizon::stalled`]): at rest (every |q̇| below this,
/// rad/s) for this long (s) past the deadline, further than this (rad) from
/// the goal in some joint. The arm then holds still, so the replan that
/// solves the new guide blocks nothing that moves.
const STALL_SPEED: f64 = 0.05;
const STALL_TIME: f64 = 0.15;
const STALL_ERROR: f64 = 0.05;
/// Obstacle data that moves a predicted obstacle by more than this (m) from
/// what the guide was planned with makes the guide stale; guides are at
/// least `REGUIDE_GAP` (s) apart.
const REGUIDE_DISTANCE: f64 = 0.05;
/// How far ahead (s) the guide's obstacle prediction is compared with the
/// fresh one: over the whole remaining task a 1 cm wobble in a track's
/// position becomes a velocity error that moves the far end by centimetres
/// (the replayed crossing of csv-replay.toml re-guided 3 times and cost 4×
/// the effort of the scripted one).
const REGUIDE_HORIZON: f64 = 1.0;
/// The least normalised clearance a guide may have along its dense
/// trajectory, against the margin-inflated obstacles: a guide is a route,
/// the windows keep the clearance; a solved guide that grazes the margin
/// between its nodes (−0.002 on a random 2-link case) is still the way
/// around.
const GUIDE_MIN_CLEARANCE: f64 = -0.1;
/// A guide solved elsewhere is dropped when the arm is further than this
/// (rad, in some joint) from it at the replan after its arrival.
const GUIDE_ACCEPT: f64 = 0.3;
const REGUIDE_GAP: f64 = 0.2;
/// A re-guide's time to the goal after a stall, as a share of the task's
/// (at least `REGUIDE_MIN`).
const REGUIDE_SHARE: f64 = 0.3;
const REGUIDE_MIN: f64 = 0.8;

/// A guide to solve ([`RecedingHorizon::take_guide_request`]).
pub struct GuideRequest {
    /// The goal it leads to ([`RecedingHorizon::set_goal`] counts them):
    /// a guide to an older goal is dropped when it arrives.
    goal_epoch: u64,
    ocp: Ocp,
    options: horizon_ocp::SolveOptions,
    t0: f64,
    duration: f64,
}

impl GuideRequest {
    /// The whole-task solve: a guide when it is solved and clear along its
    /// dense trajectory.
    pub fn solve(self) -> GuideSolution {
        GuideSolution(
            self.goal_epoch,
            match horizon_ocp::plan_ocp(&self.ocp, &self.options) {
                Ok(p)
                    if p.is_success()
                        && horizon_ocp::report::continuous_clearance(
                            &p.transcription,
                            &self.ocp,
                            &p.x,
                            CLEAR_CHECKS_PER_INTERVAL,
                        ) >= GUIDE_MIN_CLEARANCE =>
                {
                    Some(Guide { tr: p.transcription, x: p.x, t0: self.t0, duration: self.duration })
                }
                _ => None,
            },
        )
    }
}

/// The outcome of [`GuideRequest::solve`], for [`RecedingHorizon::set_guide`].
pub struct GuideSolution(u64, Option<Guide>);

/// The whole-task plan of [`PlannerSettings::guide`].
struct Guide {
    tr: Transcription,
    x: Vec<f64>,
    /// Absolute time of its start and its duration.
    t0: f64,
    duration: f64,
}

impl Guide {
    /// (q, q̇) at absolute time t (the goal at rest after its end).
    fn state_at(&self, t: f64) -> (Joints, Joints) {
        let (k, s) = self.tr.locate((t - self.t0).clamp(0.0, self.duration));
        let (q, qd, _) = self.tr.interpolate(&self.x, k, s);
        (q, qd)
    }
}

impl Window<'_> {
    fn ocp(&self, state: &ArmState, t_now: f64, obstacles: &[ObstacleEstimate]) -> Ocp {
        let (arm, s) = (self.arm, self.s);
        let start = within_limits(arm, state);
        let mut ocp = Ocp::from_parts(
            arm.clone(),
            start,
            Goal::default(),
            Some(self.penalty(t_now)),
            self.w_u,
            0.0,
            None,
            obstacles
                .iter()
                .map(|o| ObstacleEstimate { radius: o.radius + s.clearance_margin, ..*o }.predict(t_now, s.prediction))
                .collect(),
            t_now,
            s.prediction,
        );
        if s.objective == WindowObjective::EffortToGo {
            ocp.effort = Effort::BeyondGravity;
        }
        ocp
    }

    /// The goal terms of the window starting at `t_now`.
    ///
    /// `EffortToGo`: with u = τ − g(q) and the arm linearised at the goal
    /// (M̄ q̈ = u, M̄ = M(q_g), Coriolis neglected), the least ½W_u∫‖u‖² that
    /// takes the end state x = (q, q̇) to (q_g, q̇_g) in time T is
    ///
    ///   ½ (x − x*)ᵀ P (x − x*),  P = W_u [[12/T³, 6/T²], [6/T², 4/T]] ⊗ M̄²,
    ///   x* = (q_g − q̇_g T, q̇_g),
    ///
    /// (the double integrator's inverse controllability Gramian in M̄q
    /// coordinates), with M̄ floored ([`INERTIA_FLOOR`]). T is the time from
    /// the window's end to the deadline, at least `settle`. Points after the
    /// deadline also pay the hold term.
    fn penalty(&self, t_now: f64) -> GoalPenalty {
        let s = self.s;
        match s.objective {
            WindowObjective::SoftGoal => {
                GoalPenalty::soft(self.goal, self.goal_qd, s.w_goal_path, s.w_goal_terminal, s.w_goal_terminal_qd)
            }
            WindowObjective::EffortToGo => {
                let n = self.arm.n();
                let (m2, m_max) = self.inertia;
                let t_end = t_now + s.prediction;
                let t = match self.guide {
                    None => (self.deadline - t_end).max(s.settle),
                    Some(_) => s.settle,
                };
                let (a, b, c) = (12.0 / t.powi(3), 6.0 / t.powi(2), 4.0 / t);
                let mut p = [[0.0; 2 * MAX_LINKS]; 2 * MAX_LINKS];
                for i in 0..n {
                    for j in 0..n {
                        let w = self.w_u * m2[(i, j)];
                        p[i][j] = a * w;
                        p[i][n + j] = b * w;
                        p[n + i][j] = b * w;
                        p[n + i][n + j] = c * w;
                    }
                }
                let w_hold = self.w_u * (m_max * m_max) * s.hold_bandwidth.powi(4);
                GoalPenalty {
                    q: self.goal,
                    qd: self.goal_qd,
                    w_path: w_hold,
                    w_terminal: 0.0,
                    w_terminal_qd: 0.0,
                    path_from: self.deadline - t_now,
                    cost_to_go: Some(match self.guide {
                        None => TerminalQuadratic { q: self.goal - self.goal_qd * t, qd: self.goal_qd, p },
                        Some(g) if t_end < g.t0 + g.duration => {
                            let (q, qd) = g.state_at(t_end);
                            TerminalQuadratic { q, qd, p }
                        }
                        Some(_) => TerminalQuadratic { q: self.goal, qd: self.goal_qd, p },
                    }),
                }
            }
        }
    }
}
