//! Input limits (issue 13, `horizon_scenario::limits`, `docs/limits.md`):
//! every bound is refused at load with the file, the key and the bound in
//! the message; input files must be regular files under a size cap (a FIFO,
//! a device or a directory is refused at once); loading and pre-checking a
//! long track is fast (O(N log N)); numbers in messages are short.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use horizon_scenario::limits::*;
use horizon_scenario::{load, load_arm, precheck, sniff, LoadError};

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().expect("repo root")
}

fn two_link() -> PathBuf {
    repo_root().join("data/arms/two-link.toml")
}

fn temp_dir(tag: &str) -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    let d = std::env::temp_dir().join(format!(
        "horizon-limits-{}-{}-{tag}",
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

/// A good experiment: `{ARM}` is the arm path; one static obstacle.
const GOOD: &str = r#"name = "limits"
arm = '{ARM}'

[task]
duration = 2.0
start = { q = [0.0, 1.0471976] }
goal = { q = [0.7853982, 0.7853982] }

[[obstacle]]
at = [0.43, 0.0]
radius = 0.0

[solver]
method = "trapezoidal"
nodes = 12
tolerance = 1e-6

[rhc]
prediction = 0.6
control = 0.3
nodes = 16

[run]
duration = 6.0
"#;

fn good() -> String {
    GOOD.replace("{ARM}", &two_link().display().to_string())
}

fn edit(text: &str, from: &str, to: &str) -> String {
    assert_eq!(text.matches(from).count(), 1, "edit target {from:?} must occur once");
    text.replace(from, to)
}

/// Loads `text` (as `name` in a fresh directory) and returns the error's
/// message, checking it names the file and `key` and contains every `parts`.
fn refused(tag: &str, text: &str, key: &str, parts: &[&str]) -> String {
    let dir = temp_dir(tag);
    let f = write(&dir, "exp.toml", text);
    let e = match load(&f) {
        Ok(_) => panic!("{tag}: accepted"),
        Err(e) => e,
    };
    let msg = e.to_string();
    assert!(msg.contains(&f.display().to_string()), "{tag}: names the file: {msg}");
    assert!(msg.contains(&format!(": {key}: ")), "{tag}: names the key {key}: {msg}");
    assert_eq!(e.key(), Some(key), "{tag}: key() of {msg}");
    for p in parts {
        assert!(msg.contains(p), "{tag}: {p:?} in {msg}");
    }
    assert!(msg.len() < 400, "{tag}: a short message: {msg}");
    msg
}

#[test]
fn the_template_loads_and_passes() {
    let dir = temp_dir("good");
    let s = load(write(&dir, "exp.toml", &good())).unwrap();
    precheck(&s).unwrap();
}

#[test]
fn solver_bounds() {
    let g = good();
    let nodes = |v: &str| edit(&g, "nodes = 12", &format!("nodes = {v}"));
    refused("nodes-big", &nodes("5001"), "solver.nodes", &["<= 5000", "got 5001"]);
    refused("nodes-max", &nodes("9223372036854775807"), "solver.nodes", &["<= 5000"]);
    refused("nodes-neg", &nodes("-3"), "solver.nodes", &["expected a whole number >= 2 and <= 5000", "-3"]);
    refused("nodes-float", &nodes("1e300"), "solver.nodes", &[">= 2 and <= 5000", "got floating point `1e300`"]);
    let lgl = edit(&g, "method = \"trapezoidal\"", "method = \"lgl\"");
    refused("nodes-lgl", &edit(&lgl, "nodes = 12", "nodes = 201"), "solver.nodes", &["<= 200", "lgl", "got 201"]);
    let dir = temp_dir("lgl-ok");
    load(write(&dir, "exp.toml", &edit(&lgl, "nodes = 12", "nodes = 200"))).unwrap();
    let dir = temp_dir("nodes-ok");
    load(write(&dir, "exp.toml", &nodes("5000"))).unwrap();

    let with = |extra: &str| edit(&g, "tolerance = 1e-6", &format!("tolerance = 1e-6\n{extra}"));
    refused("cp-big", &with("clearance_points = 33"), "solver.clearance_points", &["<= 32", "got 33"]);
    refused("cp-huge", &with("clearance_points = 1000000000"), "solver.clearance_points", &["<= 32"]);
    refused(
        "cp-total",
        &edit(&with("clearance_points = 30"), "nodes = 12", "nodes = 4000"),
        "solver.clearance_points",
        &["at most 100000 check points", "3999 × 30"],
    );
    refused("iter-big", &with("max_iterations = 10001"), "solver.max_iterations", &["<= 10000", "got 10001"]);
    refused("iter-zero", &with("max_iterations = 0"), "solver.max_iterations", &[">= 1 and <= 10000"]);
    let tol = |v: &str| edit(&g, "tolerance = 1e-6", &format!("tolerance = {v}"));
    refused("tol-tiny", &tol("1e-300"), "solver.tolerance", &[">= 1e-12 and <= 0.1", "got 1e-300"]);
    refused("tol-13", &tol("1e-13"), "solver.tolerance", &[">= 1e-12"]);
    refused("tol-big", &tol("0.5"), "solver.tolerance", &["<= 0.1", "got 0.5"]);
    refused("tol-neg", &tol("-1"), "solver.tolerance", &[">= 1e-12"]);
    let dir = temp_dir("tol-ok");
    load(write(&dir, "exp.toml", &tol("1e-12"))).unwrap();
}

#[test]
fn rhc_task_and_run_bounds() {
    let g = good();
    refused("rhc-nodes", &edit(&g, "nodes = 16", "nodes = 129"), "rhc.nodes", &["<= 128", "got 129"]);
    refused("rhc-nodes-huge", &edit(&g, "nodes = 16", "nodes = 10000000"), "rhc.nodes", &["<= 128"]);
    refused("rhc-nodes-neg", &edit(&g, "nodes = 16", "nodes = -1"), "rhc.nodes", &[">= 2 and <= 128"]);
    refused("pred", &edit(&g, "prediction = 0.6", "prediction = 1e6"), "rhc.prediction", &["<= 10 s", "got 1e6"]);
    refused(
        "ctrl",
        &edit(&edit(&g, "prediction = 0.6", "prediction = 10"), "control = 0.3", "control = 11"),
        "rhc.control",
        &["<= 10 s"],
    );
    let dir = temp_dir("rhc-ok");
    load(write(&dir, "exp.toml", &edit(&edit(&g, "prediction = 0.6", "prediction = 10"), "nodes = 16", "nodes = 128")))
        .unwrap();

    refused(
        "task-dur",
        &edit(&g, "duration = 2.0", "duration = 601"),
        "task.duration",
        &["> 0 and <= 600 s", "got 601"],
    );
    let m = refused("task-dur-huge", &edit(&g, "duration = 2.0", "duration = 1e300"), "task.duration", &["got 1e300"]);
    assert!(m.len() < 200, "{m}");
    refused("run-dur", &edit(&g, "duration = 6.0", "duration = 1e9"), "run.duration", &["<= 86400 s", "got 1e9"]);
    refused("run-dur-1", &edit(&g, "duration = 6.0", "duration = 86401"), "run.duration", &["<= 86400 s"]);
    let dir = temp_dir("run-ok");
    load(write(
        &dir,
        "exp.toml",
        &edit(&edit(&g, "duration = 6.0", "duration = 86400"), "duration = 2.0", "duration = 600"),
    ))
    .unwrap();
}

#[test]
fn obstacle_bounds() {
    let g = good();
    let obstacle = "[[obstacle]]\nat = [0.43, 0.0]\nradius = 0.0\n";
    let seventeen = edit(&g, obstacle, &"[[obstacle]]\nat = [2.0, 2.0]\n".repeat(17));
    refused("count", &seventeen, "obstacle[16]", &["at most 16 [[obstacle]] tables", "got 17"]);
    let sixteen = edit(&g, obstacle, &"[[obstacle]]\nat = [2.0, 2.0]\n".repeat(16));
    let dir = temp_dir("count-ok");
    load(write(&dir, "exp.toml", &sixteen)).unwrap();

    let with = |o: &str| edit(&g, obstacle, &format!("[[obstacle]]\n{o}\n"));
    refused("radius", &with("at = [0.43, 0.0]\nradius = 101"), "obstacle[0].radius", &[">= 0 and <= 100 m", "got 101"]);
    refused("at", &with("at = [1e300, 0.0]"), "obstacle[0].at[0]", &["<= 1000 m", "got 1e300"]);
    refused(
        "path-t",
        &with("at = [2.0, 0.0]\npath = [[1e6, 2.0, 0.0]]"),
        "obstacle[0].path[0]",
        &["t <= 100000 s", "got 1e6"],
    );
    refused(
        "path-x",
        &with("at = [2.0, 0.0]\npath = [[1.0, 2000.0, 0.0]]"),
        "obstacle[0].path[0]",
        &["within ±1000 m"],
    );

    // A circle of period 1e-9 s would be 10 TB of segments.
    let circle = |c: &str| with(&format!("circle = {{ {c} }}"));
    refused(
        "period",
        &circle("center = [2.0, 0.0], orbit = 0.1, period = 1e-9"),
        "obstacle[0].circle.period",
        &["at most 100000 segments (64 per turn)", "period >= 0.00448 s", "got period = 1e-9 s"],
    );
    refused(
        "until",
        &circle("center = [2.0, 0.0], orbit = 0.1, period = 1.0, until = 1e6"),
        "obstacle[0].circle.until",
        &["<= 100000 s", "got 1e6"],
    );
    refused(
        "orbit",
        &circle("center = [2.0, 0.0], orbit = 1e300, period = 1.0"),
        "obstacle[0].circle.orbit",
        &["<= 100 m"],
    );
    refused(
        "center",
        &circle("center = [2e3, 0.0], orbit = 0.1, period = 1.0"),
        "obstacle[0].circle.center[0]",
        &["<= 1000 m"],
    );
    let walk = |w: &str| with(&format!("at = [2.0, 0.0]\nwalk = {{ {w} }}"));
    refused(
        "walk-every",
        &walk("seed = 1, step = 0.01, every = 1e-9"),
        "obstacle[0].walk.every",
        &["at most 100000 knots"],
    );
    refused("walk-until", &walk("seed = 1, step = 0.01, until = 1e300"), "obstacle[0].walk.until", &["<= 100000 s"]);
    refused("walk-step", &walk("seed = 1, step = 1e300"), "obstacle[0].walk.step", &["<= 100 m"]);
    // The default `until` follows run.duration: a day-long run with a fast circle
    // is refused naming the period (and how to fix it).
    refused(
        "period-run",
        &edit(&circle("center = [2.0, 0.0], orbit = 0.1, period = 1.0"), "duration = 6.0", "duration = 86400"),
        "obstacle[0].circle.period",
        &["at most 100000 segments", "or a shorter `until`"],
    );
}

#[test]
fn waypoint_and_track_point_bounds() {
    let g = good();
    let obstacle = "[[obstacle]]\nat = [0.43, 0.0]\nradius = 0.0\n";
    let dir = temp_dir("waypoints");
    // One too many waypoints.
    let mut path = String::with_capacity(16 * (MAX_WAYPOINTS + 1));
    for k in 0..=MAX_WAYPOINTS {
        path.push_str(&format!("[{},2,0],", k + 1));
    }
    let text = edit(&g, obstacle, &format!("[[obstacle]]\nat = [2.0, 0.0]\npath = [{path}]\n"));
    let f = write(&dir, "exp.toml", &text);
    let msg = load(&f).unwrap_err().to_string();
    assert!(msg.contains(": obstacle[0].path: expected at most 600000 waypoints, got 600001"), "{msg}");

    // A CSV with one row too many.
    let mut csv = String::from("t,x,y\n");
    for k in 0..=MAX_WAYPOINTS {
        csv.push_str(&format!("{},2,0\n", k as f64 * 1e-3));
    }
    write(&dir, "long.csv", &csv);
    let text = edit(&g, obstacle, "[[obstacle]]\ncsv = \"long.csv\"\n");
    let f = write(&dir, "csv.toml", &text);
    let msg = load(&f).unwrap_err().to_string();
    assert!(msg.contains(": obstacle[0].csv: ") && msg.contains("expected at most 600000 rows"), "{msg}");

    // Four tracks of 550 000 rows: over the 2 000 000 points of all obstacles.
    let mut csv = String::from("t,x,y\n");
    for k in 0..550_000 {
        csv.push_str(&format!("{},2,0\n", k as f64 * 1e-3));
    }
    write(&dir, "t.csv", &csv);
    let text = edit(&g, obstacle, &"[[obstacle]]\ncsv = \"t.csv\"\n".repeat(4));
    let f = write(&dir, "four.toml", &text);
    let msg = load(&f).unwrap_err().to_string();
    assert!(msg.contains(": obstacle[3].csv: expected at most 2000000 track points over all obstacles"), "{msg}");

    // CSV values.
    for (rows, part) in [
        ("0,2,0\n1e6,2,0\n", "line 3: expected a time t <= 100000 s, got t = 1e6"),
        ("0,2,0\n1,2e300,0\n", "line 3: expected a position x, y within ±1000 m, got x = 2e300"),
    ] {
        write(&dir, "bad.csv", &format!("t,x,y\n{rows}"));
        let f = write(&dir, "bad.toml", &edit(&g, obstacle, "[[obstacle]]\ncsv = \"bad.csv\"\n"));
        let msg = load(&f).unwrap_err().to_string();
        assert!(msg.contains(": obstacle[0].csv: ") && msg.contains(part), "{part:?} in {msg}");
    }
    write(&dir, "bad.csv", "t,x,y,radius\n0,2,0,1e3\n");
    let f = write(&dir, "bad.toml", &edit(&g, obstacle, "[[obstacle]]\ncsv = \"bad.csv\"\n"));
    let msg = load(&f).unwrap_err().to_string();
    assert!(msg.contains("expected a radius >= 0 and <= 100 m, got 1000"), "{msg}");
}

/// Arm file text with `from` replaced by `to` in the second link.
fn arm_edit(from: &str, to: &str) -> String {
    let base = std::fs::read_to_string(two_link()).unwrap();
    let at = base.rfind(from).unwrap_or_else(|| panic!("{from}"));
    format!("{}{}{}", &base[..at], to, &base[at + from.len()..])
}

#[test]
fn arm_bounds() {
    let dir = temp_dir("arm");
    let cases: &[(&str, &str, &str, &[&str])] = &[
        ("length = 0.21", "length = 1e300", "link[1].length", &["> 0 and <= 10 m", "got 1e300"]),
        ("length = 0.21", "length = 11", "link[1].length", &["<= 10 m"]),
        ("mass = 3.529", "mass = 1001", "link[1].mass", &["> 0 and <= 1000 kg", "got 1001"]),
        ("inertia = 0.0206", "inertia = 1e5", "link[1].inertia", &["<= 10000 kg m^2", "got 100000"]),
        ("com = 0.046", "com = 5", "link[1].com", &[">= 0 and <= the link's length (0.21 m)", "got 5"]),
        ("com = 0.046", "com = -0.01", "link[1].com", &[">= 0 and <= the link's length"]),
        ("a = 0.1736519507520719", "a = 1e300", "link[1].ellipse.a", &["<= 10 m"]),
        ("b = 0.0641708656634769", "b = 20", "link[1].ellipse.b", &["<= 10 m"]),
        ("center = 0.083545", "center = -1e3", "link[1].ellipse.center", &[">= -10 and <= 10 m"]),
        ("qd = [-10.0, 10.0]", "qd = [-inf, inf]", "link[1].qd", &["finite limits", "<= 1000 rad/s"]),
        ("qd = [-10.0, 10.0]", "qd = [-1e4, 1e4]", "link[1].qd", &["-1000 <= lo <= hi <= 1000 rad/s"]),
        ("qd = [-10.0, 10.0]", "qd = [10.0, -10.0]", "link[1].qd", &["lo <= hi"]),
        ("tau = [-6.0, 6.0]", "tau = [-inf, 6.0]", "link[1].tau", &["finite limits", "<= 100000 N m"]),
        ("tau = [-6.0, 6.0]", "tau = [-1e6, 1e6]", "link[1].tau", &["-100000 <= lo"]),
        ("gravity = 0.0", "gravity = 1000", "gravity", &[">= -100 and <= 100 m/s^2", "got 1000"]),
        ("gravity = 0.0", "gravity = -1e300", "gravity", &["got -1e300"]),
    ];
    for (i, (from, to, key, parts)) in cases.iter().enumerate() {
        let f = write(&dir, &format!("arm{i}.toml"), &arm_edit(from, to));
        let msg = load_arm(&f).unwrap_err().to_string();
        assert!(msg.contains(&format!("{}: {key}: ", f.display())), "case {i}: key {key}: {msg}");
        for p in *parts {
            assert!(msg.contains(p), "case {i}: {p:?} in {msg}");
        }
        assert!(msg.len() < 300, "case {i}: short: {msg}");
    }
    // Continuous joints keep unbounded position limits.
    let f = write(&dir, "continuous.toml", &arm_edit("q = [-3.1416, 3.1416]", "q = [-inf, inf]"));
    load_arm(&f).unwrap();
}

#[test]
fn messages_name_duplicate_keys_and_give_the_real_rule() {
    let g = good();
    let dir = temp_dir("dup");
    let f = write(&dir, "exp.toml", &edit(&g, "nodes = 12", "nodes = 12\nnodes = 13"));
    let msg = load(&f).unwrap_err().to_string();
    assert!(msg.contains("duplicate key `nodes`"), "{msg}");
    assert!(msg.contains(&f.display().to_string()), "{msg}");
    let f = write(&dir, "exp2.toml", &edit(&g, "duration = 6.0", "duration = 6.0\nduration = 7.0"));
    let msg = load(&f).unwrap_err().to_string();
    assert!(msg.contains("duplicate key `duration`"), "{msg}");
    for (tag, text, part) in [
        ("dup-table", edit(&g, "[run]\n", "[solver]\n[run]\n"), "duplicate key `solver`"),
        (
            "dup-inline",
            edit(&g, "start = { q = [0.0, 1.0471976] }", "start = { q = [0.0, 1.0471976], q = [0.0, 0.0] }"),
            "duplicate key `q`",
        ),
    ] {
        let f = write(&dir, &format!("{tag}.toml"), &text);
        let msg = load(&f).unwrap_err().to_string();
        assert!(msg.contains(part), "{tag}: {part:?} in {msg}");
    }
    // A type error on a bounded key states the key's rule.
    let msg = refused(
        "dur-type",
        &edit(&g, "duration = 2.0", "duration = \"two\""),
        "task.duration",
        &["expected a number > 0 and <= 600 s"],
    );
    assert!(msg.contains("string"), "{msg}");
}

#[test]
fn short_numbers() {
    assert_eq!(num(1e300), "1e300");
    assert_eq!(num(-2.5e-9), "-2.5e-9");
    assert_eq!(num(0.32), "0.32");
    assert_eq!(num(600.0), "600");
    assert_eq!(num(86400.0), "86400");
    assert_eq!(num(0.0), "0");
    assert_eq!(num(f64::INFINITY), "inf");
}

// ------------------------------------------------------------ input files

/// Runs `f` on another thread; fails (instead of hanging) if it takes more than 10 s.
fn within_10_s<T: Send + 'static>(what: &str, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(Duration::from_secs(10)).unwrap_or_else(|_| panic!("{what}: no answer within 10 s (blocked?)"))
}

/// A scenario in `dir` whose arm is `arm` and whose one obstacle replays `csv`.
fn scenario_with(dir: &Path, arm: &Path, csv: Option<&Path>) -> PathBuf {
    let mut text = good().replace(&two_link().display().to_string(), &arm.display().to_string());
    if let Some(c) = csv {
        text = edit(&text, "at = [0.43, 0.0]\nradius = 0.0\n", &format!("csv = '{}'\n", c.display()));
    }
    write(dir, "scen.toml", &text)
}

/// `path` refused quickly as scenario, arm file (from a scenario and on its
/// own) and CSV track, each message containing `part`.
fn refused_everywhere(what: &str, path: &Path, part: &'static str) {
    let dir = temp_dir("inputs");
    let p = path.to_path_buf();
    let t0 = Instant::now();
    let msg = within_10_s(what, {
        let p = p.clone();
        move || load(&p).unwrap_err().to_string()
    });
    assert!(
        msg.starts_with(&format!("{}: cannot read the file: ", p.display())) && msg.contains(part),
        "{what} as scenario: {msg}"
    );
    assert!(within_10_s(what, {
        let p = p.clone();
        move || sniff(&p).is_none()
    }));
    let msg = within_10_s(what, {
        let p = p.clone();
        move || load_arm(&p).unwrap_err().to_string()
    });
    assert!(msg.contains(part), "{what} as arm file: {msg}");
    let scen = scenario_with(&dir, &p, None);
    let msg = within_10_s(what, move || load(&scen).unwrap_err().to_string());
    assert!(msg.contains(": arm: ") && msg.contains(part), "{what} as the scenario's arm: {msg}");
    let scen = scenario_with(&dir, &two_link(), Some(&p));
    let (msg, key) = within_10_s(what, move || {
        let e = load(&scen).unwrap_err();
        (e.to_string(), e.key().map(str::to_string))
    });
    assert_eq!(key.as_deref(), Some("obstacle[0].csv"), "{msg}");
    assert!(msg.contains(&p.display().to_string()) && msg.contains(part), "{what} as CSV: {msg}");
    assert!(t0.elapsed() < Duration::from_secs(5), "{what}: at once, took {:?}", t0.elapsed());
}

#[test]
fn a_directory_is_refused() {
    let dir = temp_dir("a-dir");
    refused_everywhere("a directory", &dir, "expected a regular file, got a directory");
}

#[test]
fn dev_zero_is_refused() {
    let p = Path::new("/dev/zero");
    if !p.exists() {
        eprintln!("SKIPPED: /dev/zero does not exist here");
        return;
    }
    refused_everywhere("/dev/zero", p, "expected a regular file, got a character device");
}

#[test]
fn a_fifo_is_refused_without_blocking() {
    let dir = temp_dir("fifo");
    let fifo = dir.join("pipe.toml");
    match std::process::Command::new("mkfifo").arg(&fifo).status() {
        Ok(s) if s.success() => {}
        other => {
            eprintln!("SKIPPED: a_fifo_is_refused_without_blocking: mkfifo failed or is missing ({other:?})");
            return;
        }
    }
    refused_everywhere("a FIFO", &fifo, "expected a regular file, got a FIFO (named pipe)");
}

#[test]
fn oversized_files_are_refused_before_reading() {
    let dir = temp_dir("big");
    // Sparse files: the size is refused from the metadata, nothing is read.
    let big_toml = dir.join("big.toml");
    std::fs::File::create(&big_toml).unwrap().set_len(MAX_TOML_BYTES + 1).unwrap();
    let t0 = Instant::now();
    let msg = load(&big_toml).unwrap_err().to_string();
    assert!(msg.contains("expected a file of at most 32 MiB (33554432 bytes), got 33554433 bytes"), "{msg}");
    let msg = load_arm(&big_toml).unwrap_err().to_string();
    assert!(msg.contains("at most 32 MiB"), "{msg}");
    assert!(sniff(&big_toml).is_none());
    let big_csv = dir.join("big.csv");
    std::fs::File::create(&big_csv).unwrap().set_len(MAX_CSV_BYTES + 1).unwrap();
    let scen = scenario_with(&dir, &two_link(), Some(&big_csv));
    let e = load(&scen).unwrap_err();
    assert_eq!(e.key(), Some("obstacle[0].csv"));
    assert!(e.to_string().contains("expected a file of at most 64 MiB"), "{e}");
    assert!(t0.elapsed() < Duration::from_secs(2), "took {:?}", t0.elapsed());
}

// ------------------------------------------------------------ speed

#[test]
fn a_320k_row_csv_loads_and_prechecks_fast() {
    let dir = temp_dir("csv-fast");
    let mut csv = String::from("t,x,y\n");
    for k in 0..320_000 {
        let t = k as f64 * 1e-3;
        csv.push_str(&format!("{t},{},{}\n", 1.0 + 0.5 * (t * 0.1).sin(), 0.5 * (t * 0.1).cos()));
    }
    let csv_file = write(&dir, "track.csv", &csv);
    let scen = scenario_with(&dir, &two_link(), Some(&csv_file));
    let t0 = Instant::now();
    let s = load(&scen).unwrap();
    let loaded = t0.elapsed();
    precheck(&s).unwrap();
    let total = t0.elapsed();
    eprintln!("320 000-row CSV: load {loaded:?}, load + pre-check {total:?}");
    assert_eq!(s.obstacles[0].path.len(), 320_000);
    assert!(total < Duration::from_secs(10), "{total:?}");
}

#[test]
fn a_500k_waypoint_path_loads_and_prechecks_fast() {
    let dir = temp_dir("path-fast");
    let mut path = String::with_capacity(30 * 500_000);
    for k in 0..500_000 {
        path.push_str(&format!("[{},1.5,{}],", (k + 1) as f64 * 1e-3, (k % 100) as f64 * 1e-3));
    }
    let text = edit(&good(), "at = [0.43, 0.0]\nradius = 0.0\n", &format!("at = [1.5, 0.0]\npath = [{path}]\n"));
    let f = write(&dir, "exp.toml", &text);
    let t0 = Instant::now();
    let s = load(&f).unwrap();
    let loaded = t0.elapsed();
    precheck(&s).unwrap();
    let total = t0.elapsed();
    eprintln!("500 000-waypoint path: load {loaded:?}, load + pre-check {total:?}");
    assert_eq!(s.obstacles[0].path.len(), 500_000);
    // Position lookups are binary searches: a million of them are instant.
    let t1 = Instant::now();
    let mut acc = 0.0;
    for k in 0..1_000_000 {
        acc += s.obstacles[0].position(k as f64 * 5e-4).y;
    }
    assert!(acc.is_finite());
    eprintln!("1e6 position lookups: {:?}", t1.elapsed());
    assert!(total < Duration::from_secs(10), "{total:?}");
    assert!(t1.elapsed() < Duration::from_secs(5), "{:?}", t1.elapsed());
}

#[test]
fn position_matches_a_linear_scan() {
    use horizon_arm::Point;
    use horizon_scenario::MovingObstacle;
    let o = MovingObstacle {
        at: Point::new(0.0, 0.0),
        radius: 0.1,
        path: vec![
            (0.0, Point::new(1.0, 0.0)),
            (1.0, Point::new(1.0, 1.0)),
            (2.5, Point::new(-1.0, 1.0)),
            (4.0, Point::new(0.0, 0.0)),
        ],
    };
    // The previous implementation, verbatim.
    let scan = |t: f64| {
        let mut t_prev = 0.0;
        let mut p_prev = o.at;
        for &(tk, pk) in &o.path {
            if t < tk {
                if tk <= t_prev {
                    return pk;
                }
                let s = ((t - t_prev) / (tk - t_prev)).clamp(0.0, 1.0);
                return p_prev + (pk - p_prev) * s;
            }
            t_prev = tk;
            p_prev = pk;
        }
        p_prev
    };
    for k in -10..60 {
        let t = k as f64 * 0.1;
        assert_eq!(o.position(t), scan(t), "t = {t}");
    }
    for t in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.0, 1.0, 2.5, 4.0] {
        let (a, b) = (o.position(t), scan(t));
        assert!(a == b || (a.x.is_nan() && b.x.is_nan()), "t = {t}: {a} vs {b}");
    }
    let empty = MovingObstacle { at: Point::new(0.3, 0.2), radius: 0.0, path: vec![] };
    assert_eq!(empty.position(5.0), Point::new(0.3, 0.2));
}

#[test]
fn errors_are_load_errors() {
    // Input problems of the top-level file are `Read` errors (the CLI's exit 2).
    let e = load("/dev/null/x.toml").unwrap_err();
    assert!(matches!(e, LoadError::Read { .. }), "{e}");
}

#[test]
fn echoed_input_is_clipped() {
    let g = good();
    let long = "x".repeat(1_000_000);
    for (tag, text, key) in [
        ("method", edit(&g, "method = \"trapezoidal\"", &format!("method = \"{long}\"")), "solver.method"),
        ("type", edit(&g, "duration = 2.0", &format!("duration = \"{long}\"")), "task.duration"),
    ] {
        let msg = refused(tag, &text, key, &["…"]);
        assert!(msg.len() < 400, "{tag}: {}", msg.len());
    }
    let dir = temp_dir("csv-clip");
    write(&dir, "wide.csv", &format!("t,x,y\n0,2,{long}\n"));
    let f = write(&dir, "exp.toml", &edit(&g, "at = [0.43, 0.0]\nradius = 0.0\n", "csv = \"wide.csv\"\n"));
    let msg = load(&f).unwrap_err().to_string();
    assert!(
        msg.contains("expected a finite number in column `y`") && msg.len() < 400,
        "{}",
        &msg[..msg.len().min(500)]
    );
}
