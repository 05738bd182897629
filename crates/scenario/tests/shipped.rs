//! Every TOML file shipped under data/ loads and passes its pre-check.

use std::path::{Path, PathBuf};

use horizon_scenario::{load, load_arm, precheck, FileKind};

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().expect("repo root")
}

fn toml_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("read {}: {e}", dir.display()))
        .map(|e| e.expect("dir entry").path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            toml_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "toml") {
            out.push(p);
        }
    }
}

fn shipped() -> Vec<PathBuf> {
    let mut v = Vec::new();
    toml_files(&repo_root().join("data"), &mut v);
    v
}

#[test]
fn every_shipped_file_loads_and_passes_its_precheck() {
    let files = shipped();
    let mut failures = Vec::new();
    let (mut arms, mut scenarios) = (0, 0);
    for f in &files {
        let in_arms = f.parent().is_some_and(|d| d.ends_with("arms"));
        assert_eq!(
            horizon_scenario::sniff(f) == Some(FileKind::Arm),
            in_arms,
            "{}: arm files live in data/arms/, scenarios elsewhere",
            f.display()
        );
        if in_arms {
            arms += 1;
            if let Err(e) = load_arm(f) {
                failures.push(e.to_string());
            }
            continue;
        }
        scenarios += 1;
        match load(f) {
            Err(e) => failures.push(e.to_string()),
            Ok(s) => {
                if let Err(problems) = precheck(&s) {
                    for p in problems {
                        failures.push(format!("{}: {p}", f.display()));
                    }
                }
            }
        }
    }
    assert!(failures.is_empty(), "shipped files fail:\n{}", failures.join("\n"));
    assert!(
        arms >= 2 && scenarios >= 8,
        "expected the two arms, S1-S6 and two experiments; found {arms} arms, {scenarios} others"
    );
}

#[test]
fn the_expected_files_ship() {
    let root = repo_root().join("data");
    for f in [
        "arms/two-link.toml",
        "arms/three-link.toml",
        "scenarios/s1.toml",
        "scenarios/s2.toml",
        "scenarios/s3.toml",
        "scenarios/s4.toml",
        "scenarios/s5.toml",
        "scenarios/s6.toml",
        "experiments/exp2.toml",
        "experiments/default.toml",
    ] {
        assert!(root.join(f).is_file(), "data/{f} is missing");
    }
}

fn data(rel: &str) -> PathBuf {
    repo_root().join("data").join(rel)
}

#[test]
fn two_link_arm_matches_table_4_1_and_the_code_ellipses() {
    let arm = load_arm(data("arms/two-link.toml")).unwrap();
    assert_eq!(arm.n(), 2);
    let (l1, l2) = (arm.link(0), arm.link(1));
    assert_eq!((l1.length, l2.length), (0.32, 0.21));
    assert_eq!((l1.mass, l2.mass), (9.244, 3.529));
    assert_eq!((l1.inertia, l2.inertia), (0.2097, 0.0206));
    assert_eq!((l1.com, l2.com), (0.16, 0.046));
    assert_eq!((l1.tau.hi, l2.tau.hi), (30.0, 6.0));
    assert_eq!((l1.tau.lo, l2.tau.lo), (-30.0, -6.0));
    let sq = |x: f64| x * x;
    assert!((sq(l1.ellipse.a) - 0.065957).abs() < 1e-12);
    assert!((sq(l1.ellipse.b) - 0.0088631).abs() < 1e-12);
    assert!((sq(l2.ellipse.a) - 0.030155).abs() < 1e-12);
    // The code's b₂², not Table 4.2's 8.8631e-3.
    assert!((sq(l2.ellipse.b) - 0.0041179).abs() < 1e-12);
    assert_eq!((l1.ellipse.center, l2.ellipse.center), (0.16, 0.083545));
    assert_eq!(arm.gravity(), 0.0);
}

#[test]
fn three_link_arm_matches_table_4_4() {
    let arm = load_arm(data("arms/three-link.toml")).unwrap();
    assert_eq!(arm.n(), 3);
    for l in arm.links() {
        assert_eq!((l.length, l.mass, l.inertia, l.com), (0.5, 2.06, 0.42917, 0.25));
        assert_eq!((l.ellipse.center, l.ellipse.a, l.ellipse.b), (0.25, 0.16, 0.01));
    }
}

#[test]
fn scenarios_carry_the_thesis_data() {
    let pi = std::f64::consts::PI;
    let s1 = load(data("scenarios/s1.toml")).unwrap();
    assert_eq!(s1.solver.nodes, 12);
    assert_eq!((s1.task.duration, s1.task.w_u, s1.task.w_e), (2.0, 1.0, 100.0));
    assert!((s1.task.start.q[1] - pi / 3.0).abs() < 1e-15);
    assert_eq!(s1.obstacles[0].at, horizon_arm::Point::new(0.43, 0.0));
    let r = s1.task.reference.unwrap();
    assert_eq!(r.profile, horizon_scenario::Profile::Cosine);
    // The reference starts at the start pose's tip.
    assert!((s1.arm.tip(&s1.task.start.q) - r.from).norm() < 1e-5);
    assert!(s1.task.goal.q.is_none() && s1.task.goal.qd == Some(horizon_arm::Joints::zeros()));

    assert_eq!(load(data("scenarios/s2.toml")).unwrap().solver.nodes, 20);
    assert_eq!(load(data("scenarios/s3.toml")).unwrap().obstacles[0].at, horizon_arm::Point::new(-0.30, -0.20));

    let s4 = load(data("scenarios/s4.toml")).unwrap();
    assert_eq!((s4.task.duration, s4.solver.nodes, s4.task.w_e), (5.0, 24, 0.0));
    assert!((s4.task.goal.q.unwrap()[0] + pi / 4.0).abs() < 1e-15);
    let s5 = load(data("scenarios/s5.toml")).unwrap();
    assert_eq!((s5.task.duration, s5.solver.nodes), (2.0, 20));
    assert!(s5.task.reference.is_none());

    let s6 = load(data("scenarios/s6.toml")).unwrap();
    assert_eq!((s6.arm.n(), s6.task.duration, s6.solver.nodes), (3, 1.8, 12));
    assert_eq!(s6.obstacles[0].at, horizon_arm::Point::new(0.96, 0.25));
    let r6 = s6.task.reference.unwrap();
    assert!((s6.arm.tip(&s6.task.start.q) - r6.from).norm() < 1e-12);
}

#[test]
fn experiments_have_rhc_and_run_and_exp2_reaches_the_thesis_obstacle_later() {
    let e = load(data("experiments/exp2.toml")).unwrap();
    let rhc = e.rhc.expect("[rhc]");
    assert_eq!((rhc.prediction, rhc.control, rhc.nodes), (0.6, 0.3, 16));
    assert!(e.run.is_some());
    let pi = std::f64::consts::PI;
    assert!((e.task.goal.q.unwrap()[0] - pi / 4.0).abs() < 1e-15);
    // Honest: clear at t = 0, but the obstacle does reach the thesis's (0.43, 0.15) later.
    assert!(e.arm.clearance(&e.task.start.q, &e.obstacles_at(0.0)).is_clear());
    let reaches = (0..=600)
        .any(|k| (e.obstacles[0].position(k as f64 * 0.01) - horizon_arm::Point::new(0.43, 0.15)).norm() < 1e-9);
    assert!(reaches, "exp2's obstacle should pass the thesis's (0.43, 0.15)");

    let d = load(data("experiments/default.toml")).unwrap();
    assert!(d.rhc.is_some() && d.run.is_some());
    assert!(!d.obstacles[0].is_static(), "the default experiment's obstacle must move");
}

/// A straight joint-space move would hit the default experiment's obstacle
/// (so avoidance is visible), while folding link 2 as it passes clears it
/// (so the task is feasible).
#[test]
fn default_experiment_needs_and_allows_avoidance() {
    let d = load(data("experiments/default.toml")).unwrap();
    let (q0, q1) = (d.task.start.q, d.task.goal.q.unwrap());
    // The receding-horizon planner completes this sweep in about 2 s (well
    // inside the 4 s deadline); judge the obstacle timing against that pace.
    let t_f = 2.0;
    assert!(t_f <= d.task.duration);
    let worst = |fold: f64| {
        (0..=2000)
            .map(|k| {
                let t = t_f * k as f64 / 2000.0;
                let s = t / t_f;
                let s = s * s * (3.0 - 2.0 * s);
                let mut q = q0 + (q1 - q0) * s;
                q[1] += fold * (std::f64::consts::PI * s).sin().powi(2);
                d.arm.clearance(&q, &d.obstacles_at(t)).value
            })
            .fold(f64::INFINITY, f64::min)
    };
    assert!(worst(0.0) < -0.5, "a straight move should collide: {}", worst(0.0));
    assert!(worst(1.5) > 0.1, "folding link 2 should clear: {}", worst(1.5));
}

/// The in-code fixture `Arm::thesis_two_link` is the shipped thesis arm.
#[test]
fn thesis_two_link_fixture_is_the_shipped_arm_file() {
    let file = load_arm(repo_root().join("data/arms/two-link.toml")).expect("two-link.toml loads");
    assert_eq!(file, horizon_arm::Arm::thesis_two_link(0.0));
}
