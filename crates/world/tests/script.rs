//! Obstacle scripts: the shipped experiments scripted cleanly, CSV replay,
//! waypoint paths, circles and seeded walks, and the plant's view agreeing
//! with the message.

use horizon_arm::{Obstacle, Point};
use horizon_messages::{Header, MAX_OBSTACLES};
use horizon_scenario::experiment;
use horizon_world::*;

#[test]
fn shipped_experiments_load_and_script_cleanly() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/experiments");
    let mut count = 0;
    for entry in std::fs::read_dir(&dir).expect("data/experiments") {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let s = experiment::load(path.to_str().unwrap()).unwrap_or_else(|e| panic!("{e}"));
        assert!(s.run.is_some() && s.rhc.is_some(), "{}: an experiment has [rhc] and [run]", path.display());
        let script = ObstacleScript::from_scenario(&s);
        for k in 0..=60 {
            let set = script.set_at(k as f64 * 0.1, Header::default());
            assert_eq!(set.count as usize, s.obstacles.len().min(MAX_OBSTACLES));
            for o in set.active() {
                assert!([o.x, o.y, o.vx, o.vy, o.radius].iter().all(|v| v.is_finite()), "{}", path.display());
            }
            // The published positions are the loader's own MovingObstacle::position.
            for (o, m) in set.active().iter().zip(&s.obstacles) {
                assert_eq!(Point::new(o.x, o.y), m.position(k as f64 * 0.1));
            }
        }
        count += 1;
    }
    assert!(count >= 1, "no experiment files in {}", dir.display());
}

#[test]
fn csv_replay_is_published_with_its_positions_and_velocities() {
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/experiments/csv-replay.toml");
    let s = experiment::load(file.to_str().unwrap()).unwrap();
    let script = ObstacleScript::from_scenario(&s);
    // Rows 0.1 s apart (data/obstacles/crossing.csv): halfway between
    // rows 1 and 2 the position is their mean, the velocity their slope.
    let m = &s.obstacles[0];
    let (p1, p2) = (m.path[1].1, m.path[2].1);
    let set = script.set_at(0.15, Header::default());
    let o = set.obstacles[0];
    assert!((Point::new(o.x, o.y) - (p1 + p2) / 2.0).norm() < 1e-12, "{o:?}");
    let v = (p2 - p1) / 0.1;
    assert!((Point::new(o.vx, o.vy) - v).norm() < 1e-6, "{o:?} vs {v:?}");
    assert_eq!(o.radius, 0.02);
    // After the last row (t = 3 s): held, at rest.
    let o = script.set_at(4.0, Header::default()).obstacles[0];
    assert_eq!((o.x, o.y, o.vx, o.vy), (0.47, -0.6, 0.0, 0.0));
}

#[test]
fn paths_circles_and_walks() {
    let s = experiment::load("builtin:safe").unwrap();
    let mut script = ObstacleScript::from_scenario(&s);
    script.add_spec("circle:0.5,0.0,0.1,2.0,0.02").unwrap();
    script.add_spec("walk:42,0.3,0.3,0.02").unwrap();
    assert!(script.add_spec("circle:1,2").is_err());
    assert!(script.add_spec("blob:1,2").is_err());
    assert_eq!(script.len(), 4);
    // Waypoint path: linear from `at` to the first waypoint over 1 s.
    let set = script.set_at(0.5, Header::default());
    assert_eq!(set.count, 4);
    let o = set.obstacles[0];
    assert!((o.y - (-0.85)).abs() < 1e-9 && (o.vy - 0.1).abs() < 1e-6, "{o:?}");
    // Circle: speed = orbit · 2π / period.
    let c = set.obstacles[2];
    assert!(((c.vx * c.vx + c.vy * c.vy).sqrt() - 0.1 * std::f64::consts::PI).abs() < 1e-9);
    assert!((((c.x - 0.5).powi(2) + c.y.powi(2)).sqrt() - 0.1).abs() < 1e-12);
    // Same seed, same walk; the walk moves.
    let mut again = ObstacleScript::default();
    again.add_spec("walk:42,0.3,0.3,0.02").unwrap();
    assert_eq!(again.obstacles[0].position(7.3), script.obstacles[3].position(7.3));
    assert_ne!(again.obstacles[0].position(7.3), Point::new(0.3, 0.3));
    // Plant view agrees with the message.
    let mut out = [Obstacle::point(0.0, 0.0); MAX_OBSTACLES];
    assert_eq!(script.obstacles_at(0.5, &mut out), 4);
    assert_eq!(out[2].at, Point::new(c.x, c.y));
}

#[test]
fn crossings_and_roams_last_any_run_in_constant_memory() {
    let mut script = ObstacleScript::default();
    script.add_spec("cross:0.2,-0.5,0.2,0.5,8.0,0.03,0.25").unwrap();
    script.add_spec("roam:7,0.6,0.1,0.15,2.0,0.03").unwrap();
    for bad in ["cross:0,0,1,1,0", "cross:0,0,1,1,2,0.01,1.0", "roam:7,0,0,-1,2", "roam:1.5,0,0,0.1,2", "roam:1,0,0,1"]
    {
        assert!(script.add_spec(bad).is_err(), "{bad} accepted");
    }
    let (cross, roam) = (&script.obstacles[0], &script.obstacles[1]);
    // Crossing: at the midpoint at t = 0 (a quarter round trip done), at B a
    // quarter later, back at A after half a period, periodic.
    assert!((cross.position(0.0) - Point::new(0.2, 0.0)).norm() < 1e-12);
    assert!((cross.position(2.0) - Point::new(0.2, 0.5)).norm() < 1e-12);
    assert!((cross.position(6.0) - Point::new(0.2, -0.5)).norm() < 1e-12);
    assert!((cross.position(3600.0 + 2.0) - cross.position(2.0)).norm() < 1e-9);
    assert!((cross.velocity(1.0).norm() - 0.25).abs() < 1e-6);
    // Roam: deterministic, inside its disk at every time of a day, moving,
    // linear between knots, and nothing stored.
    let mut again = ObstacleScript::default();
    again.add_spec("roam:7,0.6,0.1,0.15,2.0,0.03").unwrap();
    let mut moved = 0.0f64;
    for i in 0..2000 {
        let t = i as f64 * 43.21;
        let p = roam.position(t);
        assert_eq!(p, again.obstacles[0].position(t));
        assert!((p - Point::new(0.6, 0.1)).norm() <= 0.15 + 1e-12, "t = {t}: {p:?}");
        moved = moved.max((p - roam.position(t + 1.0)).norm());
    }
    assert!(moved > 0.01);
    let mid = (roam.position(4.0) + roam.position(6.0)) / 2.0;
    assert!((roam.position(5.0) - mid).norm() < 1e-12);
    let mut other = ObstacleScript::default();
    other.add_spec("roam:8,0.6,0.1,0.15,2.0,0.03").unwrap();
    assert_ne!(other.obstacles[0].position(5.0), roam.position(5.0));
    assert!(matches!(roam.motion, horizon_world::Motion::Roam { .. }));
}
