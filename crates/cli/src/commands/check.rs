//! `horizon check FILE... [--json]`: load files and run the pre-checks.

use std::path::{Path, PathBuf};

use horizon_arm::{Arm, Clearance, Joints, Limits, Point};
use horizon_scenario::{FileKind, LoadError, Loaded, Scenario};
use serde_json::{json, Value};

use crate::exit;

/// Load scenario, experiment or arm files and check them before any solve.
#[derive(clap::Args, Debug)]
#[command(
    about = "Load scenario, experiment or arm files and check that their problems are possible",
    long_about = "Load scenario, experiment or arm files and check that their problems are possible.\n\n\
Each file is parsed (unknown keys, wrong types, wrong vector lengths and bad values \
are errors that name the file, the key path and what was expected) and then \
pre-checked: the start pose must be clear of every obstacle at t = 0, the goal pose \
clear at the end of the task, the tip reference within the arm's reach, and the \
boundary conditions inside the joint and velocity limits. A short summary of each \
file goes to stdout, problems to stderr.\n\n\
Examples:\n  \
horizon check data/scenarios/s1.toml\n  \
horizon check data/experiments/*.toml --json\n\n\
Exit status: 0 all files OK; 1 some problem is impossible; 2 some file is invalid."
)]
pub struct Args {
    /// Scenario, experiment or arm files (TOML).
    #[arg(required = true, value_name = "FILE")]
    pub files: Vec<PathBuf>,
    /// Print one JSON object per file (one per line) instead of the summary.
    #[arg(long)]
    pub json: bool,
}

/// Runs the command; returns the exit status.
pub fn run(args: &Args) -> u8 {
    let mut status = exit::OK;
    for file in &args.files {
        let report = check_file(file);
        for e in &report.errors {
            eprintln!("error: {e}");
        }
        if args.json {
            println!("{}", report.json);
        } else {
            print!("{}", report.text);
        }
        status = status.max(report.status);
    }
    status
}

/// The outcome for one file.
pub struct Report {
    /// The exit status of this file ([`crate::exit`]).
    pub status: u8,
    /// Human summary (stdout).
    pub text: String,
    /// The JSON object (stdout with `--json`).
    pub json: Value,
    /// Problems, each naming the file (stderr).
    pub errors: Vec<String>,
}

/// Loads and checks one file.
pub fn check_file(file: &Path) -> Report {
    match horizon_scenario::sniff(file) {
        Some(FileKind::Arm) => check_arm(file),
        _ => check_scenario(file),
    }
}

fn invalid(file: &Path, kind: &str, e: &LoadError) -> Report {
    let msg = e.to_string();
    Report {
        status: exit::BAD_INPUT,
        text: format!("{}: INVALID\n", file.display()),
        json: json!({
            "file": file.display().to_string(),
            "kind": kind,
            "ok": false,
            "status": "invalid",
            "error_file": e.file().display().to_string(),
            "key": e.key(),
            "errors": [msg.clone()],
            "warnings": [],
        }),
        errors: vec![msg],
    }
}

fn check_arm(file: &Path) -> Report {
    match horizon_scenario::load_arm_named(file) {
        Err(e) => invalid(file, "arm", &e),
        Ok((name, arm)) => {
            let text = format!(
                "{}: arm file\n  arm        {}\n  verdict    OK (an arm file: load it from a scenario's `arm` key)\n",
                file.display(),
                arm_line(&name, Some(file), &arm)
            );
            Report {
                status: exit::OK,
                text,
                json: json!({
                    "file": file.display().to_string(),
                    "kind": "arm",
                    "ok": true,
                    "status": "ok",
                    "name": name,
                    "arm": arm_json(&name, Some(file), &arm),
                    "errors": [],
                    "warnings": [],
                }),
                errors: vec![],
            }
        }
    }
}

fn check_scenario(file: &Path) -> Report {
    let kind_guess = match horizon_scenario::sniff(file) {
        Some(FileKind::Experiment) => "experiment",
        _ => "scenario",
    };
    let loaded = match horizon_scenario::load_full(file) {
        Ok(l) => l,
        Err(e) => return invalid(file, kind_guess, &e),
    };
    let s = &loaded.scenario;
    let kind = if s.rhc.is_some() { "experiment" } else { "scenario" };
    let problems = horizon_scenario::precheck_all(s);
    let warnings = horizon_scenario::warnings(s);
    let start_cl = s.arm.clearance(&s.task.start.q, &s.obstacles_at(0.0));
    let goal_cl = s.task.goal.q.map(|q| s.arm.clearance(&q, &s.obstacles_at(s.task.duration)));
    let ok = problems.is_empty();
    let errors: Vec<String> = problems.iter().map(|p| format!("{}: {p}", file.display())).collect();

    let text = summary(file, kind, &loaded, &start_cl, goal_cl.as_ref(), &problems, &warnings);
    let json = json!({
        "file": file.display().to_string(),
        "kind": kind,
        "ok": ok,
        "status": if ok { "ok" } else { "impossible" },
        "name": s.name,
        "arm": arm_json(&loaded.arm_name, loaded.arm_file.as_deref(), &s.arm),
        "task": task_json(s),
        "obstacles": s.obstacles.iter().map(|o| json!({
            "at": pt(&o.at),
            "radius": o.radius,
            "path": o.path.iter().map(|(t, p)| json!([t, p.x, p.y])).collect::<Vec<_>>(),
            "static": o.is_static(),
        })).collect::<Vec<_>>(),
        "solver": {
            "method": s.solver.method.name(),
            "nodes": s.solver.nodes,
            "tolerance": s.solver.tolerance,
            "clearance_points": s.solver.clearance_points,
            "nodes_only": s.solver.nodes_only,
            "max_iterations": s.solver.max_iterations,
        },
        "rhc": s.rhc.map(|r| json!({"prediction": r.prediction, "control": r.control, "nodes": r.nodes, "objective": r.objective.name()})),
        "controller": s.rhc.map(|r| json!({
            "law": r.controller.law.name(),
            "lqr": {"q": r.controller.lqr.q, "qd": r.controller.lqr.qd, "r": r.controller.lqr.r, "step": r.controller.lqr.step},
        })),
        "run": s.run.map(|r| json!({"duration": r.duration})),
        "start_clearance": clearance_json(&start_cl),
        "goal_clearance": goal_cl.as_ref().and_then(clearance_json),
        "errors": problems.iter().map(|p| p.to_string()).collect::<Vec<_>>(),
        "warnings": warnings,
    });
    Report { status: if ok { exit::OK } else { exit::FAILED }, text, json, errors }
}

// ------------------------------------------------------------ formatting

/// A short number: at most 4 decimals, no trailing zeros.
fn num(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    let r = (x * 1e4).round() / 1e4;
    if r == 0.0 && x != 0.0 {
        return format!("{x:.1e}");
    }
    let r = if r == 0.0 { 0.0 } else { r };
    format!("{r}")
}

fn vec_str(v: &Joints, n: usize) -> String {
    let items: Vec<String> = v.iter().take(n).map(|x| num(*x)).collect();
    format!("({})", items.join(", "))
}

fn pt_str(p: &Point) -> String {
    format!("({}, {})", num(p.x), num(p.y))
}

fn pt(p: &Point) -> Value {
    json!([p.x, p.y])
}

fn joints(v: &Joints, n: usize) -> Value {
    json!(v.iter().take(n).copied().collect::<Vec<f64>>())
}

fn limits(l: &Limits) -> Value {
    json!([l.lo, l.hi])
}

fn clearance_json(c: &Clearance) -> Option<Value> {
    c.value.is_finite().then(|| json!({"value": c.value, "link": c.link + 1, "obstacle": c.obstacle + 1}))
}

fn arm_line(name: &str, file: Option<&Path>, arm: &Arm) -> String {
    let from = file.map(|f| format!(" ({})", f.display())).unwrap_or_else(|| " (inline)".into());
    format!(
        "{name}{from}: {} links, reach {} m (inner {} m), gravity {}",
        arm.n(),
        num(arm.reach()),
        num(arm.inner_reach()),
        num(arm.gravity())
    )
}

fn arm_json(name: &str, file: Option<&Path>, arm: &Arm) -> Value {
    json!({
        "name": name,
        "file": file.map(|f| f.display().to_string()),
        "links": arm.n(),
        "reach": arm.reach(),
        "inner_reach": arm.inner_reach(),
        "gravity": arm.gravity(),
        "link": arm.links().iter().map(|l| json!({
            "length": l.length,
            "mass": l.mass,
            "inertia": l.inertia,
            "com": l.com,
            "ellipse": {"center": l.ellipse.center, "a": l.ellipse.a, "b": l.ellipse.b},
            "q": limits(&l.q),
            "qd": limits(&l.qd),
            "tau": limits(&l.tau),
        })).collect::<Vec<_>>(),
    })
}

fn task_json(s: &Scenario) -> Value {
    let n = s.arm.n();
    let t = &s.task;
    json!({
        "duration": t.duration,
        "start": {"q": joints(&t.start.q, n), "qd": joints(&t.start.qd, n)},
        "goal": {
            "q": t.goal.q.map(|q| joints(&q, n)),
            "qd": t.goal.qd.map(|q| joints(&q, n)),
        },
        "w_u": t.w_u,
        "w_e": t.w_e,
        "reference": t.reference.map(|r| json!({
            "from": pt(&r.from),
            "to": pt(&r.to),
            "profile": match r.profile {
                horizon_scenario::Profile::Linear => "linear",
                horizon_scenario::Profile::Cosine => "cosine",
            },
        })),
    })
}

fn clearance_str(c: &Clearance) -> String {
    format!("{} (link {}, obstacle {})", num(c.value), c.link + 1, c.obstacle + 1)
}

fn summary(
    file: &Path,
    kind: &str,
    l: &Loaded,
    start_cl: &Clearance,
    goal_cl: Option<&Clearance>,
    problems: &[horizon_scenario::PrecheckError],
    warnings: &[String],
) -> String {
    use std::fmt::Write;
    let s = &l.scenario;
    let n = s.arm.n();
    let t = &s.task;
    let mut o = String::new();
    let _ = writeln!(o, "{}: {kind} \"{}\"", file.display(), s.name);
    let _ = writeln!(o, "  arm        {}", arm_line(&l.arm_name, l.arm_file.as_deref(), &s.arm));

    let what = match (&t.reference, &t.goal.q) {
        (Some(_), _) => "tracking",
        (None, Some(_)) => "point-to-point",
        (None, None) => "free",
    };
    let mut goal = Vec::new();
    if let Some(q) = &t.goal.q {
        goal.push(format!("q {}", vec_str(q, n)));
    }
    if let Some(qd) = &t.goal.qd {
        goal.push(format!("qd {}", vec_str(qd, n)));
    }
    let goal = if goal.is_empty() { "free".to_string() } else { goal.join(" ") };
    let _ = writeln!(
        o,
        "  task       {what}, {} s; start q {} qd {}; goal {goal}; w_u {}, w_e {}",
        num(t.duration),
        vec_str(&t.start.q, n),
        vec_str(&t.start.qd, n),
        num(t.w_u),
        num(t.w_e)
    );
    if let Some(r) = &t.reference {
        let profile = match r.profile {
            horizon_scenario::Profile::Linear => "linear",
            horizon_scenario::Profile::Cosine => "cosine",
        };
        let _ = writeln!(o, "  reference  tip {} -> {} ({profile})", pt_str(&r.from), pt_str(&r.to));
    }
    if s.obstacles.is_empty() {
        let _ = writeln!(o, "  obstacles  none");
    }
    for (j, ob) in s.obstacles.iter().enumerate() {
        let motion = if ob.path.is_empty() {
            "static".to_string()
        } else if ob.path.len() > 6 {
            // A long track (e.g. a CSV replay): first and last waypoint only.
            let (t0, p0) = ob.path[0];
            let (t1, p1) = ob.path[ob.path.len() - 1];
            format!(
                "moving along {} waypoints from {} at {} s to {} at {} s",
                ob.path.len(),
                pt_str(&p0),
                num(t0),
                pt_str(&p1),
                num(t1)
            )
        } else {
            let wps: Vec<String> = ob.path.iter().map(|(tt, p)| format!("{} at {} s", pt_str(p), num(*tt))).collect();
            format!("moving to {}", wps.join(", "))
        };
        let head = if j == 0 { "  obstacles  " } else { "             " };
        let _ = writeln!(o, "{head}{}: {} r {} {motion}", j + 1, pt_str(&ob.at), num(ob.radius));
    }
    let sv = &s.solver;
    let points = match (sv.nodes_only, sv.clearance_points) {
        (true, _) => "clearance at nodes only".to_string(),
        (false, None) => "adaptive clearance points".to_string(),
        (false, Some(p)) => format!("{p} extra clearance points per interval"),
    };
    let _ = writeln!(
        o,
        "  solver     {}, {} nodes, tolerance {:e}, {points}, at most {} iterations",
        sv.method.name(),
        sv.nodes,
        sv.tolerance,
        sv.max_iterations
    );
    if let (Some(r), Some(run)) = (&s.rhc, &s.run) {
        let _ = writeln!(
            o,
            "  rhc        prediction {} s, control {} s, {} nodes, window objective {}; run {} s",
            num(r.prediction),
            num(r.control),
            r.nodes,
            r.objective.name(),
            num(run.duration)
        );
        let c = r.controller;
        let _ = writeln!(
            o,
            "  controller law {}; LQR weights q {}, qd {}, r {}, step {} s{}",
            c.law.name(),
            num(c.lqr.q),
            num(c.lqr.qd),
            num(c.lqr.r),
            num(c.lqr.step),
            if c.law == horizon_scenario::TrackingLaw::PlannedGains {
                " (the planner sends gains)"
            } else {
                " (unused by this law)"
            }
        );
    }
    if start_cl.value.is_finite() {
        let goal = goal_cl
            .filter(|c| c.value.is_finite())
            .map(|c| format!(", goal at t = {} s {}", num(t.duration), clearance_str(c)))
            .unwrap_or_default();
        let _ = writeln!(o, "  clearance  start {}{goal}", clearance_str(start_cl));
    }
    for w in warnings {
        let _ = writeln!(o, "  warning    {w}");
    }
    if problems.is_empty() {
        let _ = writeln!(o, "  verdict    OK");
    } else {
        let _ = writeln!(
            o,
            "  verdict    IMPOSSIBLE ({} problem{}, see stderr)",
            problems.len(),
            if problems.len() == 1 { "" } else { "s" }
        );
    }
    o
}
