//! The planner's goal checks against the shipped experiments: `horizon run`
//! sends every file's goal over `plan/goal` as goal 1, so each must pass
//! the checks the planner service applies (the arm's limits, the obstacles
//! where they come to rest enlarged by the planner's safety margin); and a
//! planner for a file without a goal holds the start pose.

use std::path::PathBuf;

use horizon_arm::Obstacle;
use horizon_messages::{goal_flags, Goal, Header};
use horizon_receding::goals::{check_goal, GoalCheck};
use horizon_receding::{PlannerSettings, RecedingHorizon};

fn data(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../data").join(path)
}

#[test]
fn every_shipped_experiments_goal_passes_the_planners_checks() {
    let mut checked = 0;
    for entry in std::fs::read_dir(data("experiments")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let s = horizon_scenario::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let Some(q) = s.task.goal.q else { continue };
        let margin = PlannerSettings::from_scenario(&s).unwrap().clearance_margin;
        let check = GoalCheck {
            arm: s.arm.clone(),
            resting: s
                .obstacles
                .iter()
                .map(|o| {
                    let r = o.at_time(f64::INFINITY);
                    Obstacle { at: r.at, radius: r.radius + margin }
                })
                .collect(),
        };
        let n = s.arm.n();
        let mut g = Goal { header: Header::source(1), goal_id: 1, n: n as u32, ..Default::default() };
        g.q[..n].copy_from_slice(&q.as_slice()[..n]);
        if let Some(qd) = s.task.goal.qd {
            g.flags = goal_flags::HAS_QD;
            g.qd[..n].copy_from_slice(&qd.as_slice()[..n]);
        }
        if let Err(r) = check_goal(&check, &g, Some(&s.task.start.q.as_slice()[..n]), g.header.publish_ns) {
            panic!("{}: the file's goal is refused: {r:?}", path.display());
        }
        checked += 1;
    }
    assert!(checked >= 5, "experiments with a goal checked: {checked}");
}

#[test]
fn without_a_goal_in_the_file_the_planner_holds_the_start_pose() {
    let mut s = horizon_scenario::load(data("experiments/default.toml")).unwrap();
    s.task.goal.q = None;
    let settings = PlannerSettings::from_scenario(&s).unwrap();
    assert!(RecedingHorizon::new(&s, settings.clone()).is_err(), "new still needs the file's goal");
    let p = RecedingHorizon::holding(&s, settings).unwrap();
    let (q, qd, _) = p.goal();
    assert_eq!(q, s.task.start.q);
    assert!(qd.iter().all(|v| *v == 0.0));
}
