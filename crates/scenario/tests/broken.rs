//! Broken files: each gives its expected error, naming the file, the key
//! path and what was expected. Impossible problems fail the pre-check.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use horizon_scenario::{load, load_arm, precheck, LoadError, PrecheckError};

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().expect("repo root")
}

fn two_link() -> String {
    repo_root().join("data/arms/two-link.toml").display().to_string()
}

/// A fresh directory for one test's files.
fn temp_dir(tag: &str) -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    let d = std::env::temp_dir().join(format!(
        "horizon-scenario-{}-{}-{tag}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// A valid S1-like scenario; `{ARM}` is the two-link arm file.
const GOOD: &str = r#"
name = "good"
arm = '{ARM}'

[task]
duration = 2.0
start = { q = [0.0, 1.0471975511965976], qd = [0.0, 0.0] }
goal = { qd = [0.0, 0.0] }
w_u = 1.0
w_e = 100.0
reference = { from = [0.425, 0.181865], to = [0.425, -0.181865], profile = "cosine" }

[[obstacle]]
at = [0.43, 0.0]
radius = 0.0

[[obstacle]]
at = [-0.4, 0.3]
path = [[0.5, -0.4, 0.2], [1.0, -0.3, 0.2]]

[solver]
method = "trapezoidal"
nodes = 12
tolerance = 1e-6
"#;

fn good() -> String {
    GOOD.replace("{ARM}", &two_link())
}

/// `good()` with `from` replaced by `to` (must match exactly once).
fn edit(from: &str, to: &str) -> String {
    let g = good();
    assert_eq!(g.matches(from).count(), 1, "edit target {from:?} must occur once");
    g.replace(from, to)
}

fn load_err(tag: &str, text: &str) -> (PathBuf, LoadError) {
    let dir = temp_dir(tag);
    let f = write(&dir, &format!("{tag}.toml"), text);
    match load(&f) {
        Ok(_) => panic!("{tag}: expected a load error, got Ok"),
        Err(e) => (f, e),
    }
}

/// Loads `text`, expects an error whose message names the file, `key` and contains every `parts`.
fn expect_load_error(tag: &str, text: &str, key: &str, parts: &[&str]) -> LoadError {
    let (f, e) = load_err(tag, text);
    let msg = e.to_string();
    let fname = f.display().to_string();
    assert!(msg.contains(&fname), "{tag}: message should name the file {fname}: {msg}");
    assert!(msg.contains(&format!(": {key}: ")), "{tag}: message should name the key `{key}`: {msg}");
    assert_eq!(e.key(), Some(key), "{tag}: key() of {msg}");
    for p in parts {
        assert!(msg.contains(p), "{tag}: message should contain {p:?}: {msg}");
    }
    e
}

fn precheck_errors(tag: &str, text: &str) -> Vec<PrecheckError> {
    let dir = temp_dir(tag);
    let f = write(&dir, &format!("{tag}.toml"), text);
    let s = load(&f).unwrap_or_else(|e| panic!("{tag}: should load: {e}"));
    match precheck(&s) {
        Ok(()) => panic!("{tag}: the pre-check should fail"),
        Err(v) => v,
    }
}

#[test]
fn the_template_is_good() {
    let dir = temp_dir("good");
    let f = write(&dir, "good.toml", &good());
    let s = load(&f).unwrap();
    precheck(&s).unwrap();
    assert_eq!(s.obstacles[1].path.len(), 2);
}

#[test]
fn unknown_key() {
    expect_load_error(
        "unknown",
        &edit("w_u = 1.0", "w_u = 1.0\ncolour = \"red\""),
        "task.colour",
        &["unknown key", "duration"],
    );
    expect_load_error("unknown-top", &format!("speed = 3\n{}", good()), "speed", &["unknown key", "expected one of"]);
    expect_load_error(
        "unknown-inline",
        &edit("radius = 0.0", "radius = 0.0\nshape = \"round\""),
        "obstacle[0].shape",
        &["unknown key"],
    );
}

#[test]
fn wrong_type() {
    expect_load_error(
        "type",
        &edit("duration = 2.0", "duration = \"two\""),
        "task.duration",
        &["expected a number", "string"],
    );
    expect_load_error(
        "type-elem",
        &edit("qd = [0.0, 0.0] }\ngoal", "qd = [0.0, true] }\ngoal"),
        "task.start.qd[1]",
        &["expected a number"],
    );
    expect_load_error("type-nodes", &edit("nodes = 12", "nodes = 12.5"), "solver.nodes", &["expected a whole number"]);
}

#[test]
fn wrong_vector_length() {
    let e = expect_load_error(
        "veclen",
        &edit("q = [0.0, 1.0471975511965976]", "q = [0.0, 1.0, 2.0]"),
        "task.start.q",
        &["expected 2 numbers (one per link), got 3"],
    );
    assert!(e.to_string().ends_with("task.start.q: expected 2 numbers (one per link), got 3"), "{e}");
    expect_load_error(
        "veclen-ref",
        &edit("to = [0.425, -0.181865]", "to = [0.425]"),
        "task.reference.to",
        &["expected a point [x, y]"],
    );
    expect_load_error(
        "veclen-path",
        &edit("[0.5, -0.4, 0.2]", "[0.5, -0.4]"),
        "obstacle[1].path[0]",
        &["expected a waypoint [t, x, y]"],
    );
}

#[test]
fn negative_mass_names_the_arm_file_and_link() {
    let dir = temp_dir("negmass");
    let arm_text = std::fs::read_to_string(two_link()).unwrap().replace("mass = 3.529", "mass = -3.529");
    let arm = write(&dir, "bad-arm.toml", &arm_text);
    let scen = write(&dir, "scen.toml", &good().replace(&two_link(), "bad-arm.toml"));
    let e = load(&scen).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains(&scen.display().to_string()), "{msg}");
    assert!(msg.contains(&arm.display().to_string()), "names the arm file: {msg}");
    assert!(msg.contains("link[1].mass: expected a finite number > 0 and <= 1000 kg, got -3.529"), "{msg}");
    assert_eq!(e.file(), arm.as_path());
    assert_eq!(e.key(), Some("link[1].mass"));
    // The arm file on its own.
    let e = load_arm(&arm).unwrap_err().to_string();
    assert!(e.starts_with(&format!("{}: link[1].mass: expected a finite number > 0", arm.display())), "{e}");
}

#[test]
fn bad_arm_files() {
    let dir = temp_dir("arms");
    let base = std::fs::read_to_string(two_link()).unwrap();
    let cases: &[(&str, &str, &str, &str)] = &[
        ("b = 0.0641708656634769", "b = 0.0", "link[1].ellipse.b", "expected a finite number > 0"),
        ("tau = [-6.0, 6.0]", "tau = [6.0, -6.0]", "link[1].tau", "lo <= hi"),
        ("tau = [-6.0, 6.0]", "tau = [1.0, 6.0]", "link[1].tau", "contain 0"),
        ("tau = [-6.0, 6.0]", "tau = [-6.0, 0.0, 6.0]", "link[1].tau", "expected limits [lo, hi] (2 numbers), got 3"),
        ("com = 0.046", "com = 0.046\ncolor = 1", "link[1].color", "unknown key"),
        ("gravity = 0.0", "gravity = nan", "gravity", "expected a finite number"),
        ("inertia = 0.0206", "", "link[1].inertia", "missing"),
    ];
    for (i, (from, to, key, expected)) in cases.iter().enumerate() {
        assert!(base.contains(from), "{from}");
        // Replace only the second link's occurrence (the last one).
        let at = base.rfind(from).unwrap();
        let text = format!("{}{}{}", &base[..at], to, &base[at + from.len()..]);
        let f = write(&dir, &format!("arm{i}.toml"), &text);
        let msg = load_arm(&f).unwrap_err().to_string();
        assert!(msg.contains(&format!("{}: {key}: ", f.display())), "case {i}: key {key}: {msg}");
        assert!(msg.contains(expected), "case {i}: {expected:?} in {msg}");
    }
    let f = write(&dir, "nolinks.toml", "name = \"none\"\n");
    let msg = load_arm(&f).unwrap_err().to_string();
    assert!(msg.contains(": link: expected between 1 and 8 [[link]] tables, got 0"), "{msg}");
}

#[test]
fn nodes_zero() {
    expect_load_error(
        "nodes",
        &edit("nodes = 12", "nodes = 0"),
        "solver.nodes",
        &["expected a whole number >= 2 and <= 5000", "got 0"],
    );
    expect_load_error(
        "nodes-neg",
        &edit("nodes = 12", "nodes = -3"),
        "solver.nodes",
        // The real rule, not serde's "a whole number >= 0".
        &["expected a whole number >= 2 and <= 5000", "-3"],
    );
}

#[test]
fn bad_method_name() {
    expect_load_error(
        "method",
        &edit("method = \"trapezoidal\"", "method = \"euler\""),
        "solver.method",
        &["expected one of \"trapezoidal\", \"hermite-simpson\", \"lgl\", \"dmoc\", got \"euler\""],
    );
    expect_load_error(
        "profile",
        &edit("profile = \"cosine\"", "profile = \"sine\""),
        "task.reference.profile",
        &["expected \"linear\" or \"cosine\""],
    );
}

#[test]
fn non_increasing_path_times() {
    expect_load_error(
        "pathtimes",
        &edit("[1.0, -0.3, 0.2]", "[0.5, -0.3, 0.2]"),
        "obstacle[1].path[1]",
        &["strictly increasing"],
    );
    expect_load_error("pathneg", &edit("[0.5, -0.4, 0.2]", "[-0.5, -0.4, 0.2]"), "obstacle[1].path[0]", &["t >= 0"]);
}

#[test]
fn other_bad_values() {
    expect_load_error(
        "tol",
        &edit("tolerance = 1e-6", "tolerance = 0.0"),
        "solver.tolerance",
        &["expected a finite number >= 1e-12 and <= 0.1, got 0"],
    );
    expect_load_error(
        "dur",
        &edit("duration = 2.0", "duration = -2.0"),
        "task.duration",
        &["> 0 and <= 600 s, got -2"],
    );
    expect_load_error("inf", &edit("at = [0.43, 0.0]", "at = [inf, 0.0]"), "obstacle[0].at[0]", &["finite"]);
    expect_load_error("radius", &edit("radius = 0.0", "radius = -0.1"), "obstacle[0].radius", &[">= 0"]);
    expect_load_error("missing", &edit("duration = 2.0\n", ""), "task.duration", &["missing"]);
    let rhc = format!("{}\n[rhc]\nprediction = 0.3\ncontrol = 0.6\nnodes = 16\n[run]\nduration = 6.0\n", good());
    expect_load_error("rhc", &rhc, "rhc.control", &["expected a control horizon <= the prediction horizon"]);
    let rhc = format!("{}\n[rhc]\nprediction = 0.6\ncontrol = 0.3\nnodes = 16\n", good());
    expect_load_error("norun", &rhc, "run", &["[run]"]);
    let rhc = format!("{}\n[rhc]\nprediction = 0.6\ncontrol = 0.3\nnodes = 1\n[run]\nduration = 6.0\n", good());
    expect_load_error("rhcnodes", &rhc, "rhc.nodes", &[">= 2"]);
    expect_load_error(
        "nodesonly",
        &edit("tolerance = 1e-6", "tolerance = 1e-6\nnodes_only = true\nclearance_points = 3"),
        "solver.nodes_only",
        &["contradict"],
    );
}

#[test]
fn inline_arm_errors_carry_the_arm_prefix() {
    let text = r#"
name = "inline"
[task]
duration = 1.0
start = { q = [0.0] }
[arm]
name = "one link"
[[arm.link]]
length = 0.3
mass = 1.0
inertia = 0.01
com = 0.15
ellipse = { center = 0.15, a = 0.2, b = "wide" }
q = [-3.0, 3.0]
qd = [-1.0, 1.0]
tau = [-1.0, 1.0]
"#;
    expect_load_error("inline", text, "arm.link[0].ellipse.b", &["expected a number"]);
    // And a good inline arm loads.
    let dir = temp_dir("inline-ok");
    let f = write(&dir, "ok.toml", &text.replace("\"wide\"", "0.05"));
    let s = load(&f).unwrap();
    assert_eq!(s.arm.n(), 1);
    precheck(&s).unwrap();
}

#[test]
fn missing_arm_file() {
    let e = expect_load_error(
        "noarm",
        &good().replace(&two_link(), "no/such/arm.toml"),
        "arm",
        &["no/such/arm.toml", "cannot be read"],
    );
    assert!(matches!(e, LoadError::Invalid { .. }));
}

#[test]
fn malformed_toml() {
    let (f, e) = load_err("malformed", &good().replace("[solver]", "[solver"));
    let msg = e.to_string();
    assert!(matches!(e, LoadError::Syntax { .. }), "{msg}");
    assert!(msg.starts_with(&format!("{}:", f.display())), "{msg}");
    assert!(msg.contains("malformed TOML"), "{msg}");
    let line = good().replace("[solver]", "[solver").lines().position(|l| l == "[solver").unwrap() + 1;
    assert!(msg.contains(&format!(":{line}:")), "line {line} in {msg}");
}

#[test]
fn unreadable_file() {
    let e = load("/no/such/dir/scenario.toml").unwrap_err();
    assert!(matches!(e, LoadError::Read { .. }));
    assert!(e.to_string().starts_with("/no/such/dir/scenario.toml: cannot read"), "{e}");
}

#[test]
fn arm_file_given_as_scenario() {
    let dir = temp_dir("armasscen");
    let f = write(&dir, "arm.toml", &std::fs::read_to_string(two_link()).unwrap());
    let msg = load(&f).unwrap_err().to_string();
    assert!(msg.contains("looks like an arm file"), "{msg}");
}

// ------------------------------------------------------------- pre-checks

#[test]
fn start_in_collision() {
    // (0.38, 0.05) is just past joint 2, on link 2 of the start pose.
    let errs = precheck_errors("startcoll", &edit("at = [0.43, 0.0]", "at = [0.38, 0.05]"));
    let msg = errs.iter().map(|e| e.to_string()).collect::<Vec<_>>().join("\n");
    assert!(matches!(errs[0], PrecheckError::StartInCollision { obstacle: 0, .. }), "{msg}");
    assert!(
        msg.contains("start pose is inside link 2's ellipse for obstacle 1 at (0.38, 0.05): clearance -0.82"),
        "{msg}"
    );
    assert!(msg.contains("(must be >= 0)"), "{msg}");
}

#[test]
fn goal_outside_joint_limits() {
    let text = edit("goal = { qd = [0.0, 0.0] }", "goal = { q = [0.0, 4.0], qd = [0.0, 0.0] }");
    let errs = precheck_errors("goallim", &text);
    let msg = errs.iter().map(|e| e.to_string()).collect::<Vec<_>>().join("\n");
    assert!(
        errs.iter().any(|e| matches!(e, PrecheckError::OutsideLimits { joint: 1, value, .. } if *value == 4.0)),
        "{msg}"
    );
    assert!(msg.contains("task.goal.q: joint 2 is 4 rad, outside the arm's joint limits [-3.1416, 3.1416]"), "{msg}");
    // Start velocity beyond the limit.
    let errs = precheck_errors("startqd", &edit("qd = [0.0, 0.0] }\ngoal", "qd = [12.0, 0.0] }\ngoal"));
    assert!(errs
        .iter()
        .any(|e| e.to_string().contains("task.start.qd: joint 1 is 12 rad/s, outside the arm's velocity limits")));
}

#[test]
fn reference_out_of_reach() {
    let errs = precheck_errors("reach", &edit("to = [0.425, -0.181865]", "to = [0.6, -0.3]"));
    let msg = errs.iter().map(|e| e.to_string()).collect::<Vec<_>>().join("\n");
    assert!(matches!(errs[0], PrecheckError::ReferenceBeyondReach { .. }), "{msg}");
    assert!(
        msg.contains("goal out of reach") && msg.contains("(0.6, -0.3)") && msg.contains("reach of 0.53 m"),
        "{msg}"
    );
    // Through the hole around the base (inner reach 0.11 m).
    let errs = precheck_errors("inner", &edit("to = [0.425, -0.181865]", "to = [-0.425, -0.181865]"));
    assert!(errs.iter().any(|e| matches!(e, PrecheckError::ReferenceInsideInnerReach { .. })), "{errs:?}");
}

#[test]
fn literal_experiment_2_starts_inside_link_2() {
    let f = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/exp2-literal.toml");
    let s = load(&f).unwrap();
    let errs = precheck(&s).unwrap_err();
    assert_eq!(errs.len(), 1, "{errs:?}");
    match &errs[0] {
        PrecheckError::StartInCollision { link: 1, obstacle: 0, at, clearance } => {
            assert_eq!(*at, horizon_arm::Point::new(0.43, 0.15));
            assert!(*clearance < -0.5 && *clearance > -0.6, "{clearance}");
        }
        e => panic!("unexpected {e}"),
    }
    assert_eq!(
        errs[0].to_string(),
        "start pose is inside link 2's ellipse for obstacle 1 at (0.43, 0.15): clearance -0.5596 (must be >= 0)"
    );
}

#[test]
fn other_impossible_problems() {
    // Goal pose in collision at t = duration.
    let text = edit("goal = { qd = [0.0, 0.0] }", "goal = { q = [0.0, 0.0], qd = [0.0, 0.0] }")
        .replace("at = [0.43, 0.0]", "at = [0.45, 0.0]");
    let errs = precheck_errors("goalcoll", &text);
    assert!(errs.iter().any(|e| matches!(e, PrecheckError::GoalInCollision { link: 1, .. })), "{errs:?}");
    // Too far for the velocity limit.
    let text =
        edit("goal = { qd = [0.0, 0.0] }", "goal = { q = [3.0, 1.0] }").replace("duration = 2.0", "duration = 0.2");
    let errs = precheck_errors("toofar", &text);
    assert!(errs.iter().any(|e| matches!(e, PrecheckError::TooFar { joint: 0, .. })), "{errs:?}");
    // An obstacle at the base: inside link 1 whatever q1 is.
    let errs = precheck_errors("base", &edit("at = [-0.4, 0.3]", "at = [0.02, 0.01]"));
    assert!(errs.iter().any(|e| matches!(e, PrecheckError::ObstacleUnavoidable { obstacle: 1, .. })), "{errs:?}");
    // Experiments: run shorter than the task, goal velocity to hold, no goal.
    let exp = format!("{}\n[rhc]\nprediction = 0.6\ncontrol = 0.3\nnodes = 16\n[run]\nduration = 1.0\n", good())
        .replace("goal = { qd = [0.0, 0.0] }", "goal = { qd = [0.5, 0.0] }");
    let errs = precheck_errors("exp", &exp);
    assert!(errs.iter().any(|e| matches!(e, PrecheckError::RunShorterThanTask { .. })), "{errs:?}");
    assert!(errs.iter().any(|e| matches!(e, PrecheckError::HoldWithVelocity { joint: 0, .. })), "{errs:?}");
    let exp =
        exp.replace("reference = { from = [0.425, 0.181865], to = [0.425, -0.181865], profile = \"cosine\" }", "");
    let errs = precheck_errors("expnogoal", &exp);
    assert!(errs.iter().any(|e| matches!(e, PrecheckError::ExperimentWithoutGoal)), "{errs:?}");
    // An obstacle that comes to rest on the goal pose of an experiment.
    let exp = format!("{}\n[rhc]\nprediction = 0.6\ncontrol = 0.3\nnodes = 16\n[run]\nduration = 6.0\n", good())
        .replace("goal = { qd = [0.0, 0.0] }", "goal = { q = [0.0, 0.0], qd = [0.0, 0.0] }")
        .replace("[1.0, -0.3, 0.2]", "[1.0, -0.3, 0.2], [4.0, 0.45, 0.0]")
        .replace("at = [0.43, 0.0]", "at = [0.0, 0.4]");
    let errs = precheck_errors("restgoal", &exp);
    assert!(errs.iter().any(|e| matches!(e, PrecheckError::GoalNeverClear { obstacle: 1, .. })), "{errs:?}");
}

/// No input makes the loader panic: every shipped file with each line
/// removed, and truncated at many points.
#[test]
fn never_panics_on_damaged_files() {
    let dir = temp_dir("damaged");
    let root = repo_root();
    let mut files = vec![
        root.join("data/arms/two-link.toml"),
        root.join("data/scenarios/s1.toml"),
        root.join("data/scenarios/s6.toml"),
        root.join("data/experiments/exp2.toml"),
    ];
    files.push(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/exp2-literal.toml"));
    let mut k = 0;
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        // Arm paths relative to data/...: point them at the real arms.
        let text = text
            .replace("../arms/", &format!("{}/data/arms/", root.display()))
            .replace("../../../../data/arms/", &format!("{}/data/arms/", root.display()));
        let lines: Vec<&str> = text.lines().collect();
        let mut variants = Vec::new();
        for i in 0..lines.len() {
            let mut v = lines.clone();
            v.remove(i);
            variants.push(v.join("\n"));
        }
        for cut in (0..text.len()).step_by(13) {
            if text.is_char_boundary(cut) {
                variants.push(text[..cut].to_string());
            }
        }
        for v in variants {
            k += 1;
            let p = write(&dir, &format!("v{k}.toml"), &v);
            if let Ok(s) = load(&p) {
                let _ = precheck(&s);
            }
            let _ = load_arm(&p);
        }
    }
    assert!(k > 100);
}
