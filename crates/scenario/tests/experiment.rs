//! The experiment loader: the built-in experiment, unknown built-ins, and
//! file errors that name the file.

use horizon_scenario::experiment;

#[test]
fn builtin_experiment_loads() {
    let s = experiment::load("builtin:safe").unwrap();
    assert_eq!(s.arm.n(), 2);
    assert_eq!(s.obstacles.len(), 2);
    assert!(s.rhc.is_some() && s.run.is_some());
    assert!(experiment::load("builtin:nope").is_err());
    assert!(experiment::load("/nonexistent/x.toml").unwrap_err().contains("x.toml"));
}
