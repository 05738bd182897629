//! `horizon solve SCENARIO.toml [--method M] [--nodes N] [--out DIR] [--json]`:
//! one optimal control problem, solved and reported.
//!
//! Steps: load the file (an invalid file exits 2), pre-check it (an
//! impossible problem exits 1 before any solve), solve with the `[solver]`
//! section overridden by the command line, print the report (a table, or
//! one JSON object with `--json`), optionally write the trajectory, the
//! report and plots to `--out DIR`. Exit 0 when the solver succeeded, 3 when
//! it did not (the report is printed all the same).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use horizon_arm::{Arm, Joints, Point};
use horizon_ocp::{ClearanceMode, Method, Report, Sample, SolveOptions};
use horizon_scenario::Scenario;
use serde_json::{json, Value};

use crate::exit;
use crate::limits::{self, real, whole};

/// Exit status when the files loaded and the problem was posed, but the
/// solver did not succeed (its status goes to stderr).
pub const NOT_SOLVED: u8 = 3;

/// A transcription method on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum MethodArg {
    /// Trapezoidal collocation (the thesis's default).
    Trapezoidal,
    /// Hermite-Simpson collocation, separated form.
    HermiteSimpson,
    /// Global Legendre-Gauss-Lobatto pseudospectral collocation.
    Lgl,
    /// Discrete mechanics and optimal control (variational integrator).
    Dmoc,
}

impl From<MethodArg> for Method {
    fn from(m: MethodArg) -> Method {
        match m {
            MethodArg::Trapezoidal => Method::Trapezoidal,
            MethodArg::HermiteSimpson => Method::HermiteSimpson,
            MethodArg::Lgl => Method::Lgl,
            MethodArg::Dmoc => Method::Dmoc,
        }
    }
}

/// Solve one scenario's optimal control problem.
#[derive(clap::Args, Debug)]
#[command(
    about = "Solve one scenario's optimal control problem and report (table, JSON, CSV, plots)",
    long_about = "Solve one scenario's optimal control problem and report on the solution.\n\n\
The file is loaded and pre-checked first: an invalid file is an error naming the file, \
the key and what was expected (exit 2); an impossible problem (start inside an obstacle, \
goal out of reach, boundary conditions outside the limits) is reported before any solve \
(exit 1). The problem is then transcribed with the chosen method on N nodes (both ends \
included; the command line overrides the file's [solver] section), solved from the \
straight-line guess by the interior-point solver, and checked:\n\n  \
- max defect: the largest dynamics residual of the transcription;\n  \
- node clearance: the smallest clearance at the nodes (what the thesis checked); \
clearance is the normalised ellipse function h (0 on a link's ellipse, -1 at its centre, \
negative: the obstacle is inside);\n  \
- continuous clearance: the smallest clearance along the method's own interpolant, \
densely sampled (between the nodes too);\n  \
- replay: the planned torques integrated by the plant's RK4 integrator from the start \
state, compared with the planned states at the nodes.\n\n\
Clearance is imposed at the nodes and, by default, at an adaptive number of check points \
inside every interval with a refinement loop until the dense check is clean. \
--clearance-points K uses K fixed points per interval instead; --nodes-only checks the \
nodes only, as the thesis did (the motion may then pass through an obstacle between \
nodes: compare its node and continuous clearance).\n\n\
With --out DIR (created if needed) the command writes trajectory.csv (one row per node, \
header t,q1..qn,qd1..qdn,tau1..taun), dense.csv (the same columns on the interpolant), \
report.json (the --json object), joints.svg, torques.svg and workspace.svg (tip path, \
reference, obstacles and the link ellipses at six instants). Files are written under \
temporary names and renamed, so no half-written output is left behind.\n\n\
Examples:\n  \
horizon solve data/scenarios/s1.toml\n  \
horizon solve data/scenarios/s1.toml --method hermite-simpson --nodes 24 --out out/s1-hs\n  \
horizon solve data/scenarios/s1.toml --nodes-only        # the thesis's flaw: see continuous clearance\n  \
horizon solve data/scenarios/s4.toml --json | jq .objective\n\n\
Status almost_solved: the solver stopped at its acceptable level (scaled optimality error \
<= 1e-6 for 15 iterations in a row, constraint violation <= 1e-2) instead of the requested \
tolerance; it is a success (exit 0), said so in the table and on stderr, with the max \
violation beside it.\n\n\
Bounds (exit 2, naming the flag and the bound): --nodes 2 to 5000 (lgl: at most 200), \
--clearance-points 0 to 32 and (N - 1)·K <= 100000, --tolerance in [1e-12, 0.1], \
--max-iterations 1 to 10000 (the same as the file's [solver] keys; see docs/limits.md).\n\n\
Exit status: 0 solved (or almost_solved); 1 impossible problem (pre-check) or output could not be written; \
2 invalid file or command line (an --out that cannot be created too); 3 the solver did not succeed (the report is still printed, \
the status goes to stderr). For several methods and node counts, see `horizon compare`."
)]
pub struct Args {
    /// Scenario file (TOML).
    #[arg(value_name = "SCENARIO.toml")]
    pub scenario: PathBuf,
    /// Transcription method [default: the file's solver.method].
    #[arg(long, value_enum)]
    pub method: Option<MethodArg>,
    /// Number of nodes, both ends included: 2 to 5000 (lgl: 3 to 200; dmoc: at
    /// least 3) [default: the file's solver.nodes].
    #[arg(long, value_name = "N", allow_hyphen_values = true,
          value_parser = whole::<usize>(limits::MIN_NODES as u64, limits::MAX_SOLVER_NODES as u64, "a node count"))]
    pub nodes: Option<usize>,
    /// Check clearance at the nodes only (the thesis's formulation, for comparison).
    #[arg(long, conflicts_with = "clearance_points")]
    pub nodes_only: bool,
    /// K fixed clearance check points inside every interval instead of the
    /// adaptive count: 0 to 32, and (N − 1)·K at most 100000 in all.
    #[arg(long, value_name = "K", allow_hyphen_values = true,
          value_parser = whole::<usize>(0, limits::MAX_CLEARANCE_POINTS as u64, "a number of check points per interval"))]
    pub clearance_points: Option<usize>,
    /// Solver tolerance (scaled optimality error), in [1e-12, 0.1] [default:
    /// the file's solver.tolerance].
    #[arg(long, value_name = "TOL", allow_hyphen_values = true,
          value_parser = real(limits::MIN_TOLERANCE, false, limits::MAX_TOLERANCE, "a tolerance"))]
    pub tolerance: Option<f64>,
    /// Most solver iterations per solve, 1 to 10000 [default: the file's
    /// solver.max_iterations].
    #[arg(long, value_name = "N", allow_hyphen_values = true,
          value_parser = whole::<usize>(1, limits::MAX_ITERATIONS as u64, "an iteration count"))]
    pub max_iterations: Option<usize>,
    /// Write trajectory.csv, dense.csv, report.json and SVG plots into DIR.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print exactly one JSON object on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Print the solver's iterations to stderr.
    #[arg(long)]
    pub verbose: bool,
}

/// A failure before or outside the solve: the message (for stderr) and the exit status.
#[derive(Debug)]
pub struct Failure {
    /// The exit status ([`crate::exit`]).
    pub status: u8,
    /// The messages, one a line on stderr.
    pub messages: Vec<String>,
}

impl Failure {
    fn new(status: u8, message: impl Into<String>) -> Self {
        Failure { status, messages: vec![message.into()] }
    }
}

/// Loads and pre-checks a scenario file: exit 2 for an invalid file, 1 for an
/// impossible problem; every message names the file.
pub fn load_checked(file: &Path) -> Result<Scenario, Failure> {
    let s = horizon_scenario::load(file).map_err(|e| Failure::new(exit::BAD_INPUT, e.to_string()))?;
    if let Err(problems) = horizon_scenario::precheck(&s) {
        let mut messages: Vec<String> =
            problems.iter().map(|p| format!("{}: impossible problem: {p}", file.display())).collect();
        messages.push(format!("{}: not solved (the pre-check failed; see `horizon check`)", file.display()));
        return Err(Failure { status: exit::FAILED, messages });
    }
    Ok(s)
}

/// The solve options: the file's `[solver]` section, overridden by the command line.
pub fn options(s: &Scenario, args: &Args) -> Result<SolveOptions, Failure> {
    let mut o = SolveOptions::from_section(&s.solver);
    if let Some(m) = args.method {
        o.method = m.into();
    }
    if let Some(n) = args.nodes {
        o.nodes = n;
    }
    // The parser bounds --tolerance and --max-iterations (clap exits 2).
    if let Some(t) = args.tolerance {
        o.tolerance = t;
    }
    if let Some(i) = args.max_iterations {
        o.max_iterations = i;
    }
    if args.nodes_only {
        o.clearance.mode = ClearanceMode::NodesOnly;
    } else if let Some(k) = args.clearance_points {
        o.clearance.mode = ClearanceMode::Fixed(k);
    }
    o.verbose = args.verbose;
    let nodes_from = if args.nodes.is_some() { "--nodes" } else { "solver.nodes" };
    check_nodes(o.method, o.nodes, nodes_from)
        .map_err(|m| Failure::new(exit::BAD_INPUT, format!("{}: {m}", s.source.display())))?;
    if let ClearanceMode::Fixed(k) = o.clearance.mode {
        let total = o.nodes.saturating_sub(1).saturating_mul(k);
        if total > limits::MAX_CHECK_POINTS {
            return Err(Failure::new(
                exit::BAD_INPUT,
                format!(
                    "{}: --clearance-points {k} with {nodes_from} {}: expected at most {} check points in all ((N - 1) x K), got {total}",
                    s.source.display(),
                    o.nodes,
                    limits::MAX_CHECK_POINTS
                ),
            ));
        }
    }
    Ok(o)
}

/// Whether `method` accepts `nodes` nodes (at least [`horizon_ocp::min_nodes`],
/// at most [`limits::max_nodes`]); `what` names the setting.
pub fn check_nodes(method: Method, nodes: usize, what: &str) -> Result<(), String> {
    let (min, max) = (horizon_ocp::min_nodes(method), limits::max_nodes(method));
    if nodes < min {
        return Err(format!("{what}: {} needs at least {min} nodes, got {nodes}", method.name()));
    }
    if nodes > max {
        return Err(format!("{what}: {} takes at most {max} nodes, got {nodes}", method.name()));
    }
    Ok(())
}

/// What `almost_solved` means, for the table and stderr: the solver stopped
/// at its acceptable level, not at the requested tolerance. It counts as a
/// success (exit 0): the point is a near local optimum with its constraint
/// violation reported beside it.
pub fn almost_solved_note(o: &SolveOptions) -> String {
    let st = o.settings();
    format!(
        "the solver stopped at its acceptable level (scaled optimality error <= {} for {} iterations in a row, \
         constraint violation <= {}), not at the requested tolerance {}: a success, see max violation",
        limits::show_number(st.acceptable_tolerance),
        st.acceptable_iter,
        limits::show_number(st.acceptable_constr_viol_tol),
        limits::show_number(o.tolerance)
    )
}

/// Whether the solve ended `almost_solved`.
pub fn is_almost_solved(r: &Report) -> bool {
    r.status == horizon_nlp::Status::AlmostSolved
}

/// Solves with `options`; a problem that cannot be posed is exit 2, a solver
/// that cannot be set up (the file loaded and passed the pre-check) exit 3.
pub fn solve(s: &Scenario, options: &SolveOptions) -> Result<Report, Failure> {
    horizon_ocp::solve_scenario(s, options).map_err(|e| {
        let status = match e {
            horizon_ocp::OcpError::Invalid(_) => exit::BAD_INPUT,
            _ => NOT_SOLVED,
        };
        Failure::new(status, format!("{}: {e}", s.source.display()))
    })
}

/// Runs the command; returns the exit status.
pub fn run(args: &Args) -> u8 {
    match run_inner(args) {
        Ok(status) => status,
        Err(f) => {
            for m in &f.messages {
                eprintln!("error: {m}");
            }
            f.status
        }
    }
}

fn run_inner(args: &Args) -> Result<u8, Failure> {
    let s = load_checked(&args.scenario)?;
    let o = options(&s, args)?;
    // An --out that cannot be a directory is bad input, found before the solve.
    if let Some(dir) = &args.out {
        create_dir(dir).map_err(|e| Failure::new(exit::BAD_INPUT, e))?;
    }
    let r = solve(&s, &o)?;
    let json = report_json(&s, &args.scenario, &o, &r);
    if let Some(dir) = &args.out {
        write_outputs(dir, &s, &r, &json).map_err(|e| Failure::new(exit::FAILED, e))?;
    }
    if args.json {
        println!("{json}");
    } else {
        print!("{}", table(&s, &args.scenario, &o, &r, args.out.as_deref()));
    }
    if r.is_success() {
        if is_almost_solved(&r) {
            eprintln!("note: {}: almost_solved: {}", args.scenario.display(), almost_solved_note(&o));
        }
        Ok(exit::OK)
    } else {
        eprintln!(
            "error: {}: the solver did not succeed: status {} after {} iterations (max violation {:.2e})",
            args.scenario.display(),
            status_name(&r),
            r.iterations,
            r.max_violation
        );
        Ok(NOT_SOLVED)
    }
}

// ------------------------------------------------------------ report

/// The solver status as a snake_case name (`solved`, `almost_solved`, `max_iterations`, …).
pub fn status_name(r: &Report) -> String {
    snake_case(&format!("{:?}", r.status))
}

/// `AlmostSolved` → `almost_solved`: a status's `Debug` name as the
/// snake_case name the commands print.
pub fn snake_case(debug: &str) -> String {
    let mut out = String::new();
    for (i, c) in debug.chars().enumerate() {
        if c.is_uppercase() {
            if i > 0 {
                out.push('_');
            }
            out.extend(c.to_lowercase());
        } else {
            out.push(c);
        }
    }
    out
}

/// The clearance mode's name and its fixed point count.
pub fn clearance_mode(o: &SolveOptions) -> (&'static str, Option<usize>) {
    match o.clearance.mode {
        ClearanceMode::NodesOnly => ("nodes-only", None),
        ClearanceMode::Fixed(k) => ("fixed", Some(k)),
        ClearanceMode::Adaptive => ("adaptive", None),
    }
}

fn ms(r: &Report) -> f64 {
    r.solve_time.as_secs_f64() * 1e3
}

/// JSON number or null (JSON has no infinity or NaN).
fn num(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

/// The report as one JSON object (`--json`, `report.json`).
pub fn report_json(s: &Scenario, file: &Path, o: &SolveOptions, r: &Report) -> Value {
    let (mode, points) = clearance_mode(o);
    let e = &r.evaluations;
    json!({
        "scenario": s.name,
        "file": file.display().to_string(),
        "method": r.method_name(),
        "nodes": r.nodes,
        "status": status_name(r),
        "success": r.is_success(),
        "objective": num(r.objective),
        "iterations": r.iterations,
        "rounds": r.rounds,
        "solve_ms": ms(r),
        "pipeline_ms": r.pipeline_time.as_secs_f64() * 1e3,
        "max_defect": num(r.max_defect),
        "max_violation": num(r.max_violation),
        "min_clearance": num(r.continuous_clearance),
        "node_clearance": num(r.node_clearance),
        "continuous_clearance": num(r.continuous_clearance),
        "clearance_mode": mode,
        "clearance_points": points,
        "check_points": r.check_points,
        "clearance_rows": r.clearance_rows,
        "evaluations": {
            "objective": e.objective,
            "gradient": e.gradient,
            "constraints": e.constraints,
            "jacobian": e.jacobian,
            "hessian": e.hessian,
        },
        "variables": r.num_vars,
        "constraints": r.num_cons,
        "jacobian_nnz": r.jacobian_nnz,
        "hessian_nnz": r.hessian_nnz,
        "replay_q_error": num(r.replay.q_error),
        "replay_qd_error": num(r.replay.qd_error),
        "replay_clearance": num(r.replay.clearance),
        "tolerance": o.tolerance,
        "max_iterations": o.max_iterations,
        "duration": s.task.duration,
        "links": s.arm.n(),
    })
}

fn sci(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.2e}")
    } else {
        format!("{x}")
    }
}

fn fixed(x: f64, digits: usize) -> String {
    if x.is_finite() {
        format!("{x:.digits$}")
    } else {
        format!("{x}")
    }
}

/// The human report: the thesis's Table 5.1 fields and more.
pub fn table(s: &Scenario, file: &Path, o: &SolveOptions, r: &Report, out: Option<&Path>) -> String {
    let (mode, points) = clearance_mode(o);
    let mode = match points {
        Some(k) => format!("{mode}, {k} points per interval"),
        None => mode.to_string(),
    };
    let e = &r.evaluations;
    let mut t = String::new();
    let mut row = |k: &str, v: String| {
        let _ = writeln!(t, "  {k:<22} {v}");
    };
    let mut head = format!("{}: \"{}\"\n", file.display(), s.name);
    row("method", r.method_name().to_string());
    row("nodes", format!("{} ({} intervals, T = {} s)", r.nodes, r.nodes.saturating_sub(1), s.task.duration));
    row(
        "status",
        if is_almost_solved(r) {
            format!("{}  ({})", status_name(r), almost_solved_note(o))
        } else {
            format!("{}{}", status_name(r), if r.is_success() { "" } else { "  (NOT SOLVED)" })
        },
    );
    row("objective", fixed(r.objective, 6));
    row("iterations", format!("{} ({} solve{})", r.iterations, r.rounds, if r.rounds == 1 { "" } else { "s" }));
    row(
        "evaluations",
        format!(
            "f {}, grad f {}, g {}, jac g {}, hess L {}",
            e.objective, e.gradient, e.constraints, e.jacobian, e.hessian
        ),
    );
    row("NLP variables", r.num_vars.to_string());
    row(
        "NLP constraints",
        format!("{} ({} clearance rows, {} check points between nodes)", r.num_cons, r.clearance_rows, r.check_points),
    );
    row("Jacobian / Hessian nnz", format!("{} / {}", r.jacobian_nnz, r.hessian_nnz));
    row("max defect", sci(r.max_defect));
    row("max violation", sci(r.max_violation));
    row("clearance mode", mode);
    row(
        "node clearance",
        format!(
            "{} (min over the nodes; normalised h: 0 on a link's ellipse, -1 at its centre)",
            fixed(r.node_clearance, 6)
        ),
    );
    row(
        "continuous clearance",
        format!(
            "{} (min over the interpolant, densely sampled){}",
            fixed(r.continuous_clearance, 6),
            if r.continuous_clearance < -1e-4 { "  PASSES THROUGH AN OBSTACLE" } else { "" }
        ),
    );
    row(
        "replay error",
        format!(
            "q {} rad, qd {} rad/s (planned torques through the plant's RK4)",
            sci(r.replay.q_error),
            sci(r.replay.qd_error)
        ),
    );
    row("replay clearance", format!("{} (min along the replayed motion)", fixed(r.replay.clearance, 6)));
    row(
        "solve time",
        format!(
            "{:.1} ms in the solver; {:.1} ms with setup and refinement checks",
            ms(r),
            r.pipeline_time.as_secs_f64() * 1e3
        ),
    );
    if let Some(dir) = out {
        row(
            "output",
            format!(
                "{}/ (trajectory.csv, dense.csv, report.json, joints.svg, torques.svg, workspace.svg)",
                dir.display()
            ),
        );
    }
    head.push_str(&t);
    head
}

// ------------------------------------------------------------ files

/// The CSV header `t,q1..qn,qd1..qdn,tau1..taun`.
pub fn csv_header(n: usize) -> String {
    let mut cols = vec!["t".to_string()];
    for name in ["q", "qd", "tau"] {
        cols.extend((1..=n).map(|i| format!("{name}{i}")));
    }
    cols.join(",")
}

/// Samples as CSV (header and one row each).
pub fn csv(samples: &[Sample], n: usize) -> String {
    let mut out = csv_header(n);
    out.push('\n');
    for s in samples {
        let mut cols = vec![format!("{}", s.t)];
        for v in [&s.q, &s.qd, &s.tau] {
            cols.extend(v.iter().take(n).map(|x| format!("{x}")));
        }
        out.push_str(&cols.join(","));
        out.push('\n');
    }
    out
}

/// Writes `contents` to `dir/name` through a temporary file and a rename.
pub fn write_atomic(path: &Path, contents: &str) -> Result<(), String> {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp"));
    let result = std::fs::write(&tmp, contents).and_then(|()| std::fs::rename(&tmp, path));
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        format!("{}: cannot write: {e}", path.display())
    })
}

/// Creates `dir` (and its parents).
pub fn create_dir(dir: &Path) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: cannot create the output directory: {e}", dir.display()))
}

/// Indices of `count` instants spread evenly over `len` samples, both ends included.
pub fn instants(len: usize, count: usize) -> Vec<usize> {
    if len == 0 {
        return vec![];
    }
    let count = count.clamp(1, len);
    if count == 1 {
        return vec![0];
    }
    (0..count).map(|k| (k * (len - 1) + (count - 1) / 2) / (count - 1)).collect()
}

/// trajectory.csv, dense.csv, report.json and the three SVG plots.
pub fn write_outputs(dir: &Path, s: &Scenario, r: &Report, json: &Value) -> Result<(), String> {
    create_dir(dir)?;
    let n = s.arm.n();
    write_atomic(&dir.join("trajectory.csv"), &csv(&r.trajectory, n))?;
    write_atomic(&dir.join("dense.csv"), &csv(&r.dense, n))?;
    let pretty = serde_json::to_string_pretty(json).map_err(|e| e.to_string())?;
    write_atomic(&dir.join("report.json"), &(pretty + "\n"))?;
    plots(dir, s, r).map_err(|e| e.to_string())
}

fn plots(dir: &Path, s: &Scenario, r: &Report) -> Result<(), horizon_plot::PlotError> {
    let samples = if r.dense.len() >= 2 { &r.dense } else { &r.trajectory };
    let t: Vec<f64> = samples.iter().map(|x| x.t).collect();
    let q: Vec<Joints> = samples.iter().map(|x| x.q).collect();
    let qd: Vec<Joints> = samples.iter().map(|x| x.qd).collect();
    let tau: Vec<Joints> = samples.iter().map(|x| x.tau).collect();
    let m = horizon_plot::Motion { t: &t, q: &q, qd: &qd, tau: &tau };
    let arm: &Arm = &s.arm;
    let what = format!("{} — {}, N = {}", short_name(&s.name), r.method_name(), r.nodes);
    horizon_plot::joint_plot(&dir.join("joints.svg"), &format!("Joints: {what}"), arm, &m)?;
    horizon_plot::torque_plot(&dir.join("torques.svg"), &format!("Torques: {what}"), arm, &m)?;
    let reference: Option<Vec<Point>> = s
        .task
        .reference
        .map(|rf| (0..=100).map(|k| rf.position(s.task.duration * k as f64 / 100.0, s.task.duration)).collect());
    let track = |time: f64| s.obstacles_at(time);
    horizon_plot::workspace_plot(
        &dir.join("workspace.svg"),
        &format!("Workspace: {what}"),
        arm,
        &m,
        &track,
        reference.as_deref(),
        &instants(t.len(), 6),
        None,
    )
}

/// The scenario name up to its first colon ("S1: tracking …" → "S1").
pub fn short_name(name: &str) -> &str {
    name.split(':').next().unwrap_or(name).trim()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_expands_per_joint() {
        assert_eq!(csv_header(2), "t,q1,q2,qd1,qd2,tau1,tau2");
        assert_eq!(csv_header(3), "t,q1,q2,q3,qd1,qd2,qd3,tau1,tau2,tau3");
    }

    #[test]
    fn instants_cover_both_ends() {
        assert_eq!(instants(11, 6), vec![0, 2, 4, 6, 8, 10]);
        assert_eq!(instants(3, 6), vec![0, 1, 2]);
        assert_eq!(instants(221, 6).last(), Some(&220));
        assert_eq!(instants(1, 6), vec![0]);
    }
}
