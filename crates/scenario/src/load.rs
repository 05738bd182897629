//! Loading scenario, experiment and arm files (TOML, DESIGN.md §5).
//!
//! Two stages: serde (with `serde_path_to_error`, so type errors carry the
//! key path) into the raw structs of `raw.rs`, then semantic validation into
//! the types of [`crate::task`]. Nothing here panics on any input.

use std::path::{Path, PathBuf};

use horizon_arm::{Arm, ArmError, ArmState, Ellipse, Joints, Limits, Link, Point, MAX_LINKS};
use serde::de::DeserializeOwned;

use crate::error::{clip, line_column, reword_serde_message, LoadError};
use crate::input::read_text;
use crate::limits::{self, num};
use crate::raw::*;
use crate::task::*;

/// A loaded scenario with what the file said about its arm.
#[derive(Clone, Debug)]
pub struct Loaded {
    /// The validated scenario.
    pub scenario: Scenario,
    /// The arm's `name` (or a stand-in if the file gives none).
    pub arm_name: String,
    /// The arm file, when `arm` is a path (`None` for an inline `[arm]`).
    pub arm_file: Option<PathBuf>,
}

/// What a TOML file is, judging by its top-level keys.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FileKind {
    /// Has `[task]` but no `[rhc]`/`[run]`.
    Scenario,
    /// Has `[task]` and `[rhc]` or `[run]`.
    Experiment,
    /// Has `[[link]]` and no `[task]`.
    Arm,
}

/// Loads a scenario or experiment file (an experiment is a scenario with
/// `[rhc]` and `[run]`). The arm path is relative to the file.
pub fn load(path: impl AsRef<Path>) -> Result<Scenario, LoadError> {
    load_full(path).map(|l| l.scenario)
}

/// [`load`], also returning the arm's name and file.
pub fn load_full(path: impl AsRef<Path>) -> Result<Loaded, LoadError> {
    let file = path.as_ref();
    let text = read(file)?;
    load_str_full(&text, file)
}

/// Loads a scenario from text; `file` is used for messages and to resolve a
/// relative arm path.
pub fn load_str(text: &str, file: impl AsRef<Path>) -> Result<Scenario, LoadError> {
    load_str_full(text, file.as_ref()).map(|l| l.scenario)
}

/// Loads an arm file.
pub fn load_arm(path: impl AsRef<Path>) -> Result<Arm, LoadError> {
    load_arm_named(path).map(|(_, arm)| arm)
}

/// Loads an arm file, returning its `name` too.
pub fn load_arm_named(path: impl AsRef<Path>) -> Result<(String, Arm), LoadError> {
    let file = path.as_ref();
    let text = read(file)?;
    let raw: RawArm = parse(&text, file)?;
    build_arm(file, "", raw, file)
}

/// Guesses what a file is from its top-level keys (`None`: unreadable —
/// not a regular file, larger than [`limits::MAX_TOML_BYTES`] — or not TOML).
pub fn sniff(path: impl AsRef<Path>) -> Option<FileKind> {
    let text = read_text(path.as_ref(), limits::MAX_TOML_BYTES).ok()?;
    let table: toml::Table = text.parse().ok()?;
    if table.contains_key("task") {
        if table.contains_key("rhc") || table.contains_key("run") {
            Some(FileKind::Experiment)
        } else {
            Some(FileKind::Scenario)
        }
    } else if table.contains_key("link") {
        Some(FileKind::Arm)
    } else {
        Some(FileKind::Scenario)
    }
}

/// A TOML input file: a regular file of at most [`limits::MAX_TOML_BYTES`].
fn read(file: &Path) -> Result<String, LoadError> {
    read_text(file, limits::MAX_TOML_BYTES).map_err(|e| LoadError::Read { file: file.to_path_buf(), source: e.into() })
}

/// TOML → raw struct, with key paths on every error.
fn parse<T: DeserializeOwned>(text: &str, file: &Path) -> Result<T, LoadError> {
    let de = toml::Deserializer::parse(text).map_err(|e| {
        let (line, column) = e.span().map(|s| line_column(text, s.start)).unwrap_or((1, 1));
        LoadError::Syntax {
            file: file.to_path_buf(),
            line,
            column,
            message: syntax_message(text, e.message(), e.span()),
        }
    })?;
    serde_path_to_error::deserialize::<_, T>(de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.inner();
        let line = inner.span().map(|s| line_column(text, s.start).0);
        let (key, message) = describe_serde_error(&path, inner.message());
        LoadError::Invalid { file: file.to_path_buf(), key, message, line }
    })
}

/// The parser's message, on one line, with the key named where the parser
/// gives only its position (`duplicate key` → "duplicate key `nodes` …").
fn syntax_message(text: &str, message: &str, span: Option<std::ops::Range<usize>>) -> String {
    let m = one_line(message);
    if m == "duplicate key" || m.starts_with("duplicate key;") {
        let name = span
            .and_then(|s| text.get(s))
            .map(|k| k.trim().trim_matches(|c| c == '[' || c == ']').trim())
            .filter(|k| !k.is_empty() && k.len() <= 200 && !k.contains('\n'));
        if let Some(k) = name {
            return format!("duplicate key `{k}`: it is already set in this table (give each key once)");
        }
    }
    m
}

fn one_line(s: &str) -> String {
    s.split('\n').map(str::trim).filter(|l| !l.is_empty()).collect::<Vec<_>>().join("; ")
}

fn join_key(parent: &str, child: &str) -> String {
    if parent.is_empty() || parent == "." {
        child.to_string()
    } else {
        format!("{parent}.{child}")
    }
}

/// `path` ending in `field` (serde_path_to_error sometimes includes it already).
fn key_with_field(path: &str, field: &str) -> String {
    let last = path.rsplit('.').next().unwrap_or("");
    if last == field {
        path.to_string()
    } else {
        join_key(path, field)
    }
}

/// (key path, message) for a serde error at `path`.
fn describe_serde_error(path: &str, msg: &str) -> (String, String) {
    let msg = one_line(msg);
    let path = if path == "." { "" } else { path };
    if let Some(rest) = msg.strip_prefix("unknown field `") {
        if let Some((field, tail)) = rest.split_once('`') {
            let tail = tail.trim_start_matches(',').trim();
            let expected = if let Some(list) = tail.strip_prefix("expected one of ") {
                format!("unknown key; expected one of {list}")
            } else if let Some(one) = tail.strip_prefix("expected ") {
                format!("unknown key; expected {one}")
            } else {
                "unknown key; this table takes no keys".to_string()
            };
            return (key_with_field(path, field), expected);
        }
    }
    if let Some(rest) = msg.strip_prefix("missing field `") {
        if let Some((field, _)) = rest.split_once('`') {
            return (key_with_field(path, field), "missing; this key is required".to_string());
        }
    }
    let key = if path.is_empty() { "(top level)".to_string() } else { path.to_string() };
    let mut message = reword_serde_message(&msg);
    // A type error on a bounded key states the key's real rule, not the
    // serde type's ("a whole number >= 0" for `nodes = -3`).
    if let (Some(rule), Some(got)) = (limits::rule(&key), message.split_once(", got ").map(|(_, g)| g.to_string())) {
        if message.starts_with("expected ") {
            message = format!("expected {rule}, got {got}");
        }
    }
    (key, message)
}

// ---------------------------------------------------------------- helpers

/// Semantic checks with the file for messages.
struct Check<'a> {
    file: &'a Path,
}

type R<T> = Result<T, LoadError>;

fn fmt_num(x: f64) -> String {
    num(x)
}

/// The lower end of a range.
#[derive(Clone, Copy)]
enum Lo {
    /// x > value
    Gt(f64),
    /// x >= value
    Ge(f64),
}

fn fmt_list(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| fmt_num(*x)).collect();
    format!("[{}]", items.join(", "))
}

impl<'a> Check<'a> {
    fn err<T>(&self, key: impl Into<String>, message: impl Into<String>) -> R<T> {
        Err(LoadError::invalid(self.file, key, message))
    }
    fn finite(&self, key: &str, x: f64) -> R<f64> {
        if x.is_finite() {
            Ok(x)
        } else {
            self.err(key, format!("expected a finite number, got {}", fmt_num(x)))
        }
    }
    fn positive(&self, key: &str, x: f64) -> R<f64> {
        if x.is_finite() && x > 0.0 {
            Ok(x)
        } else {
            self.err(key, format!("expected a finite number > 0, got {}", fmt_num(x)))
        }
    }
    fn non_negative(&self, key: &str, x: f64) -> R<f64> {
        if x.is_finite() && x >= 0.0 {
            Ok(x)
        } else {
            self.err(key, format!("expected a finite number >= 0, got {}", fmt_num(x)))
        }
    }
    fn joints(&self, key: &str, v: &[f64], n: usize) -> R<Joints> {
        if v.len() != n {
            let s = if n == 1 { "" } else { "s" };
            return self.err(key, format!("expected {n} number{s} (one per link), got {}", v.len()));
        }
        let mut out = Joints::zeros();
        for (i, &x) in v.iter().enumerate() {
            out[i] = self.finite(&format!("{key}[{i}]"), x)?;
        }
        Ok(out)
    }
    fn point(&self, key: &str, v: &[f64]) -> R<Point> {
        if v.len() != 2 {
            return self.err(key, format!("expected a point [x, y] (2 numbers), got {} numbers", v.len()));
        }
        Ok(Point::new(self.finite(&format!("{key}[0]"), v[0])?, self.finite(&format!("{key}[1]"), v[1])?))
    }
    fn limits(&self, key: &str, v: &[f64]) -> R<Limits> {
        if v.len() != 2 {
            return self.err(key, format!("expected limits [lo, hi] (2 numbers), got {} numbers", v.len()));
        }
        if v[0].is_nan() || v[1].is_nan() || v[0] > v[1] {
            return self.err(
                key,
                format!(
                    "expected limits [lo, hi] with lo <= hi{}, got {}",
                    if key.ends_with(".q") { " (±inf allowed)" } else { "" },
                    fmt_list(v)
                ),
            );
        }
        Ok(Limits::new(v[0], v[1]))
    }
    /// Velocity or torque limits: `limits`, finite, within ±`max`.
    fn finite_limits(&self, key: &str, v: &[f64], max: f64, unit: &str) -> R<Limits> {
        let l = self.limits(key, v)?;
        if !(l.lo.is_finite() && l.hi.is_finite() && l.lo >= -max && l.hi <= max) {
            return self.err(
                key,
                format!(
                    "expected finite limits [lo, hi] with -{m} <= lo <= hi <= {m}{unit}, got {}",
                    fmt_list(v),
                    m = fmt_num(max)
                ),
            );
        }
        Ok(l)
    }
    /// A finite number in a range; `unit` (" s", " kg", …) follows the upper bound.
    fn range(&self, key: &str, x: f64, lo: Lo, hi: f64, unit: &str) -> R<f64> {
        let (ok, lo_text) = match lo {
            Lo::Gt(l) => (x > l, format!("> {}", fmt_num(l))),
            Lo::Ge(l) => (x >= l, format!(">= {}", fmt_num(l))),
        };
        if x.is_finite() && ok && x <= hi {
            Ok(x)
        } else {
            self.err(
                key,
                format!("expected a finite number {lo_text} and <= {}{unit}, got {}", fmt_num(hi), fmt_num(x)),
            )
        }
    }
    /// A point whose coordinates are within ±[`limits::MAX_POSITION_M`].
    fn position(&self, key: &str, v: &[f64]) -> R<Point> {
        let p = self.point(key, v)?;
        for (i, x) in [p.x, p.y].into_iter().enumerate() {
            self.coordinate(&format!("{key}[{i}]"), x)?;
        }
        Ok(p)
    }
    fn coordinate(&self, key: &str, x: f64) -> R<f64> {
        let m = limits::MAX_POSITION_M;
        self.range(key, x, Lo::Ge(-m), m, " m")
    }
    /// A radius, orbit or step: 0 ..= [`limits::MAX_OBSTACLE_SIZE_M`].
    fn size(&self, key: &str, x: f64) -> R<f64> {
        self.range(key, x, Lo::Ge(0.0), limits::MAX_OBSTACLE_SIZE_M, " m")
    }
    /// A time in a track: 0 < t <= [`limits::MAX_TIME_S`].
    fn until(&self, key: &str, x: f64) -> R<f64> {
        self.range(key, x, Lo::Gt(0.0), limits::MAX_TIME_S, " s")
    }
    /// `so_far` + `more` track points, within [`limits::MAX_TRACK_POINTS`].
    fn track_points(&self, key: &str, so_far: usize, more: usize) -> R<usize> {
        let total = so_far.saturating_add(more);
        if total > limits::MAX_TRACK_POINTS {
            return self.err(
                key,
                format!(
                    "expected at most {} track points over all obstacles, got {total} with this one ({more} points)",
                    limits::MAX_TRACK_POINTS
                ),
            );
        }
        Ok(total)
    }
    fn count(&self, key: &str, x: usize, min: usize, max: usize) -> R<usize> {
        if (min..=max).contains(&x) {
            Ok(x)
        } else {
            self.err(key, format!("expected a whole number >= {min} and <= {max}, got {x}"))
        }
    }
}

// ---------------------------------------------------------------- arm

/// Raw arm → `Arm`; `prefix` is "" for an arm file and "arm." inline.
fn build_arm(file: &Path, prefix: &str, raw: RawArm, name_fallback: &Path) -> R<(String, Arm)> {
    let c = Check { file };
    let k = |s: &str| format!("{prefix}{s}");
    let g = limits::MAX_GRAVITY;
    let gravity = c.range(&k("gravity"), raw.gravity.unwrap_or(0.0), Lo::Ge(-g), g, " m/s^2")?;
    if raw.link.is_empty() || raw.link.len() > MAX_LINKS {
        return c.err(k("link"), format!("expected between 1 and {MAX_LINKS} [[link]] tables, got {}", raw.link.len()));
    }
    let mut links = Vec::with_capacity(raw.link.len());
    let max_len = limits::MAX_LENGTH_M;
    for (i, l) in raw.link.iter().enumerate() {
        let lk = |s: &str| k(&format!("link[{i}].{s}"));
        let length = c.range(&lk("length"), l.length, Lo::Gt(0.0), max_len, " m")?;
        let mass = c.range(&lk("mass"), l.mass, Lo::Gt(0.0), limits::MAX_MASS_KG, " kg")?;
        let inertia = c.range(&lk("inertia"), l.inertia, Lo::Gt(0.0), limits::MAX_INERTIA, " kg m^2")?;
        if !(l.com.is_finite() && l.com >= 0.0 && l.com <= length) {
            return c.err(
                lk("com"),
                format!(
                    "expected a finite number >= 0 and <= the link's length ({} m): the centre of mass lies on the link, got {}",
                    fmt_num(length),
                    fmt_num(l.com)
                ),
            );
        }
        let center = c.range(&lk("ellipse.center"), l.ellipse.center, Lo::Ge(-max_len), max_len, " m")?;
        let a = c.range(&lk("ellipse.a"), l.ellipse.a, Lo::Gt(0.0), max_len, " m")?;
        let b = c.range(&lk("ellipse.b"), l.ellipse.b, Lo::Gt(0.0), max_len, " m")?;
        links.push(Link {
            length,
            mass,
            inertia,
            com: l.com,
            ellipse: Ellipse { center, a, b },
            q: c.limits(&lk("q"), &l.q)?,
            qd: c.finite_limits(&lk("qd"), &l.qd, limits::MAX_JOINT_SPEED, " rad/s")?,
            tau: c.finite_limits(&lk("tau"), &l.tau, limits::MAX_TORQUE, " N m")?,
        });
    }
    let arm = Arm::new(&links, gravity).map_err(|e| match e {
        ArmError::LinkCount { got, max } => {
            LoadError::invalid(file, k("link"), format!("expected between 1 and {max} [[link]] tables, got {got}"))
        }
        ArmError::BadParameter { link, key, expected, value } => LoadError::invalid(
            file,
            k(&format!("link[{}].{key}", link.saturating_sub(1))),
            format!("expected {expected}, got {} (link {link})", fmt_num(value)),
        ),
        ArmError::BadGravity(g) => {
            LoadError::invalid(file, k("gravity"), format!("expected a finite number, got {}", fmt_num(g)))
        }
    })?;
    let name = match raw.name {
        Some(n) if !n.trim().is_empty() => n,
        Some(_) => return c.err(k("name"), "expected a non-empty string"),
        None => name_fallback.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "arm".into()),
    };
    Ok((name, arm))
}

// ---------------------------------------------------------------- scenario

fn load_str_full(text: &str, file: &Path) -> R<Loaded> {
    let raw: RawScenario = match parse(text, file) {
        Ok(r) => r,
        Err(e) => {
            // A common slip: an arm file given where a scenario is expected.
            if let Ok(table) = text.parse::<toml::Table>() {
                if table.contains_key("link") && !table.contains_key("task") {
                    return Err(LoadError::invalid(
                        file,
                        "link",
                        "unknown key; this looks like an arm file, but a scenario or experiment file \
                         (with `name`, `arm` and [task]) was expected; refer to the arm file from a \
                         scenario's `arm` key",
                    ));
                }
            }
            return Err(e);
        }
    };
    let c = Check { file };

    if raw.name.trim().is_empty() {
        return c.err("name", "expected a non-empty string");
    }

    // The arm.
    let (arm_name, arm, arm_file) = match raw.arm {
        RawArmRef::Path(p) => {
            if p.trim().is_empty() {
                return c.err("arm", "expected a path to an arm file or an inline [arm] table, got an empty string");
            }
            let base = file.parent().unwrap_or_else(|| Path::new(""));
            let arm_path_raw = base.join(&p);
            let arm_path = normalize(&arm_path_raw); // for messages only

            let (name, arm) = match read_text(&arm_path_raw, limits::MAX_TOML_BYTES) {
                Ok(t) => {
                    let raw_arm: RawArm = parse(&t, &arm_path)
                        .map_err(|e| LoadError::Arm { file: file.to_path_buf(), error: Box::new(e) })?;
                    build_arm(&arm_path, "", raw_arm, &arm_path)
                        .map_err(|e| LoadError::Arm { file: file.to_path_buf(), error: Box::new(e) })?
                }
                Err(err) => {
                    return c.err(
                        "arm",
                        format!(
                            "expected a readable arm file (path relative to this file), but `{}`{} \
                             cannot be read: {err}",
                            clip(&p, 300),
                            if arm_path == Path::new(&p) {
                                String::new()
                            } else {
                                format!(" (resolved to {})", clip(&arm_path.display().to_string(), 300))
                            }
                        ),
                    )
                }
            };
            (name, arm, Some(arm_path_raw))
        }
        RawArmRef::Inline(raw_arm) => {
            let (name, arm) = build_arm(file, "arm.", *raw_arm, file)?;
            (name, arm, None)
        }
    };
    let n = arm.n();

    // [task]
    let t = &raw.task;
    let duration = c.range("task.duration", t.duration, Lo::Gt(0.0), limits::MAX_TASK_S, " s")?;
    // [run] first: its duration sets how long scripted motions are sampled.
    let run = match &raw.run {
        None => None,
        Some(r) => {
            Some(Run { duration: c.range("run.duration", r.duration, Lo::Gt(0.0), limits::MAX_RUN_S, " s (24 h)")? })
        }
    };
    let start_q = c.joints("task.start.q", &t.start.q, n)?;
    let start_qd = match &t.start.qd {
        Some(v) => c.joints("task.start.qd", v, n)?,
        None => Joints::zeros(),
    };
    let goal = Goal {
        q: t.goal.q.as_deref().map(|v| c.joints("task.goal.q", v, n)).transpose()?,
        qd: t.goal.qd.as_deref().map(|v| c.joints("task.goal.qd", v, n)).transpose()?,
    };
    let w_u = c.non_negative("task.w_u", t.w_u.unwrap_or(1.0))?;
    let w_e = c.non_negative("task.w_e", t.w_e.unwrap_or(0.0))?;
    let reference = match &t.reference {
        None => None,
        Some(r) => {
            let from = c.position("task.reference.from", &r.from)?;
            let to = c.position("task.reference.to", &r.to)?;
            let profile = match r.profile.as_str() {
                "linear" => Profile::Linear,
                "cosine" => Profile::Cosine,
                other => {
                    return c.err(
                        "task.reference.profile",
                        format!("expected \"linear\" or \"cosine\", got {:?}", clip(other, 40)),
                    )
                }
            };
            Some(Reference { from, to, profile })
        }
    };
    let task = Task { duration, start: ArmState::new(start_q, start_qd), goal, w_u, w_e, reference };

    // [[obstacle]]
    if raw.obstacle.len() > limits::MAX_OBSTACLES {
        return c.err(
            format!("obstacle[{}]", limits::MAX_OBSTACLES),
            format!(
                "expected at most {} [[obstacle]] tables (an obstacle message holds {}), got {}",
                limits::MAX_OBSTACLES,
                limits::MAX_OBSTACLES,
                raw.obstacle.len()
            ),
        );
    }
    let mut obstacles: Vec<MovingObstacle> = Vec::with_capacity(raw.obstacle.len());
    let mut track_points = 0usize;
    for (i, o) in raw.obstacle.iter().enumerate() {
        let key = |s: &str| format!("obstacle[{i}].{s}");
        if let Some(csv) = &o.csv {
            for (given, name) in [(o.at.is_some(), "at"), (!o.path.is_empty(), "path")] {
                if given {
                    return c.err(
                        key(name),
                        format!("unexpected; obstacle[{i}].csv replays the whole motion, so give either `csv` or `at`/`path`, not both"),
                    );
                }
            }
            let radius = o.radius.map(|r| c.size(&key("radius"), r)).transpose()?;
            let mo = crate::csv::load_obstacle(file, &key("csv"), csv, radius)?;
            track_points = c.track_points(&key("csv"), track_points, mo.path.len())?;
            obstacles.push(mo);
            continue;
        }
        // Scripted motions become piecewise-linear paths here, so every
        // consumer (planner, plant, obstacle service, one-shot solve) replays
        // exactly the same track.
        let default_until = run.as_ref().map_or(duration, |r| r.duration.max(duration)) + 1.0;
        if let Some(circle) = &o.circle {
            for (given, name) in [(o.at.is_some(), "at"), (!o.path.is_empty(), "path"), (o.walk.is_some(), "walk")] {
                if given {
                    return c.err(
                        key(name),
                        format!("unexpected; obstacle[{i}].circle sets the whole motion (its position at t = 0 is center + orbit·(cos phase, sin phase)), so give either `circle` or `{name}`"),
                    );
                }
            }
            let center = c.position(&key("circle.center"), &circle.center)?;
            let orbit = c.size(&key("circle.orbit"), circle.orbit)?;
            let period = c.positive(&key("circle.period"), circle.period)?;
            let phase = c.finite(&key("circle.phase"), circle.phase.unwrap_or(0.0))?;
            let until = match circle.until {
                Some(u) => c.until(&key("circle.until"), u)?,
                None => default_until,
            };
            let segments = until / period * crate::motion::CIRCLE_SEGMENTS as f64;
            if segments.is_nan() || segments > limits::MAX_MOTION_SEGMENTS as f64 {
                let min_period = until * crate::motion::CIRCLE_SEGMENTS as f64 / limits::MAX_MOTION_SEGMENTS as f64;
                return c.err(
                    key("circle.period"),
                    format!(
                        "expected at most {} segments ({} per turn) up to `until` = {} s, i.e. a period >= {} s \
                         (or a shorter `until`), got period = {} s",
                        limits::MAX_MOTION_SEGMENTS,
                        crate::motion::CIRCLE_SEGMENTS,
                        fmt_num(until),
                        fmt_num(min_period),
                        fmt_num(period)
                    ),
                );
            }
            let radius = c.size(&key("radius"), o.radius.unwrap_or(0.0))?;
            let (at, path) = crate::motion::circle(center, orbit, period, phase, until);
            track_points = c.track_points(&key("circle"), track_points, path.len())?;
            obstacles.push(MovingObstacle { at, radius, path });
            continue;
        }
        let Some(at_raw) = &o.at else {
            return c.err(
                key("at"),
                "missing; an obstacle needs `at` = [x, y] (or a `circle`, or a `csv` file of t, x, y rows)",
            );
        };
        if let Some(walk) = &o.walk {
            if !o.path.is_empty() {
                return c.err(
                    key("path"),
                    format!(
                        "unexpected; obstacle[{i}].walk sets the motion from `at` on, so give either `walk` or `path`"
                    ),
                );
            }
            let at = c.position(&key("at"), at_raw)?;
            let step = c.size(&key("walk.step"), walk.step)?;
            let every = c.positive(&key("walk.every"), walk.every.unwrap_or(0.25))?;
            let until = match walk.until {
                Some(u) => c.until(&key("walk.until"), u)?,
                None => default_until,
            };
            let max = limits::MAX_MOTION_SEGMENTS;
            if until / every > max as f64 {
                return c.err(
                    key("walk.every"),
                    format!(
                        "expected at most {max} knots up to `until` = {} s, i.e. every >= {} s, got every = {} s",
                        fmt_num(until),
                        fmt_num(until / max as f64),
                        fmt_num(every)
                    ),
                );
            }
            let radius = c.size(&key("radius"), o.radius.unwrap_or(0.0))?;
            let path = crate::motion::walk(walk.seed, at, step, every, until);
            track_points = c.track_points(&key("walk"), track_points, path.len())?;
            obstacles.push(MovingObstacle { at, radius, path });
            continue;
        }
        let at = c.position(&key("at"), at_raw)?;
        let radius = c.size(&key("radius"), o.radius.unwrap_or(0.0))?;
        if o.path.len() > limits::MAX_WAYPOINTS {
            return c.err(
                key("path"),
                format!("expected at most {} waypoints, got {}", limits::MAX_WAYPOINTS, o.path.len()),
            );
        }
        track_points = c.track_points(&key("path"), track_points, o.path.len())?;
        let mut path = Vec::with_capacity(o.path.len());
        let mut t_prev: Option<f64> = None;
        for (j, wp) in o.path.iter().enumerate() {
            let pk = format!("obstacle[{i}].path[{j}]");
            if wp.len() != 3 {
                return c.err(&pk, format!("expected a waypoint [t, x, y] (3 numbers), got {} numbers", wp.len()));
            }
            if !wp.iter().all(|x| x.is_finite()) {
                return c.err(&pk, format!("expected finite numbers [t, x, y], got {}", fmt_list(wp)));
            }
            if wp[0] > limits::MAX_TIME_S {
                return c.err(
                    &pk,
                    format!(
                        "expected a time t <= {} s (first entry), got {}",
                        fmt_num(limits::MAX_TIME_S),
                        fmt_num(wp[0])
                    ),
                );
            }
            let m = limits::MAX_POSITION_M;
            if wp[1].abs() > m || wp[2].abs() > m {
                return c.err(&pk, format!("expected a position x, y within ±{} m, got {}", fmt_num(m), fmt_list(wp)));
            }
            let tj = wp[0];
            if tj < 0.0 {
                return c.err(&pk, format!("expected a time t >= 0 (first entry), got {}", fmt_num(tj)));
            }
            if let Some(tp) = t_prev {
                if tj <= tp {
                    return c.err(
                        &pk,
                        format!(
                            "expected times strictly increasing along the path: t = {} follows t = {}",
                            fmt_num(tj),
                            fmt_num(tp)
                        ),
                    );
                }
            }
            t_prev = Some(tj);
            path.push((tj, Point::new(wp[1], wp[2])));
        }
        obstacles.push(MovingObstacle { at, radius, path });
    }

    // [solver]
    let mut solver = SolverSection::default();
    if let Some(s) = &raw.solver {
        if let Some(m) = &s.method {
            solver.method = match Method::from_name(m) {
                Some(m) => m,
                None => {
                    let names: Vec<String> = Method::ALL.iter().map(|m| format!("\"{}\"", m.name())).collect();
                    return c
                        .err("solver.method", format!("expected one of {}, got {:?}", names.join(", "), clip(m, 40)));
                }
            }
        }
        if let Some(nodes) = s.nodes {
            let max = limits::max_nodes(solver.method);
            if !(limits::MIN_NODES..=max).contains(&nodes) {
                return c.err(
                    "solver.nodes",
                    format!(
                        "expected a whole number >= {} and <= {max}{}, got {nodes}",
                        limits::MIN_NODES,
                        if solver.method == Method::Lgl {
                            " with method \"lgl\" (one dense polynomial over all nodes)".to_string()
                        } else {
                            format!(" (<= {} with method \"lgl\")", limits::MAX_LGL_NODES)
                        }
                    ),
                );
            }
            solver.nodes = nodes;
        }
        if let Some(tol) = s.tolerance {
            solver.tolerance =
                c.range("solver.tolerance", tol, Lo::Ge(limits::MIN_TOLERANCE), limits::MAX_TOLERANCE, "")?;
        }
        if let Some(it) = s.max_iterations {
            solver.max_iterations = c.count("solver.max_iterations", it, 1, limits::MAX_ITERATIONS)?;
        }
        if let Some(p) = s.clearance_points {
            c.count("solver.clearance_points", p, 0, limits::MAX_CLEARANCE_POINTS)?;
            let total = (solver.nodes - 1).saturating_mul(p);
            if total > limits::MAX_CHECK_POINTS {
                return c.err(
                    "solver.clearance_points",
                    format!(
                        "expected at most {} check points in all ((nodes - 1) × clearance_points), got {} × {p} = {total}",
                        limits::MAX_CHECK_POINTS,
                        solver.nodes - 1
                    ),
                );
            }
        }
        solver.clearance_points = s.clearance_points;
        solver.nodes_only = s.nodes_only.unwrap_or(false);
        if let (true, Some(p)) = (solver.nodes_only, s.clearance_points) {
            if p > 0 {
                return c.err(
                    "solver.nodes_only",
                    format!("expected false when solver.clearance_points is set ({p} extra points per interval): the two contradict"),
                );
            }
        }
    }

    // [rhc] and [run]
    let rhc = match &raw.rhc {
        None => None,
        Some(r) => {
            let h = limits::MAX_HORIZON_S;
            let prediction = c.range("rhc.prediction", r.prediction, Lo::Gt(0.0), h, " s")?;
            let control = c.range("rhc.control", r.control, Lo::Gt(0.0), h, " s")?;
            if control > prediction {
                return c.err(
                    "rhc.control",
                    format!(
                        "expected a control horizon <= the prediction horizon ({} s), got {} s",
                        fmt_num(prediction),
                        fmt_num(control)
                    ),
                );
            }
            if !(limits::MIN_NODES..=limits::MAX_RHC_NODES).contains(&r.nodes) {
                return c.err(
                    "rhc.nodes",
                    format!(
                        "expected a whole number >= {} and <= {} (a horizon message holds at most {} nodes), got {}",
                        limits::MIN_NODES,
                        limits::MAX_RHC_NODES,
                        limits::MAX_RHC_NODES,
                        r.nodes
                    ),
                );
            }
            let nodes = r.nodes;
            let objective = match &r.objective {
                None => WindowObjective::default(),
                Some(o) => match WindowObjective::from_name(o) {
                    Some(o) => o,
                    None => {
                        let names: Vec<String> =
                            WindowObjective::ALL.iter().map(|o| format!("\"{}\"", o.name())).collect();
                        return c.err(
                            "rhc.objective",
                            format!("expected one of {}, got {:?}", names.join(", "), clip(o, 40)),
                        );
                    }
                },
            };
            Some(Rhc {
                prediction,
                control,
                nodes,
                objective,
                controller: controller_section(&c, raw.controller.as_ref())?,
            })
        }
    };
    if raw.controller.is_some() && rhc.is_none() {
        return c
            .err("controller", "unexpected; [controller] belongs to an experiment file (one with [rhc] and [run])");
    }
    match (&rhc, &run) {
        (Some(_), None) => {
            return c.err("run", "missing; an experiment file with [rhc] also needs [run] (duration = …)")
        }
        (None, Some(_)) => {
            return c.err("rhc", "missing; an experiment file with [run] also needs [rhc] (prediction, control, nodes)")
        }
        _ => {}
    }

    Ok(Loaded {
        scenario: Scenario { name: raw.name, source: file.to_path_buf(), arm, task, obstacles, solver, rhc, run },
        arm_name,
        arm_file,
    })
}

/// `[controller]` → validated settings (defaults for what is absent).
fn controller_section(c: &Check, raw: Option<&RawController>) -> R<ControllerSection> {
    let mut out = ControllerSection::default();
    let Some(raw) = raw else { return Ok(out) };
    if let Some(l) = &raw.law {
        out.law = match TrackingLaw::from_name(l) {
            Some(l) => l,
            None => {
                let names: Vec<String> = TrackingLaw::ALL.iter().map(|l| format!("\"{}\"", l.name())).collect();
                return c.err("controller.law", format!("expected one of {}, got {:?}", names.join(", "), clip(l, 40)));
            }
        };
    }
    if let Some(x) = raw.lqr_q {
        out.lqr.q = c.non_negative("controller.lqr_q", x)?;
    }
    if let Some(x) = raw.lqr_qd {
        out.lqr.qd = c.non_negative("controller.lqr_qd", x)?;
    }
    if out.lqr.q == 0.0 && out.lqr.qd == 0.0 {
        return c.err("controller.lqr_q", "expected lqr_q or lqr_qd > 0 (both 0: no feedback at all)");
    }
    if let Some(x) = raw.lqr_r {
        out.lqr.r = c.positive("controller.lqr_r", x)?;
    }
    if let Some(x) = raw.lqr_step {
        if !(x.is_finite() && x > 0.0 && x <= 0.1) {
            return c.err("controller.lqr_step", format!("expected a step in (0, 0.1] s, got {}", fmt_num(x)));
        }
        out.lqr.step = x;
    }
    Ok(out)
}

/// `a/b/../c` → `a/c` (lexically; for readable messages).
fn normalize(p: &Path) -> PathBuf {
    use std::path::Component;
    let mut out: Vec<Component> = Vec::new();
    for c in p.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => match out.last() {
                Some(Component::Normal(_)) => {
                    out.pop();
                }
                Some(Component::RootDir | Component::Prefix(_)) => {}
                _ => out.push(c),
            },
            _ => out.push(c),
        }
    }
    if out.is_empty() {
        PathBuf::from(".")
    } else {
        out.iter().collect()
    }
}
