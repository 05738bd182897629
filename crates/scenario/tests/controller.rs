//! The experiment's `[controller]` table: law and LQR weights, defaults,
//! keyed errors; and `[rhc] objective`.

use std::path::{Path, PathBuf};

use horizon_scenario::{load, load_str, LqrWeights, TrackingLaw, WindowObjective};

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().expect("repo root")
}

fn with_controller(table: &str) -> String {
    let base = std::fs::read_to_string(repo_root().join("data/experiments/default.toml")).unwrap();
    format!("{base}\n{table}\n")
}

fn file() -> PathBuf {
    repo_root().join("data/experiments/default.toml")
}

#[test]
fn defaults_and_the_shipped_gains_experiment() {
    let s = load(file()).unwrap();
    let c = s.rhc.unwrap().controller;
    assert_eq!(c.law, TrackingLaw::Joint);
    assert_eq!(c.lqr, LqrWeights { q: 1e4, qd: 10.0, r: 1.0, step: 0.002 });
    let s = load(repo_root().join("data/experiments/gains.toml")).unwrap();
    assert_eq!(s.rhc.unwrap().controller.law, TrackingLaw::PlannedGains);
    let s = load_str(&with_controller("[controller]\nlaw = \"workspace\"\nlqr_r = 0.5"), file()).unwrap();
    let c = s.rhc.unwrap().controller;
    assert_eq!((c.law, c.lqr.r, c.lqr.q), (TrackingLaw::Workspace, 0.5, 1e4));
}

#[test]
fn bad_values_name_the_file_key_and_expected() {
    for (table, key, what) in [
        (
            "[controller]\nlaw = \"lqr\"",
            "controller.law",
            "expected one of \"joint\", \"workspace\", \"planned-gains\", got \"lqr\"",
        ),
        ("[controller]\nlqr_r = 0.0", "controller.lqr_r", "expected a finite number > 0"),
        ("[controller]\nlqr_q = -1.0", "controller.lqr_q", "expected a finite number >= 0"),
        ("[controller]\nlqr_q = 0.0\nlqr_qd = 0.0", "controller.lqr_q", "both 0"),
        ("[controller]\nlqr_step = 0.5", "controller.lqr_step", "expected a step in (0, 0.1] s"),
        ("[controller]\nkp = 3.0", "controller.kp", "unknown key; expected one of"),
    ] {
        let e = load_str(&with_controller(table), file()).unwrap_err();
        let text = e.to_string();
        assert_eq!(e.key(), Some(key), "{text}");
        assert!(text.starts_with(&file().display().to_string()), "{text}");
        assert!(text.contains(what), "{what:?} in {text}");
    }
    // [controller] in a one-shot scenario (no [rhc]) is refused.
    let s1 = std::fs::read_to_string(repo_root().join("data/scenarios/s1.toml")).unwrap();
    let e = load_str(&format!("{s1}\n[controller]\nlaw = \"joint\"\n"), repo_root().join("data/scenarios/s1.toml"))
        .unwrap_err();
    assert_eq!(e.key(), Some("controller"), "{e}");
}

/// `[rhc] objective`: effort-to-go by default, soft-goal on request, and a
/// keyed error naming the choices otherwise.
#[test]
fn window_objective_default_choice_and_error() {
    let base = std::fs::read_to_string(file()).unwrap();
    assert_eq!(load(file()).unwrap().rhc.unwrap().objective, WindowObjective::EffortToGo);
    let with = |v: &str| base.replace("[rhc]\n", &format!("[rhc]\nobjective = {v}\n"));
    assert!(with("\"x\"").contains("objective = \"x\""), "the fixture has an [rhc] table");
    let s = load_str(&with("\"soft-goal\""), file()).unwrap();
    assert_eq!(s.rhc.unwrap().objective, WindowObjective::SoftGoal);
    for (v, what) in
        [("\"fast\"", "expected one of \"effort-to-go\", \"soft-goal\", got \"fast\""), ("3", "rhc.objective")]
    {
        let e = load_str(&with(v), file()).unwrap_err();
        let text = e.to_string();
        assert_eq!(e.key(), Some("rhc.objective"), "{text}");
        assert!(text.starts_with(&file().display().to_string()), "{text}");
        assert!(text.contains(what), "{what:?} in {text}");
    }
}
