//! `horizon compare SCENARIO.toml... [--methods M,...] [--nodes N,...]
//! [--reference-method M] [--reference-nodes N] [--out DIR] [--json]`:
//! every method at every node count against one fine reference solution.
//!
//! For each scenario a reference is solved first (by default Hermite-Simpson
//! on 128, 96 and 72 nodes, keeping the finest in the lowest optimum: from the
//! straight-line guess a fine grid can end in a worse local optimum — S1
//! with Hermite-Simpson on 80 or more nodes goes around the obstacle the
//! expensive way, J ≈ 1.66–1.72 instead of 0.4645). Then each method at each N is solved from the straight-line
//! guess and compared with it: the relative objective error, the largest
//! joint-angle difference from the reference along the method's own
//! interpolant, and the replay error (the planned torques integrated by the
//! plant's RK4 integrator, against the planned states at the nodes) — the
//! last one is the honest accuracy measure, because it does not depend on
//! which quadrature a method uses for its cost.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use horizon_ocp::{Method, Report, Sample, SolveOptions};
use horizon_scenario::Scenario;
use plotters::prelude::*;
use serde_json::{json, Value};

use super::solve::{self as solve_cmd, check_nodes, status_name, MethodArg, NOT_SOLVED};
use crate::exit;
use crate::limits::{self, whole};

/// Compare the transcription methods on scenarios, against a fine reference solution.
#[derive(clap::Args, Debug)]
#[command(
    about = "Compare the transcription methods over node counts against a fine reference solution",
    long_about = "Compare the transcription methods over node counts against a fine reference solution.\n\n\
For each scenario (default: S1 and S4, paths relative to the repository root), a \
reference is solved first — by default Hermite-Simpson on 128 nodes (or twice the \
largest --nodes value, if that is more) and on up to two successive 3/4 fractions above the \
largest --nodes (96 and 72), keeping the finest of those in the optimum of the lowest \
objective: from the straight-line guess \
a fine grid can end in a worse local optimum (S1 on 80 or more nodes goes around the \
obstacle the expensive way). --reference-nodes N solves on N nodes only. Then every method is solved at every node count, from the straight-line \
guess with the scenario's clearance settings, and reported with:\n\n  \
- objective and its relative error |J − J_ref| / |J_ref|;\n  \
- q error vs ref: max |q(t) − q_ref(t)| along the method's own interpolant (rad);\n  \
- replay error: the planned torques integrated by the plant's RK4 integrator from the \
start state, max |q − q_plan| over the nodes (rad) — what a robot following the plan \
open-loop would see, independent of each method's cost quadrature;\n  \
- node and continuous clearance, iterations and solve time.\n\n\
A solve more than 0.5 rad away from the reference went around the obstacle differently: \
it is marked \"other optimum\" (its errors measure that, not the discretisation) and left \
out of the plot.\n\n\
Output: a Markdown table per scenario on stdout (or one JSON object with --json). With \
--out DIR: compare.csv (one row per scenario x method x N) and, per scenario, \
<stem>.svg with the objective error, the q error vs the reference and the replay error \
against N per method (log-log).\n\n\
Examples:\n  \
horizon compare\n  \
horizon compare data/scenarios/s1.toml --methods trapezoidal,dmoc --nodes 8,16,32\n  \
horizon compare data/scenarios/s4.toml --reference-method lgl --reference-nodes 64 --out out/cmp\n  \
horizon compare --json | jq '.scenarios[0].results[] | [.method, .nodes, .replay_q_error]'\n\n\
Bounds (exit 2, naming the flag and the bound): --nodes at most 32 counts, each from 2 to \
2500 (lgl: at most 200), --reference-nodes 2 to 5000 (lgl: at most 200).\n\n\
Exit status: 0 all references solved (a compared solve that fails is a result: it is \
marked in the table and reported on stderr); 1 impossible problem or output not written; \
2 invalid file or command line; 3 a reference solve did not succeed."
)]
pub struct Args {
    /// Scenario files (TOML).
    #[arg(value_name = "SCENARIO.toml", default_values = ["data/scenarios/s1.toml", "data/scenarios/s4.toml"])]
    pub scenarios: Vec<PathBuf>,
    /// Methods to compare.
    #[arg(long, value_enum, value_delimiter = ',', default_values = ["trapezoidal", "hermite-simpson", "lgl", "dmoc"])]
    pub methods: Vec<MethodArg>,
    /// Node counts to compare (both ends included): at most 32 counts, each
    /// from 2 to 2500 (the default reference solves on twice the largest; lgl:
    /// at most 200; lgl and dmoc: at least 3).
    #[arg(long, value_name = "N,...", value_delimiter = ',', default_values = ["8", "12", "16", "24", "32", "48", "64"],
          allow_hyphen_values = true,
          value_parser = whole::<usize>(limits::MIN_NODES as u64, limits::MAX_COMPARE_NODES as u64, "a node count"))]
    pub nodes: Vec<usize>,
    /// Method of the reference solution.
    #[arg(long, value_enum, default_value = "hermite-simpson")]
    pub reference_method: MethodArg,
    /// Nodes of the reference solution [default: the best of max(128, 2 x the largest --nodes)
    /// and up to two successive 3/4 fractions above the largest --nodes]; 2 to
    /// 5000 (lgl: at most 200).
    #[arg(long, value_name = "N", allow_hyphen_values = true,
          value_parser = whole::<usize>(limits::MIN_NODES as u64, limits::MAX_SOLVER_NODES as u64, "a node count"))]
    pub reference_nodes: Option<usize>,
    /// Check clearance at the nodes only (the thesis's formulation) in every solve.
    #[arg(long)]
    pub nodes_only: bool,
    /// Write compare.csv and one SVG plot per scenario into DIR.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print exactly one JSON object on stdout instead of the tables.
    #[arg(long)]
    pub json: bool,
    /// Print a line per solve to stderr as it finishes.
    #[arg(long, short)]
    pub verbose: bool,
}

/// One method at one node count.
#[derive(Clone, Debug)]
pub struct Row {
    /// The transcription method.
    pub method: Method,
    /// Its node count.
    pub nodes: usize,
    /// The solver's status, snake_case as `horizon solve` prints it.
    pub status: String,
    /// Whether the solve succeeded (solved or almost solved).
    pub success: bool,
    /// The objective value J.
    pub objective: f64,
    /// |J − J_ref| / |J_ref|.
    pub objective_error: f64,
    /// max |q(t) − q_ref(t)| over the method's dense interpolant (rad).
    pub q_error: f64,
    /// Replay error: the planned torques integrated by the plant's RK4 from
    /// the start state, max |q − q_plan| over the nodes (rad).
    pub replay_q_error: f64,
    /// The same replay's max |q̇ − q̇_plan| over the nodes (rad/s).
    pub replay_qd_error: f64,
    /// Smallest clearance at the nodes (m).
    pub node_clearance: f64,
    /// Smallest clearance along the dense interpolant (m).
    pub continuous_clearance: f64,
    /// Interior-point iterations.
    pub iterations: usize,
    /// Wall time of the solve (ms).
    pub solve_ms: f64,
}

/// One scenario's comparison.
pub struct ScenarioResult {
    /// The scenario file.
    pub file: PathBuf,
    /// The scenario it holds.
    pub scenario: Scenario,
    /// The fine reference solution every row is compared with.
    pub reference: Report,
    /// Every reference candidate tried: (nodes, status, objective).
    pub candidates: Vec<(usize, String, f64)>,
    /// One row per method and node count.
    pub rows: Vec<Row>,
}

/// A compared solve further than this from the reference (max |q − q_ref|,
/// rad) went around the obstacle differently: another local optimum.
/// (Coarse grids of the same optimum stay well below: S4 with LGL on 8 nodes
/// is 0.26 rad off; S1's other optimum is 2.5 rad off.)
pub const OTHER_OPTIMUM: f64 = 0.5;

/// Runs the command; returns the exit status.
pub fn run(args: &Args) -> u8 {
    match run_inner(args) {
        Ok(s) => s,
        Err((status, messages)) => {
            for m in messages {
                eprintln!("error: {m}");
            }
            status
        }
    }
}

fn options_for(s: &Scenario, method: Method, nodes: usize, nodes_only: bool) -> SolveOptions {
    let mut o = SolveOptions::from_section(&s.solver);
    o.method = method;
    o.nodes = nodes;
    if nodes_only {
        o.clearance.mode = horizon_ocp::ClearanceMode::NodesOnly;
    }
    o
}

fn run_inner(args: &Args) -> Result<u8, (u8, Vec<String>)> {
    let bad = |m: String| (exit::BAD_INPUT, vec![m]);
    if args.nodes.is_empty() {
        return Err(bad("--nodes: expected at least one node count".into()));
    }
    let methods: Vec<Method> = dedup(args.methods.iter().map(|&m| m.into()).collect());
    let mut nodes = args.nodes.clone();
    nodes.sort_unstable();
    nodes.dedup();
    if nodes.len() > limits::MAX_COMPARE_COUNTS {
        return Err(bad(format!(
            "--nodes: expected at most {} node counts, got {}",
            limits::MAX_COMPARE_COUNTS,
            nodes.len()
        )));
    }
    for &m in &methods {
        check_nodes(m, nodes[0], "--nodes").map_err(bad)?;
        check_nodes(m, nodes[nodes.len() - 1], "--nodes").map_err(bad)?;
    }
    let ref_method: Method = args.reference_method.into();
    let candidates = reference_candidates(args.reference_nodes, nodes[nodes.len() - 1]);
    for &c in &candidates {
        let what = if args.reference_nodes.is_some() {
            "--reference-nodes".to_string()
        } else {
            format!(
                "the reference (on max(128, 2 x the largest --nodes) = {} nodes; give --reference-nodes)",
                candidates[0]
            )
        };
        check_nodes(ref_method, c, &what).map_err(bad)?;
    }

    // Load and pre-check every file before any solve.
    let mut scenarios = Vec::new();
    for f in &args.scenarios {
        let s = solve_cmd::load_checked(f).map_err(|e| (e.status, e.messages))?;
        scenarios.push((f.clone(), s));
    }
    if let Some(dir) = &args.out {
        solve_cmd::create_dir(dir).map_err(|e| (exit::BAD_INPUT, vec![e]))?;
    }

    let mut status = exit::OK;
    let mut results = Vec::new();
    for (file, s) in scenarios {
        // The reference: the finest candidate in the optimum of the lowest
        // objective (from the straight-line guess a fine grid can land in a
        // worse local optimum; within one optimum the candidates differ by
        // their discretisation error only, far below 1 %).
        let mut refs = Vec::new();
        let mut tried = Vec::new();
        for &c in &candidates {
            let r = solve_cmd::solve(&s, &options_for(&s, ref_method, c, args.nodes_only))
                .map_err(|e| (e.status, e.messages))?;
            if args.verbose {
                eprintln!(
                    "{}: reference {} N={}: {} J={:.8}",
                    file.display(),
                    ref_method.name(),
                    c,
                    status_name(&r),
                    r.objective
                );
            }
            tried.push((c, status_name(&r), r.objective));
            refs.push(r);
        }
        let reference = pick_reference(refs);
        let ref_nodes = reference.nodes;
        if !reference.is_success() {
            eprintln!(
                "error: {}: the reference solve ({}, N = {}) did not succeed: status {}; errors against it are meaningless",
                file.display(),
                ref_method.name(),
                ref_nodes,
                status_name(&reference)
            );
            status = NOT_SOLVED;
        }
        let mut rows = Vec::new();
        for &m in &methods {
            for &n in &nodes {
                let r = solve_cmd::solve(&s, &options_for(&s, m, n, args.nodes_only))
                    .map_err(|e| (e.status, e.messages))?;
                let row = compare_row(&r, &reference, s.arm.n());
                if args.verbose {
                    eprintln!(
                        "{}: {} N={}: {} J={:.6} replay={:.2e} {:.0} ms",
                        file.display(),
                        m.name(),
                        n,
                        row.status,
                        row.objective,
                        row.replay_q_error,
                        row.solve_ms
                    );
                }
                if !row.success {
                    eprintln!(
                        "warning: {}: {} with N = {} did not succeed: status {}",
                        file.display(),
                        m.name(),
                        n,
                        row.status
                    );
                }
                rows.push(row);
            }
        }
        let others = rows.iter().filter(|r| r.success && r.q_error > OTHER_OPTIMUM).count();
        if others > 0 {
            eprintln!(
                "warning: {}: {others} solve(s) ended in another local optimum than the reference (max |q - q_ref| > {OTHER_OPTIMUM} rad); \
                 they are marked and left out of the plot",
                file.display()
            );
        }
        results.push(ScenarioResult { file, scenario: s, reference, candidates: tried, rows });
    }

    if let Some(dir) = &args.out {
        write_outputs(dir, &results).map_err(|e| (exit::FAILED, vec![e]))?;
    }
    if args.json {
        println!("{}", to_json(&results, ref_method, args.nodes_only));
    } else {
        print!("{}", markdown(&results, ref_method, args.nodes_only, args.out.as_deref()));
    }
    Ok(status)
}

/// Reference node counts to try: the given one, or max(128, 2 × largest)
/// and up to two successive ¾ fractions while above the largest compared N.
pub fn reference_candidates(given: Option<usize>, largest: usize) -> Vec<usize> {
    if let Some(n) = given {
        return vec![n];
    }
    let mut c = 128.max(2 * largest);
    let mut out = vec![c];
    while out.len() < 3 {
        c = c * 3 / 4;
        if c <= largest {
            break;
        }
        out.push(c);
    }
    out
}

/// The finest successful report whose objective is within 1 % of the lowest
/// successful one (or the first report if none succeeded).
pub fn pick_reference(mut refs: Vec<Report>) -> Report {
    let best = refs.iter().filter(|r| r.is_success()).map(|r| r.objective).fold(f64::INFINITY, f64::min);
    let pick = refs
        .iter()
        .enumerate()
        .filter(|(_, r)| r.is_success() && r.objective <= best + 1e-2 * best.abs())
        .max_by_key(|(_, r)| r.nodes)
        .map_or(0, |(i, _)| i);
    refs.swap_remove(pick)
}

fn dedup(v: Vec<Method>) -> Vec<Method> {
    let mut out = Vec::new();
    for m in v {
        if !out.contains(&m) {
            out.push(m);
        }
    }
    out
}

/// q of a dense trajectory at time t (linear between samples).
fn q_at(samples: &[Sample], t: f64, n: usize) -> Vec<f64> {
    let i = samples.partition_point(|s| s.t < t);
    if i == 0 {
        return samples[0].q.iter().take(n).copied().collect();
    }
    if i >= samples.len() {
        return samples[samples.len() - 1].q.iter().take(n).copied().collect();
    }
    let (a, b) = (&samples[i - 1], &samples[i]);
    let s = if b.t > a.t { (t - a.t) / (b.t - a.t) } else { 0.0 };
    (0..n).map(|j| a.q[j] + s * (b.q[j] - a.q[j])).collect()
}

/// max |q(t) − q_ref(t)| over r's dense samples.
pub fn q_error(r: &Report, reference: &Report, n: usize) -> f64 {
    if reference.dense.is_empty() {
        return f64::NAN;
    }
    let mut e = 0.0f64;
    for s in &r.dense {
        let qr = q_at(&reference.dense, s.t, n);
        for (a, b) in s.q.iter().zip(&qr) {
            let d = (a - b).abs();
            if d.is_nan() {
                return f64::NAN;
            }
            e = e.max(d);
        }
    }
    e
}

/// The comparison of one solve with the reference (`n` joints).
pub fn compare_row(r: &Report, reference: &Report, n: usize) -> Row {
    Row {
        method: r.method,
        nodes: r.nodes,
        status: status_name(r),
        success: r.is_success(),
        objective: r.objective,
        objective_error: (r.objective - reference.objective).abs() / reference.objective.abs().max(1e-300),
        q_error: q_error(r, reference, n),
        replay_q_error: r.replay.q_error,
        replay_qd_error: r.replay.qd_error,
        node_clearance: r.node_clearance,
        continuous_clearance: r.continuous_clearance,
        iterations: r.iterations,
        solve_ms: r.solve_time.as_secs_f64() * 1e3,
    }
}

// ------------------------------------------------------------ output

fn sci(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.2e}")
    } else {
        format!("{x}")
    }
}

fn fixed(x: f64, d: usize) -> String {
    if x.is_finite() {
        format!("{x:.d$}")
    } else {
        format!("{x}")
    }
}

fn num(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

fn reference_line(res: &ScenarioResult, m: Method) -> String {
    let r = &res.reference;
    let mut line = format!(
        "Reference: {} on {} nodes ({}): objective {}, replay error {} rad, continuous clearance {}, {:.0} ms.",
        m.name(),
        r.nodes,
        status_name(r),
        fixed(r.objective, 8),
        sci(r.replay.q_error),
        fixed(r.continuous_clearance, 5),
        r.solve_time.as_secs_f64() * 1e3
    );
    if res.candidates.len() > 1 {
        let tried: Vec<String> =
            res.candidates.iter().map(|(n, st, j)| format!("N = {n}: {} ({st})", fixed(*j, 6))).collect();
        let _ = write!(
            line,
            " Tried {}; kept the finest in the optimum of the lowest objective (from the straight-line guess a fine grid \
             can end in a worse local optimum).",
            tried.join(", ")
        );
    }
    line
}

/// The Markdown report.
pub fn markdown(results: &[ScenarioResult], m: Method, nodes_only: bool, out: Option<&Path>) -> String {
    let mut o = String::new();
    for res in results {
        let _ = writeln!(o, "## {} ({})\n", res.scenario.name, res.file.display());
        let _ = writeln!(o, "{}", reference_line(res, m));
        if nodes_only {
            let _ = writeln!(o, "Clearance at the nodes only (--nodes-only) in every solve.");
        }
        let _ = writeln!(o);
        let _ = writeln!(
            o,
            "| method | N | status | objective | objective error | q error vs ref (rad) | replay q error (rad) | replay qd error (rad/s) | node clearance | continuous clearance | iterations | solve (ms) |"
        );
        let _ = writeln!(o, "|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
        for r in &res.rows {
            let _ = writeln!(
                o,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.0} |",
                r.method.name(),
                r.nodes,
                match (r.success, r.q_error > OTHER_OPTIMUM) {
                    (false, _) => format!("**{}**", r.status),
                    (true, true) => format!("{} (other optimum)", r.status),
                    (true, false) => r.status.clone(),
                },
                fixed(r.objective, 6),
                sci(r.objective_error),
                sci(r.q_error),
                sci(r.replay_q_error),
                sci(r.replay_qd_error),
                fixed(r.node_clearance, 5),
                fixed(r.continuous_clearance, 5),
                r.iterations,
                r.solve_ms
            );
        }
        let _ = writeln!(o);
    }
    let _ = writeln!(
        o,
        "Objective error: |J - J_ref| / |J_ref|. q error vs ref: max |q(t) - q_ref(t)| along the method's interpolant. \
         Replay error: planned torques integrated by the plant's RK4, max |q - q_plan| over the nodes. \
         Other optimum: max |q - q_ref| > {OTHER_OPTIMUM} rad, the solve went around the obstacle differently \
         (its errors measure that, not the discretisation)."
    );
    if let Some(dir) = out {
        let _ = writeln!(o, "\nWritten: {}/compare.csv and one SVG per scenario.", dir.display());
    }
    o
}

fn row_json(r: &Row) -> Value {
    json!({
        "method": r.method.name(),
        "nodes": r.nodes,
        "status": r.status,
        "success": r.success,
        "objective": num(r.objective),
        "objective_error": num(r.objective_error),
        "q_error": num(r.q_error),
        "other_optimum": r.success && r.q_error > OTHER_OPTIMUM,
        "replay_q_error": num(r.replay_q_error),
        "replay_qd_error": num(r.replay_qd_error),
        "node_clearance": num(r.node_clearance),
        "continuous_clearance": num(r.continuous_clearance),
        "iterations": r.iterations,
        "solve_ms": r.solve_ms,
    })
}

/// The JSON report (`--json`).
pub fn to_json(results: &[ScenarioResult], m: Method, nodes_only: bool) -> Value {
    json!({
        "reference_method": m.name(),
        "clearance_mode": if nodes_only { "nodes-only" } else { "file" },
        "scenarios": results.iter().map(|res| json!({
            "scenario": res.scenario.name,
            "file": res.file.display().to_string(),
            "reference": {
                "method": m.name(),
                "nodes": res.reference.nodes,
                "candidates": res.candidates.iter().map(|(n, st, j)| json!({"nodes": n, "status": st, "objective": num(*j)})).collect::<Vec<_>>(),
                "status": status_name(&res.reference),
                "success": res.reference.is_success(),
                "objective": num(res.reference.objective),
                "replay_q_error": num(res.reference.replay.q_error),
                "continuous_clearance": num(res.reference.continuous_clearance),
                "solve_ms": res.reference.solve_time.as_secs_f64() * 1e3,
            },
            "results": res.rows.iter().map(row_json).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
    })
}

fn csv_text(results: &[ScenarioResult]) -> String {
    let mut o = String::from(
        "scenario,file,method,nodes,status,success,other_optimum,objective,objective_error,q_error,replay_q_error,replay_qd_error,node_clearance,continuous_clearance,iterations,solve_ms\n",
    );
    for res in results {
        let name = solve_cmd::short_name(&res.scenario.name).replace(',', ";");
        for r in &res.rows {
            let _ = writeln!(
                o,
                "{name},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{:.3}",
                res.file.display().to_string().replace(',', ";"),
                r.method.name(),
                r.nodes,
                r.status,
                r.success,
                r.success && r.q_error > OTHER_OPTIMUM,
                r.objective,
                r.objective_error,
                r.q_error,
                r.replay_q_error,
                r.replay_qd_error,
                r.node_clearance,
                r.continuous_clearance,
                r.iterations,
                r.solve_ms
            );
        }
    }
    o
}

fn write_outputs(dir: &Path, results: &[ScenarioResult]) -> Result<(), String> {
    solve_cmd::write_atomic(&dir.join("compare.csv"), &csv_text(results))?;
    let mut used = Vec::new();
    for res in results {
        let stem = res.file.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "scenario".into());
        let mut name = stem.clone();
        let mut k = 2;
        while used.contains(&name) {
            name = format!("{stem}-{k}");
            k += 1;
        }
        used.push(name.clone());
        let path = dir.join(format!("{name}.svg"));
        let tmp = dir.join(format!(".{name}.svg.tmp"));
        let result = chart(&tmp, res).and_then(|()| std::fs::rename(&tmp, &path).map_err(|e| e.to_string()));
        if let Err(e) = result {
            let _ = std::fs::remove_file(&tmp);
            return Err(format!("{}: cannot write the plot: {e}", path.display()));
        }
    }
    Ok(())
}

const COLORS: [RGBColor; 4] =
    [RGBColor(31, 119, 180), RGBColor(255, 127, 14), RGBColor(44, 160, 44), RGBColor(214, 39, 40)];

fn color(m: Method) -> RGBColor {
    COLORS[Method::ALL.iter().position(|&x| x == m).unwrap_or(0) % COLORS.len()]
}

/// Error measures against N per method, log-log, one panel each.
fn chart(path: &Path, res: &ScenarioResult) -> Result<(), String> {
    type Pick = fn(&Row) -> f64;
    let panels: [(&str, Pick); 3] = [
        ("objective error |J - J_ref|/|J_ref|", |r| r.objective_error),
        ("q error vs reference (rad)", |r| r.q_error),
        ("replay q error (rad)", |r| r.replay_q_error),
    ];
    let e = |e: &dyn std::fmt::Display| e.to_string();
    let root = SVGBackend::new(path, (1500, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let title = format!(
        "{} — vs N (reference {} N = {}; solves in its optimum)",
        solve_cmd::short_name(&res.scenario.name),
        res.reference.method_name(),
        res.reference.nodes
    );
    let root = root.titled(&title, ("sans-serif", 20)).map_err(|x| e(&x))?;
    let areas = root.split_evenly((1, 3));
    let ok: Vec<&Row> = res.rows.iter().filter(|r| r.success && r.q_error <= OTHER_OPTIMUM).collect();
    let n_lo = res.rows.iter().map(|r| r.nodes).min().unwrap_or(2) as f64;
    let n_hi = res.rows.iter().map(|r| r.nodes).max().unwrap_or(4) as f64;
    let (n_lo, n_hi) = (n_lo * 0.9, (n_hi * 1.1).max(n_lo * 1.5));
    let mut methods: Vec<Method> = Vec::new();
    for r in &res.rows {
        if !methods.contains(&r.method) {
            methods.push(r.method);
        }
    }
    for (area, (label, pick)) in areas.iter().zip(panels) {
        let values: Vec<f64> = ok.iter().map(|r| pick(r)).filter(|v| v.is_finite() && *v > 0.0).collect();
        let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let (lo, hi) = if lo.is_finite() && hi.is_finite() { (lo / 2.0, hi * 2.0) } else { (1e-8, 1.0) };
        let (lo, hi) = if hi / lo < 10.0 { (lo / 3.0, hi * 3.0) } else { (lo, hi) };
        let mut c = ChartBuilder::on(area)
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d((n_lo..n_hi).log_scale(), (lo..hi).log_scale())
            .map_err(|x| e(&x))?;
        c.configure_mesh()
            .x_desc("N (nodes)")
            .y_desc(label)
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .x_label_formatter(&|v| format!("{v:.0}"))
            .draw()
            .map_err(|x| e(&x))?;
        for &m in &methods {
            let pts: Vec<(f64, f64)> = ok
                .iter()
                .filter(|r| r.method == m)
                .map(|r| (r.nodes as f64, pick(r)))
                .filter(|(_, v)| v.is_finite() && *v > 0.0)
                .collect();
            let col = color(m);
            c.draw_series(LineSeries::new(pts.clone(), col.stroke_width(2)))
                .map_err(|x| e(&x))?
                .label(m.name())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], col.stroke_width(2)));
            c.draw_series(pts.iter().map(|&p| Circle::new(p, 4, col.filled()))).map_err(|x| e(&x))?;
        }
        c.configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|x| e(&x))?;
    }
    root.present().map_err(|x| e(&x))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_candidates_stay_above_the_compared_nodes() {
        assert_eq!(reference_candidates(None, 64), vec![128, 96, 72]);
        assert_eq!(reference_candidates(None, 12), vec![128, 96, 72]);
        assert_eq!(reference_candidates(None, 100), vec![200, 150, 112]);
        assert_eq!(reference_candidates(None, 90), vec![180, 135, 101]);
        assert_eq!(reference_candidates(Some(40), 64), vec![40]);
    }
}
