//! `[[obstacle]] circle = {…}` and `walk = {…}`: loaded into the same
//! piecewise-linear tracks everything else replays; conflicting or bad keys
//! are refused naming the file, the key and what was expected.

use std::path::{Path, PathBuf};

use horizon_arm::Point;
use horizon_scenario::{load, load_str, LoadError};

fn arm() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/arms/two-link.toml").display().to_string()
}

fn file() -> PathBuf {
    PathBuf::from("/virtual/motion-test.toml")
}

fn scenario(obstacle: &str) -> String {
    format!(
        r#"name = "motion test"
arm = "{}"

[task]
duration = 2.0
start = {{ q = [0.0, 1.0471976] }}
goal = {{ q = [0.7853982, 0.7853982] }}

[[obstacle]]
{obstacle}
"#,
        arm()
    )
}

fn error(obstacle: &str) -> String {
    match load_str(&scenario(obstacle), file()) {
        Ok(_) => panic!("accepted: {obstacle}"),
        Err(e @ LoadError::Invalid { .. }) => e.to_string(),
        Err(e) => panic!("wrong kind of error for {obstacle}: {e}"),
    }
}

#[test]
fn circle_and_walk_load_as_tracks() {
    let s = load_str(
        &scenario(
            "radius = 0.02\ncircle = { center = [0.5, 0.0], orbit = 0.1, period = 2.0, phase = 1.5707963267948966 }",
        ),
        file(),
    )
    .unwrap();
    let o = &s.obstacles[0];
    assert!((o.at - Point::new(0.5, 0.1)).norm() < 1e-12, "starts at center + orbit·(cos φ, sin φ)");
    assert_eq!(o.radius, 0.02);
    // A scenario without [run]: sampled until duration + 1 s = 3 s.
    assert!((o.path.last().unwrap().0 - 3.0).abs() < 1e-9);
    for t in [0.3, 0.77, 1.0, 2.9] {
        let d = (o.position(t) - Point::new(0.5, 0.0)).norm();
        assert!((d - 0.1).abs() < 2e-4, "t = {t}: off the orbit by {}", d - 0.1);
    }
    assert!((o.position(1.0) - Point::new(0.5, -0.1)).norm() < 1e-9, "half a turn later, opposite side");

    let s = load_str(&scenario("at = [0.4, 0.3]\nwalk = { seed = 3, step = 0.05, every = 0.5, until = 4.0 }"), file())
        .unwrap();
    let o = &s.obstacles[0];
    assert_eq!(o.path.len(), 8);
    assert_eq!(o.path, horizon_scenario::motion::walk(3, Point::new(0.4, 0.3), 0.05, 0.5, 4.0));
    assert!(o.position(0.0) == Point::new(0.4, 0.3));
}

#[test]
fn bad_circle_and_walk_keys_are_refused_by_name() {
    let e = error("at = [0.4, 0.0]\ncircle = { center = [0.5, 0.0], orbit = 0.1, period = 2.0 }");
    assert!(
        e.contains("motion-test.toml") && e.contains("obstacle[0].at") && e.contains("either `circle` or `at`"),
        "{e}"
    );
    let e = error("circle = { center = [0.5, 0.0], orbit = 0.1, period = 0.0 }");
    assert!(e.contains("obstacle[0].circle.period") && e.contains("expected a finite number > 0, got 0"), "{e}");
    let e = error("circle = { center = [0.5], orbit = 0.1, period = 1.0 }");
    assert!(e.contains("obstacle[0].circle.center") && e.contains("expected a point [x, y]"), "{e}");
    let e = error("circle = { center = [0.5, 0.0], orbit = 0.1, period = 1.0, speed = 2 }");
    assert!(e.contains("speed"), "unknown key named: {e}");
    let e = error("at = [0.4, 0.3]\npath = [[1.0, 0.4, 0.2]]\nwalk = { seed = 1, step = 0.05 }");
    assert!(e.contains("obstacle[0].path") && e.contains("either `walk` or `path`"), "{e}");
    let e = error("at = [0.4, 0.3]\nwalk = { seed = 1, step = -0.05 }");
    assert!(e.contains("obstacle[0].walk.step") && e.contains(">= 0"), "{e}");
    let e = error("at = [0.4, 0.3]\nwalk = { seed = 1, step = 0.05, every = 1e-9 }");
    assert!(e.contains("obstacle[0].walk.every") && e.contains("at most 100000 knots"), "{e}");
    let e = error("walk = { seed = 1, step = 0.05 }");
    assert!(e.contains("obstacle[0].at") && e.contains("missing"), "{e}");
}

#[test]
fn the_shipped_orbit_walk_experiment_samples_until_the_run_ends() {
    let s = load(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/experiments/orbit-walk.toml")).unwrap();
    // [run] duration 6 s > task duration 4 s: tracks run to 7 s.
    for o in &s.obstacles {
        assert!((o.path.last().unwrap().0 - 7.0).abs() < 0.3, "track ends at {}", o.path.last().unwrap().0);
    }
}
