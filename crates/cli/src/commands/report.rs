//! `horizon report FILE.mcap`: the summary and the plots of a run remade
//! from its recording alone.

use std::path::{Path, PathBuf};

use horizon_arm::Joints;
use horizon_plot::{joint_plot, latency_plot, torque_plot, LatencySeries, Motion};
use serde_json::Value;

use crate::exit;
use crate::record::summary::{joints, latencies, summarize};
use crate::record::{read, Recording};

/// `horizon report`'s command line.
#[derive(clap::Args, Debug)]
#[command(
    about = "Remake a run's summary and plots from an MCAP recording",
    long_about = "Remake a run's summary and plots from an MCAP recording (`horizon record`, \
`horizon run --record`): per-topic message counts, sequence gaps and rates; the latencies the \
stamps give (each topic's publish → recorder, state → torque and state → horizon through the \
loop, torque → the state that applied it) as count, p50, p99, p99.9 and max in µs; the planner's \
horizons by status and solve times; the goals' statuses; the run's own report when the recording \
holds one; and, with the experiment's arm, the clearance of every recorded state against the \
obstacle set recorded before it (min_clearance, collision samples, collisions).\n\n\
With --out DIR: summary.json, joints.svg and torques.svg (the recorded arm/state stream) and \
latency.svg (the stamps' whole distributions) in DIR.\n\n\
The experiment (for the arm) is the one stored in the recording, or --experiment FILE.\n\n\
Examples:\n  \
horizon run data/experiments/default.toml --record run.mcap\n  \
horizon report run.mcap --out out/run-report\n  \
horizon report lab.mcap --experiment data/experiments/default.toml --json\n\n\
Exit status: 0 the report was made; 1 a plot could not be written; 2 the file is not a \
(whole) MCAP recording, or a bad command line."
)]
pub struct Args {
    /// The recording (an MCAP file written by horizon).
    #[arg(value_name = "FILE.mcap")]
    pub file: PathBuf,
    /// Write summary.json and the plots here.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// The experiment file for the arm (default: the one the recording stores).
    #[arg(long, value_name = "FILE")]
    pub experiment: Option<PathBuf>,
    /// Print exactly one JSON object on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
}

fn fail(code: u8, m: impl std::fmt::Display) -> u8 {
    eprintln!("horizon report: {m}");
    code
}

/// The experiment of a recording: `given`, else the path it stores (when
/// that file still loads), else its stored text (written to `scratch`).
pub fn experiment_of(
    rec: &Recording,
    given: Option<&Path>,
    scratch: &Path,
) -> Result<Option<horizon_scenario::Scenario>, String> {
    if let Some(p) = given {
        return horizon_scenario::load(p).map(Some).map_err(|e| e.to_string());
    }
    if let Some(p) = rec.meta("experiment", "path") {
        if let Ok(s) = horizon_scenario::load(p) {
            return Ok(Some(s));
        }
    }
    if let Some(text) = rec.meta("experiment", "text") {
        let f = scratch.join("experiment.toml");
        if std::fs::create_dir_all(scratch).and_then(|_| std::fs::write(&f, text)).is_ok() {
            if let Ok(s) = horizon_scenario::load(&f) {
                return Ok(Some(s));
            }
        }
    }
    Ok(None)
}

fn plots(out: &Path, rec: &Recording, arm: Option<&horizon_arm::Arm>) -> Result<Vec<String>, String> {
    let mut written = Vec::new();
    let states = rec.topic("arm/state");
    if let (Some(arm), true) = (arm, states.len() >= 2) {
        let step = (states.len() / 2000).max(1);
        let rows: Vec<&Value> = states.iter().step_by(step).map(|m| &m.value).collect();
        let t: Vec<f64> = rows.iter().map(|v| v["t"].as_f64().unwrap_or(0.0)).collect();
        let q: Vec<Joints> = rows.iter().map(|v| joints(v, "q")).collect();
        let qd: Vec<Joints> = rows.iter().map(|v| joints(v, "qd")).collect();
        let tau: Vec<Joints> = rows.iter().map(|v| joints(v, "tau")).collect();
        let m = Motion { t: &t, q: &q, qd: &qd, tau: &tau };
        joint_plot(&out.join("joints.svg"), "recorded joint motion (arm/state)", arm, &m).map_err(|e| e.to_string())?;
        torque_plot(&out.join("torques.svg"), "applied torques (arm/state)", arm, &m).map_err(|e| e.to_string())?;
        written.extend(["joints.svg".to_string(), "torques.svg".to_string()]);
    } else {
        eprintln!(
            "horizon report: no joints.svg/torques.svg: {}",
            if arm.is_none() {
                "no experiment (the recording stores none that loads; pass --experiment FILE)"
            } else {
                "fewer than 2 recorded states"
            }
        );
    }
    let series: Vec<LatencySeries> = latencies(rec)
        .into_iter()
        .filter(|(k, _)| !k.starts_with("status/") && !k.starts_with("plan/goal"))
        .map(|(label, l)| LatencySeries { label, points: l.curve() })
        .filter(|s| !s.points.is_empty())
        .collect();
    if !series.is_empty() {
        latency_plot(&out.join("latency.svg"), "latencies from the recording's stamps (µs)", &series)
            .map_err(|e| e.to_string())?;
        written.push("latency.svg".into());
    }
    Ok(written)
}

/// Runs the command; returns the exit status.
pub fn run(args: &Args) -> u8 {
    let rec = match read(&args.file) {
        Ok(r) => r,
        Err(e) => return fail(exit::BAD_INPUT, e),
    };
    let scratch =
        args.out.clone().unwrap_or_else(|| std::env::temp_dir().join(format!("horizon-report-{}", std::process::id())));
    let scenario = match experiment_of(&rec, args.experiment.as_deref(), &scratch) {
        Ok(s) => s,
        Err(e) => return fail(exit::BAD_INPUT, format!("--experiment {e}")),
    };
    if args.out.is_none() {
        let _ = std::fs::remove_dir_all(&scratch);
    }
    let arm = scenario.as_ref().map(|s| &s.arm);
    let mut summary = summarize(&rec, arm);
    let mut status = exit::OK;
    if let Some(out) = &args.out {
        if let Err(e) = std::fs::create_dir_all(out) {
            return fail(exit::BAD_INPUT, format!("--out {}: cannot create the directory: {e}", out.display()));
        }
        match plots(out, &rec, arm) {
            Ok(w) => summary["plots"] = serde_json::json!(w),
            Err(e) => {
                eprintln!("horizon report: plots: {e}");
                status = exit::FAILED;
            }
        }
        if let Err(e) = std::fs::write(out.join("summary.json"), format!("{summary:#}\n")) {
            eprintln!("horizon report: {}: {e}", out.join("summary.json").display());
            status = exit::FAILED;
        }
    }
    if args.json {
        println!("{summary}");
    } else {
        print_table(&args.file, &summary);
    }
    status
}

fn print_table(file: &Path, s: &Value) {
    let f = |v: &Value| match v {
        Value::Null => "-".to_string(),
        Value::Number(x) => format!("{}", (x.as_f64().unwrap_or(f64::NAN) * 1000.0).round() / 1000.0),
        other => other.to_string(),
    };
    println!("recording         {}", file.display());
    println!(
        "run               {}  ({})",
        s["run_id"].as_str().unwrap_or("-"),
        s["experiment"].as_str().unwrap_or("-")
    );
    println!("  {:<24}{:>10}{:>10}{:>10}", "topic", "messages", "gaps", "Hz");
    for (t, c) in s["topics"].as_object().into_iter().flatten() {
        println!("  {t:<24}{:>10}{:>10}{:>10}", f(&c["messages"]), f(&c["gaps"]), f(&c["rate_hz"]));
    }
    println!("latency (µs)");
    for (k, l) in s["latency_us"].as_object().into_iter().flatten() {
        println!(
            "  {k:<34} n {:>7}  p50 {:>9}  p99 {:>9}  p99.9 {:>9}  max {:>9}",
            f(&l["count"]),
            f(&l["p50"]),
            f(&l["p99"]),
            f(&l["p999"]),
            f(&l["max"])
        );
    }
    let p = &s["planner"];
    println!(
        "planner           {} horizons, by status {}, solve p50 {} µs",
        p["horizons"],
        p["by_status"],
        f(&p["solve_us"]["p50"])
    );
    let c = &s["clearance"];
    if !c.is_null() {
        println!(
            "clearance         min {}, collision samples {}, collisions {} (against the recorded obstacles)",
            f(&c["min_clearance"]),
            f(&c["collision_samples"]),
            f(&c["collisions"])
        );
    }
    if s["run_report"]["present"] == true {
        let r = &s["run_report"];
        println!(
            "run's report      collisions {}, min clearance {}, goal reached {}",
            f(&r["collisions"]),
            f(&r["min_clearance"]),
            f(&r["goal_reached"])
        );
    }
}
