//! The soak's verdict: issue 16's targets as criteria, each `pass`, `fail`
//! (with the reason) or `not_judged` (with why: a run too short for it, a
//! figure not measured). Criteria named `--advisory` are reported but do
//! not decide the exit status (`.ci/run` makes the ones machine noise can
//! fail advisory).

use serde_json::{json, Value};

use super::goals::{Book, Outcome};
use super::windows::Window;
use crate::graph::SERVICES;

/// The criteria, by name.
pub const CRITERIA: [&str; 7] = ["ran", "collisions", "lost", "goals", "rss_slope", "lateness", "resources"];
/// RSS is judged after this much run time (s).
pub const RSS_SETTLE_S: f64 = 300.0;
/// Largest RSS slope after the settling time (KiB per hour).
pub const RSS_SLOPE_KIB_H: f64 = 64.0;
/// Largest ratio of the controller's lateness p99.9, last window ÷ first.
pub const LATENESS_RATIO: f64 = 1.5;
/// Windows after the settling time the slope needs.
const RSS_MIN_WINDOWS: usize = 6;

/// One criterion's result.
pub struct Criterion {
    /// Its name ([`CRITERIA`]).
    pub name: &'static str,
    /// `pass`, `fail` or `not_judged`.
    pub result: &'static str,
    /// The figure and the reason.
    pub detail: String,
    /// Whether it counts for the exit status.
    pub hard: bool,
}

fn judge(name: &'static str, ok: bool, detail: String) -> Criterion {
    Criterion { name, result: if ok { "pass" } else { "fail" }, detail, hard: true }
}

fn not_judged(name: &'static str, why: String) -> Criterion {
    Criterion { name, result: "not_judged", detail: why, hard: true }
}

/// Least-squares slope of `points` (x in s, y in KiB), in KiB per hour.
pub fn slope_per_hour(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let (mx, my) = points.iter().fold((0.0, 0.0), |(a, b), p| (a + p.0 / n, b + p.1 / n));
    let (sxy, sxx) = points.iter().fold((0.0, 0.0), |(a, b), p| (a + (p.0 - mx) * (p.1 - my), b + (p.0 - mx).powi(2)));
    if sxx > 0.0 {
        sxy / sxx * 3600.0
    } else {
        0.0
    }
}

/// Everything the verdict looks at.
pub struct Inputs<'a> {
    /// The windows.
    pub windows: &'a [Window],
    /// The goals.
    pub book: &'a Book,
    /// Why the set was stopped early, if it was.
    pub failure: Option<&'a str>,
    /// Resources left after the stop.
    pub left: &'a [String],
    /// The controller's floor (µs of p99.9 lateness), when one was measured.
    pub floor_p999_us: Option<f64>,
}

/// The criteria, in [`CRITERIA`] order.
pub fn criteria(i: &Inputs<'_>) -> Vec<Criterion> {
    let w = i.windows;
    let total = |svc: &str, c: &str| w.iter().map(|x| x.delta(svc, c)).sum::<u64>();
    let mut out = Vec::new();
    out.push(match i.failure {
        Some(f) => judge("ran", false, format!("the set was stopped early: {f}")),
        None => judge("ran", true, format!("{} windows, no protective stop, no service given up on", w.len())),
    });
    let collisions = total("plant", "collisions");
    out.push(judge("collisions", collisions == 0, format!("{collisions} collisions of the executed motion")));
    let (ls, lt) = (total("controller", "lost"), total("plant", "lost"));
    out.push(judge(
        "lost",
        ls + lt == 0,
        format!("{ls} states lost into the controller, {lt} torques lost into the plant (sequence gaps)"),
    ));
    let c = i.book.counts();
    let bad: Vec<String> = i
        .book
        .goals
        .iter()
        .filter_map(|g| match &g.outcome {
            Outcome::Failed(why) => Some(format!("goal {} ({why})", g.id)),
            _ => None,
        })
        .take(5)
        .collect();
    out.push(if c.sent == 0 {
        not_judged("goals", "no goal was sent".into())
    } else {
        judge(
            "goals",
            c.failed == 0,
            format!(
                "{} sent: {} reached, {} refused with a reason, {} failed, {} pending at the end (not judged){}",
                c.sent,
                c.reached,
                c.refused,
                c.failed,
                c.pending,
                if bad.is_empty() { String::new() } else { format!("; failed: {}", bad.join(", ")) }
            ),
        )
    });
    out.push(rss(w));
    out.push(lateness(w, i.floor_p999_us));
    out.push(judge(
        "resources",
        i.left.is_empty(),
        if i.left.is_empty() { "no iceoryx2 resources left".into() } else { format!("left: {:?}", i.left) },
    ));
    out
}

fn rss(w: &[Window]) -> Criterion {
    let late: Vec<&Window> = w.iter().filter(|x| x.t0 >= RSS_SETTLE_S).collect();
    if late.len() < RSS_MIN_WINDOWS {
        return not_judged(
            "rss_slope",
            format!(
                "judged only after the first {RSS_SETTLE_S:.0} s and over at least {RSS_MIN_WINDOWS} windows: \
                 this run has {} windows after it",
                late.len()
            ),
        );
    }
    let mut fails = Vec::new();
    let mut figures = Vec::new();
    for (k, name) in SERVICES.iter().enumerate() {
        // One process: the pid of the last window (a restarted one starts again).
        let pid = late.last().map_or(0, |x| x.services[k].pid);
        let pts: Vec<(f64, f64)> = late
            .iter()
            .filter(|x| x.services[k].pid == pid)
            .filter_map(|x| x.services[k].process.map(|p| (x.t1, p.rss_kib as f64)))
            .collect();
        if pts.len() < 2 {
            continue;
        }
        let slope = slope_per_hour(&pts);
        let grew = pts.last().map_or(0.0, |p| p.1) - pts[0].1;
        figures.push(format!("{name} {slope:.1} KiB/h ({grew:+.0} KiB)"));
        if slope > RSS_SLOPE_KIB_H {
            fails.push(format!("{name} slope {slope:.1} KiB/h > {RSS_SLOPE_KIB_H}"));
        }
        if matches!(*name, "controller" | "plant") && grew > 0.0 {
            fails.push(format!("{name} grew by {grew:.0} KiB (no growth allowed)"));
        }
    }
    let detail = format!("after {RSS_SETTLE_S:.0} s: {}", figures.join(", "));
    if fails.is_empty() {
        judge("rss_slope", true, detail)
    } else {
        judge("rss_slope", false, format!("{detail}; {}", fails.join("; ")))
    }
}

/// The controller's lateness p99.9 of a window (µs).
pub fn lateness_p999(w: &Window) -> Option<f64> {
    w.service("controller").series.get("lateness").filter(|s| s.count > 0).map(|s| s.p999_us)
}

/// The floor's lateness p99.9 of a window (µs): the bare loop beside the
/// controller's (`floor_lateness` of its status).
pub fn floor_p999(w: &Window) -> Option<f64> {
    w.service("controller").series.get("floor_lateness").filter(|s| s.count > 0).map(|s| s.p999_us)
}

fn lateness(w: &[Window], floor: Option<f64>) -> Criterion {
    let mut floor_text = floor.map_or("no floor measured".into(), |f| format!("floor p99.9 {f:.1} µs (whole run)"));
    if let (Some(a), Some(b)) = (w.get(1).and_then(floor_p999), w.last().and_then(floor_p999)) {
        floor_text = format!(
            "floor p99.9 in the same windows {b:.1} µs ÷ {a:.1} µs = {:.2}; {floor_text}",
            b.max(1.0) / a.max(1.0)
        );
    }
    // The first window holds the set's start (page faults, the floor
    // measurement, the first solves): the first after it is the baseline.
    if w.len() < 3 {
        return not_judged("lateness", format!("{} windows: the ratio needs 3 (the first is the start)", w.len()));
    }
    let (Some(first), Some(last)) = (lateness_p999(&w[1]), w.last().and_then(lateness_p999)) else {
        return not_judged("lateness", "the controller's lateness was not reported in the windows compared".into());
    };
    // Below 1 µs the loop's spin makes the figure 0.x µs: compare from 1 µs.
    let ratio = last.max(1.0) / first.max(1.0);
    judge(
        "lateness",
        ratio <= LATENESS_RATIO,
        format!(
            "controller lateness p99.9 last window {last:.1} µs ÷ window 1 {first:.1} µs = {ratio:.2} (≤ {LATENESS_RATIO}, \
             from 1 µs); {floor_text}"
        ),
    )
}

/// The verdict as JSON, and whether it passes (hard criteria only).
pub fn verdict(mut list: Vec<Criterion>, advisory: &[String]) -> (Value, bool) {
    for c in &mut list {
        c.hard = !advisory.iter().any(|a| a == c.name);
    }
    let pass = list.iter().all(|c| !c.hard || c.result != "fail");
    let failed: Vec<Value> = list
        .iter()
        .filter(|c| c.result == "fail")
        .map(|c| json!({ "criterion": c.name, "reason": c.detail, "hard": c.hard }))
        .collect();
    let criteria: serde_json::Map<String, Value> = list
        .iter()
        .map(|c| (c.name.to_string(), json!({ "result": c.result, "detail": c.detail, "hard": c.hard })))
        .collect();
    (json!({ "pass": pass, "criteria": criteria, "failed": failed, "advisory": advisory }), pass)
}
