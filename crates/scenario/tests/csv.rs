//! CSV-replay obstacles (`[[obstacle]] csv = "FILE"`): the shipped example
//! loads and replays; bad files are refused with an error naming the
//! experiment file, the obstacle key, the CSV file, the line and what was
//! expected.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use horizon_arm::Point;
use horizon_scenario::{load, precheck, LoadError};

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().expect("repo root")
}

fn temp_dir(tag: &str) -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    let d = std::env::temp_dir().join(format!(
        "horizon-csv-{}-{}-{tag}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// An experiment in `dir` whose second obstacle replays `csv` (written to
/// `track.csv` unless `None`), with `extra` lines in that obstacle's table.
fn experiment(dir: &Path, csv: Option<&str>, extra: &str) -> PathBuf {
    if let Some(text) = csv {
        std::fs::write(dir.join("track.csv"), text).unwrap();
    }
    let arm = repo_root().join("data/arms/two-link.toml");
    let toml = format!(
        r#"name = "csv test"
arm = "{}"

[task]
duration = 2.0
start = {{ q = [0.0, 1.0471976] }}
goal = {{ q = [0.7853982, 0.7853982] }}

[[obstacle]]
at = [-0.9, -0.9]

[[obstacle]]
csv = "track.csv"
{extra}

[rhc]
prediction = 0.6
control = 0.3
nodes = 16

[run]
duration = 3.0
"#,
        arm.display()
    );
    let p = dir.join("exp.toml");
    std::fs::write(&p, toml).unwrap();
    p
}

/// The error's text, after checking it is about `obstacle[1].csv` of `file`.
fn csv_error(file: &Path, e: LoadError) -> String {
    let text = e.to_string();
    assert_eq!(e.file(), file, "{text}");
    assert_eq!(e.key(), Some("obstacle[1].csv"), "{text}");
    assert!(text.starts_with(&format!("{}: obstacle[1].csv: ", file.display())), "{text}");
    text
}

#[test]
fn shipped_csv_experiment_loads_and_replays_the_track() {
    let file = repo_root().join("data/experiments/csv-replay.toml");
    let s = load(&file).unwrap_or_else(|e| panic!("{e}"));
    assert!(precheck(&s).is_ok(), "{:?}", precheck(&s));
    let o = &s.obstacles[0];
    assert_eq!(o.radius, 0.02);
    assert_eq!(o.path.len(), 31);
    assert_eq!(o.position(0.0), Point::new(0.47, 0.35));
    assert_eq!(o.position(3.0), Point::new(0.47, -0.6));
    assert_eq!(o.position(100.0), Point::new(0.47, -0.6), "holds the last row");
}

#[test]
fn good_file_is_interpolated_linearly_and_held_after_the_end() {
    let dir = temp_dir("good");
    let file = experiment(
        &dir,
        Some("# recorded\nt,x,y,radius\n0.5,0.4,0.2,0.03\n1.5,0.6,0.0,0.03\n\n2.5,0.6,0.4,0.03\n"),
        "",
    );
    let s = load(&file).unwrap_or_else(|e| panic!("{e}"));
    let o = &s.obstacles[1];
    assert_eq!(o.radius, 0.03, "the radius column");
    assert_eq!(o.position(0.0), Point::new(0.4, 0.2), "before the first row: the first row");
    assert_eq!(o.position(0.5), Point::new(0.4, 0.2));
    let mid = o.position(1.0);
    assert!((mid - Point::new(0.5, 0.1)).norm() < 1e-12, "{mid:?}");
    let mid = o.position(2.25);
    assert!((mid - Point::new(0.6, 0.3)).norm() < 1e-12, "{mid:?}");
    assert_eq!(o.position(2.5), Point::new(0.6, 0.4));
    assert_eq!(o.position(9.0), Point::new(0.6, 0.4), "held after the last row");
    // Without a radius column the obstacle's radius key applies.
    let file = experiment(&dir, Some("t,x,y\n0,0.4,0.2\n"), "radius = 0.05");
    let s = load(&file).unwrap();
    assert_eq!(s.obstacles[1].radius, 0.05);
    assert_eq!(s.obstacles[1].position(3.0), Point::new(0.4, 0.2));
}

#[test]
fn bad_header_is_refused_with_file_key_csv_and_line() {
    let dir = temp_dir("header");
    for (csv, what) in [
        ("0,0.4,0.2\n1,0.5,0.2\n", "got `0,0.4,0.2`"),
        ("t,x\n0,0.4\n", "got `t,x`"),
        ("t,x,y,speed\n0,0.4,0.2,1\n", "got `t,x,y,speed`"),
        ("", "empty file"),
    ] {
        let file = experiment(&dir, Some(csv), "");
        let text = csv_error(&file, load(&file).unwrap_err());
        let track = dir.join("track.csv").display().to_string();
        assert!(text.contains(&format!("{track} line 1: expected a header line")), "{text}");
        assert!(text.contains(what), "{what:?} in {text}");
    }
}

#[test]
fn non_monotonic_time_is_refused_with_its_line() {
    let dir = temp_dir("time");
    let file = experiment(&dir, Some("t,x,y\n0.0,0.4,0.2\n0.5,0.5,0.2\n# a comment\n0.5,0.6,0.2\n"), "");
    let text = csv_error(&file, load(&file).unwrap_err());
    assert!(text.contains("track.csv line 5: expected t strictly increasing, got t = 0.5 after t = 0.5"), "{text}");
    let file = experiment(&dir, Some("t,x,y\n1.0,0.4,0.2\n0.5,0.5,0.2\n"), "");
    let text = csv_error(&file, load(&file).unwrap_err());
    assert!(text.contains("line 3: expected t strictly increasing"), "{text}");
}

#[test]
fn missing_file_is_refused_naming_the_resolved_path() {
    let dir = temp_dir("missing");
    let file = experiment(&dir, None, "");
    let text = csv_error(&file, load(&file).unwrap_err());
    assert!(text.contains(&format!("{} cannot be read", dir.join("track.csv").display())), "{text}");
    assert!(text.contains("expected a readable CSV file"), "{text}");
}

#[test]
fn bad_rows_and_conflicting_keys_are_refused() {
    let dir = temp_dir("rows");
    for (csv, extra, what) in [
        ("t,x,y\n0,0.4,abc\n", "", "line 2: expected a finite number in column `y`, got `abc`"),
        ("t,x,y\n0,0.4\n", "", "line 2: expected 3 comma-separated numbers"),
        ("t,x,y\n", "", "line 1: expected at least one row"),
        ("t,x,y,radius\n0,0.4,0.2,0.01\n1,0.4,0.2,0.02\n", "", "line 3: expected the same radius on every row"),
        ("t,x,y,radius\n0,0.4,0.2,0.01\n", "radius = 0.01", "not both"),
    ] {
        let file = experiment(&dir, Some(csv), extra);
        let text = csv_error(&file, load(&file).unwrap_err());
        assert!(text.contains(what), "{what:?} in {text}");
    }
    // `csv` with `at` or `path`: keyed on the conflicting key.
    let file = experiment(&dir, Some("t,x,y\n0,0.4,0.2\n"), "at = [0.4, 0.2]");
    let e = load(&file).unwrap_err();
    assert_eq!(e.key(), Some("obstacle[1].at"), "{e}");
    let file = experiment(&dir, Some("t,x,y\n0,0.4,0.2\n"), "path = [[1.0, 0.4, 0.2]]");
    assert_eq!(load(&file).unwrap_err().key(), Some("obstacle[1].path"));
}

#[test]
fn an_obstacle_without_at_or_csv_is_refused() {
    let dir = temp_dir("noat");
    let file = experiment(&dir, Some("t,x,y\n0,0.4,0.2\n"), "");
    let text = std::fs::read_to_string(&file).unwrap().replace("csv = \"track.csv\"", "radius = 0.1");
    std::fs::write(&file, text).unwrap();
    let e = load(&file).unwrap_err();
    assert_eq!(e.key(), Some("obstacle[1].at"), "{e}");
    assert!(e.to_string().contains("missing"), "{e}");
}
