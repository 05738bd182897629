//! A suite of random experiments: one-shot reference, closed-loop run,
//! verdict per case, and the summary table.

use std::fmt;

use serde_json::{json, Value};

use crate::random::{self, Design, ObstacleKind};
use crate::{closed_loop, oneshot, OneShot, SimOptions, SimOutcome};

/// The random suite's seeds are 0..SUITE_CASES: the fewest whole blocks of
/// 20 (the design cycle of [`random::design`]) that keep at least
/// [`SUITE_MIN_KEPT`] cases (one-shot solved and clear). Shared by the test
/// (`tests/random_suite.rs`) and the bench (`closed_loop_suite`).
pub const SUITE_CASES: u64 = 140;
// Whole design cycles, so every design has the same number of seeds.
// `%`, not `is_multiple_of`: the workspace's rust-version (1.85) predates it.
#[allow(clippy::manual_is_multiple_of)]
const _: () = assert!(SUITE_CASES % random::DESIGN_CYCLE == 0, "the suite covers whole design cycles");
/// Kept cases the suite must have for its rate to mean anything (issue 12:
/// "≥ 98 % of ≥ 100").
pub const SUITE_MIN_KEPT: usize = 100;

/// One random experiment and what became of it.
#[derive(Clone, Debug)]
pub struct Case {
    /// The seed the experiment was drawn from ([`random::experiment`]).
    pub seed: u64,
    /// The seed's discrete choices ([`random::design`]).
    pub design: Design,
    /// The task's duration T (s).
    pub task_duration: f64,
    /// ‖g(q_goal)‖² (N² m²): the effort rate of holding the goal.
    pub hold_power: f64,
    /// `None`: the problem could not be posed one-shot.
    pub oneshot: Option<OneShot>,
    /// The closed-loop run; `None` when the case is skipped (its one-shot is
    /// not solved and clear, so the task may be impossible as generated),
    /// `Err` when the loop could not be set up.
    pub outcome: Option<Result<SimOutcome, String>>,
}

impl Case {
    /// Generates, solves one-shot and (when that is solved and clear) runs
    /// the closed loop.
    pub fn run(seed: u64) -> Case {
        let s = random::experiment(seed);
        let goal = s.task.goal.q.unwrap_or(s.task.start.q);
        let oneshot = oneshot(&s);
        let kept = oneshot.as_ref().is_some_and(|o| o.solved_clear);
        let opts = SimOptions { record: false, ..SimOptions::default() };
        let outcome = kept.then(|| closed_loop(&s, &opts).map_err(|e| e.to_string()));
        Case {
            seed,
            design: random::design(seed),
            task_duration: s.task.duration,
            hold_power: s.arm.gravity_torque(&goal).norm_squared(),
            oneshot,
            outcome,
        }
    }

    /// Kept: its one-shot is solved and clear, so the closed loop is judged.
    pub fn kept(&self) -> bool {
        self.outcome.is_some()
    }

    fn sim(&self) -> Option<&SimOutcome> {
        self.outcome.as_ref().and_then(|o| o.as_ref().ok())
    }

    /// What failed (empty: passed, or skipped).
    pub fn failures(&self) -> Vec<String> {
        let mut out = Vec::new();
        match &self.outcome {
            None => {}
            Some(Err(e)) => out.push(format!("closed loop not set up: {e}")),
            Some(Ok(o)) => {
                if !o.held {
                    if o.left_goal > 0 {
                        out.push(format!(
                            "goal reached but left ({} times; final error {:.3} rad)",
                            o.left_goal, o.final_error
                        ));
                    } else {
                        out.push(format!("goal not reached (final error {:.3} rad)", o.final_error));
                    }
                }
                if o.collisions > 0 {
                    out.push(format!("{} collision steps (min clearance {:.3})", o.collisions, o.min_clearance));
                }
            }
        }
        out
    }

    /// Time to goal ÷ task duration.
    pub fn time_ratio(&self) -> Option<f64> {
        self.sim().and_then(|o| o.time_to_goal).map(|t| t / self.task_duration)
    }

    /// Executed effort ÷ one-shot effort over the same interval. The one-shot
    /// ends at T (task duration), the run at its own duration D: the shorter
    /// one is extended by holding the goal at rest, which costs ‖g(q_goal)‖²
    /// per second (zero for a horizontal arm), so both cover max(T, D).
    pub fn effort_ratio(&self) -> Option<f64> {
        let (o, one) = (self.sim()?, self.oneshot.as_ref()?);
        let (t, d) = (self.task_duration, o.duration);
        let executed = o.effort + self.hold_power * (t - d).max(0.0);
        let reference = one.effort + self.hold_power * (d - t).max(0.0);
        Some(executed / reference)
    }

    /// The case as one JSON object (per-case lines of the bench).
    pub fn to_json(&self) -> Value {
        let d = &self.design;
        let sim = self.sim().map(|o| {
            json!({
                "time_to_goal": o.time_to_goal, "held": o.held, "left_goal": o.left_goal,
                "final_error": o.final_error, "min_clearance": o.min_clearance, "collisions": o.collisions,
                "effort": o.effort, "mean_window_objective": o.mean_objective,
                "replans": o.planner.replans, "planned": o.planner.planned, "failed": o.planner.failed,
                "relaxed": o.planner.relaxed, "rejected": o.controller.rejected_total(),
            })
        });
        json!({
            "seed": self.seed, "links": d.links, "gravity": d.gravity, "obstacle": d.obstacle.name(),
            "task_duration": self.task_duration, "kept": self.kept(),
            "oneshot": self.oneshot.as_ref().map(|o| json!({
                "status": format!("{:?}", o.status), "solved_clear": o.solved_clear,
                "continuous_clearance": o.continuous_clearance, "effort": o.effort,
            })),
            "closed_loop": sim,
            "time_ratio": self.time_ratio(), "effort_ratio": self.effort_ratio(),
            "failures": self.failures(),
        })
    }

    fn describe(&self) -> String {
        let d = &self.design;
        format!("{} links, {}, {}", d.links, if d.gravity { "vertical" } else { "horizontal" }, d.obstacle.name())
    }
}

impl fmt::Display for Case {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "seed {:>4}: {}, T = {:.1} s: ", self.seed, self.describe(), self.task_duration)?;
        let Some(one) = &self.oneshot else { return write!(f, "skipped (one-shot not posed)") };
        if !self.kept() {
            return write!(
                f,
                "skipped (one-shot {:?}, continuous clearance {:.3})",
                one.status, one.continuous_clearance
            );
        }
        let Some(o) = self.sim() else { return write!(f, "{}", self.failures().join("; ")) };
        let verdict = self.failures();
        write!(
            f,
            "{}; goal at {}, effort {:.1} (one-shot {:.1}, ratio {:.2}), min clearance {:.3}, plans {}/{} (failed {}, relaxed {}), rejected {}",
            if verdict.is_empty() { "ok".to_string() } else { format!("FAIL: {}", verdict.join("; ")) },
            o.time_to_goal.map_or("-".into(), |t| format!("{t:.2} s")),
            o.effort,
            one.effort,
            self.effort_ratio().unwrap_or(f64::NAN),
            o.min_clearance,
            o.planner.planned,
            o.planner.replans,
            o.planner.failed,
            o.planner.relaxed,
            o.controller.rejected_total(),
        )
    }
}

/// Runs the cases of `seeds` on `threads` threads (seeds dealt round-robin);
/// the result is in the order of `seeds` and independent of `threads`.
pub fn run_suite(seeds: &[u64], threads: usize) -> Vec<Case> {
    let threads = threads.clamp(1, seeds.len().max(1));
    let mut slots: Vec<Option<Case>> = vec![None; seeds.len()];
    std::thread::scope(|scope| {
        let workers: Vec<_> = (0..threads)
            .map(|w| {
                scope.spawn(move || {
                    seeds
                        .iter()
                        .enumerate()
                        .skip(w)
                        .step_by(threads)
                        .map(|(i, &s)| (i, Case::run(s)))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        for w in workers {
            match w.join() {
                Ok(done) => done.into_iter().for_each(|(i, c)| slots[i] = Some(c)),
                Err(p) => std::panic::resume_unwind(p),
            }
        }
    });
    slots.into_iter().flatten().collect()
}

/// One row of the summary: a group of cases.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// Which cases: "all", "gravity on", "static obstacle", "3 links", ….
    pub group: String,
    /// Cases in the group.
    pub total: usize,
    /// Cases whose one-shot was solved and clear, so the closed loop ran.
    pub kept: usize,
    /// Kept cases that reached and held the goal.
    pub held: usize,
    /// Kept cases with at least one collision step.
    pub collided: usize,
}

/// Median and worst (largest) of a ratio over the kept cases that have it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spread {
    /// Cases with a finite ratio.
    pub count: usize,
    /// Their median.
    pub median: f64,
    /// Their largest value.
    pub worst: f64,
}

/// What a suite did, by group: the rate the tests judge, the collisions, and
/// how the runs compare with their one-shot references.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// "all", gravity off/on, static/crossing, per link count.
    pub rows: Vec<Row>,
    /// Collision steps over all kept cases.
    pub collision_steps: u64,
    /// Time to goal ÷ task duration (cases that reached the goal).
    pub time_ratio: Option<Spread>,
    /// Executed effort ÷ one-shot effort over the same interval.
    pub effort_ratio: Option<Spread>,
}

/// The summary of a suite (see [`Summary`]).
pub fn summary(cases: &[Case]) -> Summary {
    let row = |group: String, pick: &dyn Fn(&Case) -> bool| {
        let sel: Vec<&Case> = cases.iter().filter(|c| pick(c)).collect();
        let kept: Vec<&&Case> = sel.iter().filter(|c| c.kept()).collect();
        Row {
            group,
            total: sel.len(),
            kept: kept.len(),
            held: kept.iter().filter(|c| c.sim().is_some_and(|o| o.held)).count(),
            collided: kept.iter().filter(|c| c.sim().is_none_or(|o| o.collisions > 0)).count(),
        }
    };
    let mut rows = vec![
        row("all".into(), &|_| true),
        row("gravity off".into(), &|c| !c.design.gravity),
        row("gravity on".into(), &|c| c.design.gravity),
        row("static obstacle".into(), &|c| c.design.obstacle == ObstacleKind::Static),
        row("crossing obstacle".into(), &|c| c.design.obstacle == ObstacleKind::Crossing),
    ];
    for n in 2..=6 {
        rows.push(row(format!("{n} links"), &|c| c.design.links == n));
    }
    Summary {
        rows,
        collision_steps: cases.iter().filter_map(|c| c.sim()).map(|o| o.collisions).sum(),
        time_ratio: spread(cases.iter().filter_map(Case::time_ratio).collect()),
        effort_ratio: spread(cases.iter().filter_map(Case::effort_ratio).collect()),
    }
}

fn spread(mut v: Vec<f64>) -> Option<Spread> {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    let median = if v.len() % 2 == 1 { v[m] } else { 0.5 * (v[m - 1] + v[m]) };
    Some(Spread { count: v.len(), median, worst: v[v.len() - 1] })
}

impl Summary {
    /// The summary as one JSON object (the bench's `--json` output).
    pub fn to_json(&self) -> Value {
        let spread = |s: &Option<Spread>| s.map(|s| json!({ "count": s.count, "median": s.median, "worst": s.worst }));
        json!({
            "rows": self.rows.iter().map(|r| json!({
                "group": r.group, "total": r.total, "kept": r.kept, "held": r.held, "collided": r.collided,
            })).collect::<Vec<_>>(),
            "collision_steps": self.collision_steps,
            "time_to_goal_over_duration": spread(&self.time_ratio),
            "effort_over_oneshot": spread(&self.effort_ratio),
        })
    }
}

impl fmt::Display for Summary {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        writeln!(f, "{:<18} {:>6} {:>6} {:>14} {:>9}", "group", "cases", "kept", "reached+held", "collided")?;
        for r in &self.rows {
            let rate = if r.kept > 0 { 100.0 * r.held as f64 / r.kept as f64 } else { f64::NAN };
            writeln!(
                f,
                "{:<18} {:>6} {:>6} {:>6} ({:>4.0} %) {:>9}",
                r.group, r.total, r.kept, r.held, rate, r.collided
            )?;
        }
        writeln!(f, "collision steps (1 ms) over all kept cases: {}", self.collision_steps)?;
        let line = |f: &mut fmt::Formatter, what: &str, s: &Option<Spread>| match s {
            Some(s) => writeln!(f, "{what}: median {:.2}, worst {:.2} (of {} cases)", s.median, s.worst, s.count),
            None => writeln!(f, "{what}: no case"),
        };
        line(f, "time to goal / task duration", &self.time_ratio)?;
        line(f, "executed effort / one-shot effort", &self.effort_ratio)
    }
}
