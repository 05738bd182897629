//! `horizon soak`: the set as `horizon up` runs it ([`crate::deployment`]),
//! driven for a given duration in a seeded random world ([`world`]) with
//! seeded random goals ([`goals`]) and optionally random faults, recorded
//! window by window ([`windows`]) and judged against issue 16's targets
//! ([`verdict`]); outputs `soak.csv`, `soak.json` and SVG plots ([`plots`]).

pub mod exact;
pub mod goals;
pub mod plots;
pub mod verdict;
pub mod windows;
pub mod world;

use std::path::PathBuf;
use std::time::{Duration, Instant};

use horizon_rt::shutdown;
use rand::{Rng, SeedableRng};
use serde_json::{json, Value};

use crate::deployment::{Deployment, Request};
use crate::exit;
use crate::graph::SERVICES;

/// `horizon soak`'s command line.
#[derive(clap::Args, Debug)]
#[command(
    about = "Run the set for a long time with random goals, obstacles and faults, and judge it",
    long_about = "Run the service set as `horizon up` does (supervised, set name --set) for \
--duration, in a seeded random world: besides the experiment's obstacles, a roaming obstacle \
(a new random knot every 4 s in a disk of 0.1 reach at 0.95 of the arm's reach) and one crossing \
the outer ring of the workspace back and forth (both given alike to the obstacle source and the plant, without end \
and in constant memory); seeded random goals inside the joint limits and clear of the obstacles \
from when sent to their deadline, a new one when the last was reached or refused, or after --goal-timeout (then it has failed; goals carry no deadline: the planner paces them as the file's task); and with \
--faults RATE, random faults at RATE per minute on average: kill, stall (0.2-1 s) or silence \
(0.2-1 s) of the planner or the obstacle source, or one corrupt message on a topic. The \
controller and the plant are never targeted: their loss is a protective stop that ends the soak.\n\n\
Every --window it records per process RSS, its high-water mark and CPU time; per series (the \
controller's lateness, the hops, the planner's solve time) count, p50, p99, p99.9 and max \
(exact: every service appends its ~1 s status windows' histograms to an HdrHistogram interval \
log in --out/status-log, merged per window after the soak; the progress lines show upper bounds, \
the largest of the second-windows'), and beside the controller's lateness the floor measured \
in the same window (a bare loop on its core); per service ticks, deadline misses, published, received, \
rejected and lost (sequence gaps on the control path); collisions; goals sent, reached, \
refused, failed and the time to goal. One progress line per window on stderr.\n\n\
Outputs in --out (default a fresh directory, printed): soak.csv (a row per window), soak.json \
(the summary and the verdict with the reason of each failed criterion), rss.svg, latency.svg, \
goals.svg, and the services' logs.\n\n\
Verdict (issue 16's targets): ran (no protective stop), collisions = 0, lost = 0, goals (each \
reached or refused with a reason; the one pending at the end is not judged), rss_slope (after \
the first 5 min, over at least 6 windows: ≤ 64 KiB/h per process and no growth in the \
controller and the plant; not judged in a shorter run), lateness (the controller's lateness \
p99.9, last window ÷ the second, the first holding the start, ≤ 1.5, the floor of the same windows beside it), resources (none left after the stop). \
--advisory lists criteria that are reported but do not decide the exit status.\n\n\
Durations: a number with a unit s, m or h (`90s`, `10m`, `1h`, `1.5h`).\n\n\
Examples:\n  \
horizon soak --duration 10m\n  \
horizon soak data/experiments/default.toml --duration 1h --seed 7 --faults 0.5 --out out/soak\n  \
horizon soak --duration 60s --advisory lost,rss_slope,lateness   # what .ci/run does\n\n\
Exit status: 0 every hard criterion passed; 1 one failed (or the set could not start); 2 a bad \
file or command line."
)]
pub struct Args {
    /// Experiment file (TOML with [rhc] and [run]).
    #[arg(value_name = "EXPERIMENT", default_value = "data/experiments/default.toml")]
    pub experiment: PathBuf,
    /// How long the soak runs: `90s`, `10m`, `1h` (10 s to 7 days).
    #[arg(long, value_name = "D", value_parser = parse_duration)]
    pub duration: f64,
    /// The seed of the world, the goals and the faults.
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub seed: u64,
    /// Random faults per minute on average (0: none), in [0, 60].
    #[arg(long, value_name = "RATE", default_value_t = 0.0, allow_hyphen_values = true,
          value_parser = crate::limits::real(0.0, false, 60.0, "a rate in faults per minute"))]
    pub faults: f64,
    /// The recording window: `10s` (2 s to 1 h).
    #[arg(long, value_name = "D", default_value = "10s", value_parser = parse_window)]
    pub window: f64,
    /// A goal not reached within this many seconds has failed (goals are
    /// sent without a deadline), in [2, 600].
    #[arg(long, value_name = "S", default_value_t = 20.0, allow_hyphen_values = true,
          value_parser = crate::limits::real(2.0, false, 600.0, "a timeout in seconds"))]
    pub goal_timeout: f64,
    /// Where the outputs and logs go (default: a fresh directory under /tmp, printed).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print soak.json on stdout as well.
    #[arg(long)]
    pub json: bool,
    /// Criteria reported but not deciding the exit status (comma-separated:
    /// ran, collisions, lost, goals, rss_slope, lateness, resources).
    #[arg(long, value_name = "LIST", value_delimiter = ',', value_parser = parse_criterion)]
    pub advisory: Vec<String>,
    /// The set name (services `horizon/NAME/...`, one per machine).
    #[arg(long, value_name = "NAME", default_value = "soak")]
    pub set: String,
    /// Placement and supervision (as `horizon up --graph`).
    #[arg(long, value_name = "FILE")]
    pub graph: Option<PathBuf>,
    /// Where the service binaries are (default: next to this program).
    #[arg(long, value_name = "DIR")]
    pub bin_dir: Option<PathBuf>,
}

/// A duration `90s`, `10m`, `1h` (a number with a unit), in seconds.
pub fn duration_s(text: &str) -> Result<f64, String> {
    let t = text.trim();
    let (num, unit) = t.split_at(t.find(|c: char| c.is_ascii_alphabetic()).unwrap_or(t.len()));
    let scale = match unit {
        "s" => 1.0,
        "m" => 60.0,
        "h" => 3600.0,
        _ => return Err(format!("{text:?}: expected a number with a unit s, m or h (`90s`, `10m`, `1h`)")),
    };
    match num.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v * scale),
        _ => Err(format!("{text:?}: expected a positive number before the unit (`90s`, `10m`, `1h`)")),
    }
}

fn parse_duration(text: &str) -> Result<f64, String> {
    let d = duration_s(text)?;
    if !(10.0..=7.0 * 86400.0).contains(&d) {
        return Err(format!("{text:?}: expected from 10s to 168h"));
    }
    Ok(d)
}

fn parse_window(text: &str) -> Result<f64, String> {
    let d = duration_s(text)?;
    if !(2.0..=3600.0).contains(&d) {
        return Err(format!("{text:?}: expected from 2s to 1h"));
    }
    Ok(d)
}

fn parse_criterion(text: &str) -> Result<String, String> {
    if verdict::CRITERIA.contains(&text) {
        Ok(text.to_string())
    } else {
        Err(format!("{text:?}: expected one of {:?}", verdict::CRITERIA))
    }
}

fn say(m: impl std::fmt::Display) {
    eprintln!("horizon soak: {m}");
}

/// Random fault specs at `rate` per minute over `duration` s (never on the
/// controller or the plant), from `seed`.
pub fn fault_specs(seed: u64, rate: f64, duration: f64) -> Vec<String> {
    let mut out = Vec::new();
    if rate <= 0.0 {
        return out;
    }
    let mut rng = rand::rngs::SmallRng::seed_from_u64(seed ^ 0xFA17);
    // A Poisson process, after the first 5 s (the set settling).
    let mut t = 5.0;
    while out.len() < horizon_supervisor::fault::MAX_FAULTS {
        t += -(1.0 - rng.random_range(0.0..1.0f64)).ln() * 60.0 / rate;
        if t >= duration - 5.0 {
            break;
        }
        let target = ["planner", "obstacles"][rng.random_range(0..2)];
        let ms = rng.random_range(200..1000);
        out.push(match rng.random_range(0..4) {
            0 => format!("kill:{target}@{t:.2}"),
            1 => format!("stall:{target}@{t:.2}:{ms}"),
            2 => format!("silence:{target}@{t:.2}:{ms}"),
            _ => format!("corrupt:{}@{t:.2}", horizon_supervisor::fault::TOPICS[rng.random_range(0..4)]),
        });
    }
    out
}

/// The floor beside the controller's loop (p99.9 of the concurrent floor
/// loop over the whole run, µs), from the controller's summary.
fn floor_p999(out: &std::path::Path) -> Option<f64> {
    let text = std::fs::read_to_string(out.join("controller").join("controller.json")).ok()?;
    let v: Value = serde_json::from_str(text.lines().last()?).ok()?;
    v["floor_concurrent"]["lateness_us"]["p999"].as_f64().or_else(|| v["floor"]["lateness_us"]["p999"].as_f64())
}

/// Runs the command; returns the exit status.
pub fn run(args: &Args) -> u8 {
    shutdown::install();
    let out = args.out.clone().unwrap_or_else(|| {
        let secs = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs());
        std::env::temp_dir().join(format!("horizon-soak-{}-{secs}-{}", args.set, std::process::id()))
    });
    let scenario = match horizon_scenario::load(&args.experiment) {
        Ok(s) => s,
        Err(e) => {
            say(e);
            return exit::BAD_INPUT;
        }
    };
    let specs = world::specs(args.seed, &scenario.arm);
    let script = match world::script(&scenario, &specs) {
        Ok(s) => s,
        Err(e) => {
            say(format!("the generated world: {e}"));
            return exit::FAILED;
        }
    };
    let fault_list = fault_specs(args.seed, args.faults, args.duration);
    let mut injections = match crate::commands::run::faults::parse(&fault_list, &[], args.duration + 5.0) {
        Ok(i) => i,
        Err(e) => {
            say(e);
            return exit::FAILED;
        }
    };
    let status_log = out.join("status-log");
    let obstacle_args = |name: &str| -> Vec<std::ffi::OsString> {
        let mut a: Vec<std::ffi::OsString> = vec!["--status-log".into(), status_log.clone().into()];
        if matches!(name, "plant" | "obstacles") {
            a.extend(specs.iter().flat_map(|s| ["--obstacle".into(), s.into()]));
        }
        a
    };
    let request = Request {
        who: "horizon soak",
        experiment: &args.experiment,
        graph: args.graph.as_deref(),
        set: &args.set,
        out: Some(out.clone()),
        bin_dir: args.bin_dir.as_deref(),
        extra_args: &obstacle_args,
    };
    let mut set = match Deployment::start(&request) {
        Ok(d) => d,
        Err((code, e)) => {
            say(e);
            return code;
        }
    };
    say(format!(
        "set {:?} up for {:.0} s (seed {}, window {:.0} s, {} faults): {}; world {specs:?}; outputs in {}",
        args.set,
        args.duration,
        args.seed,
        args.window,
        fault_list.len(),
        set.pids(),
        out.display()
    ));
    let n = set.scenario.arm.n();
    let names = set.names.clone();
    let mut corrupter = crate::commands::run::faults::Corrupter::new(&names, n);
    let mut tap = match windows::StatusTap::new(&set.names) {
        Ok(t) => Some(t),
        Err(e) => {
            say(format!("cannot read the set's status: {e}"));
            None
        }
    };
    let mut acc = windows::Accumulator::new();
    let mut book = goals::Book::default();
    let mut driver = goals::Driver::new(args.seed, &set.scenario.arm, &set.names, args.goal_timeout);
    let mut recorded: Vec<windows::Window> = Vec::new();
    let mut failure: Option<String> = None;
    let mut restarts = 0u64;
    let t_start = set.t().max(0.0);
    let mut next_window = t_start + args.window;
    let end = t_start + args.duration;
    loop {
        std::thread::sleep(Duration::from_millis(50));
        if shutdown::requested() {
            say("signal: stopping the soak early");
            failure.get_or_insert("stopped by a signal".into());
            break;
        }
        if let Some(f) = set.poll(|_, e| {
            if matches!(e, horizon_supervisor::Event::Restarted { .. }) {
                restarts += 1;
            }
        }) {
            failure = Some(f);
            break;
        }
        let t = set.t();
        for line in crate::commands::run::faults::step(&mut injections, t, Instant::now(), &set.sup, &mut corrupter) {
            say(format!("fault: {line}"));
        }
        if t >= 0.0 {
            driver.step(t, &script, &mut book);
        }
        if let Some(tap) = tap.as_mut() {
            tap.drain(&mut acc);
        }
        if t >= next_window || t >= end {
            let t0 = recorded.last().map_or(t_start, |w| w.t1);
            let mut w = acc.close(recorded.len(), t0, t);
            w.goals = book.counts();
            let mut times = book.times_between(t0, t);
            times.sort_by(f64::total_cmp);
            w.goal_time = (!times.is_empty()).then(|| (times[times.len() / 2], times[times.len() - 1]));
            w.faults = injections.iter().filter(|i| i.injected_at.is_some()).count() as u64;
            w.restarts = restarts;
            say(progress(&w));
            recorded.push(w);
            next_window += args.window;
            if t >= end {
                break;
            }
        }
    }
    crate::commands::run::faults::resume_all(&mut injections, &set.sup);
    drop(tap);
    driver.close();
    let stopped = set.stop(failure.as_deref().filter(|f| *f != "stopped by a signal"));
    let floor = floor_p999(&out);
    match exact::apply(&status_log, &mut recorded) {
        Ok(n) => say(format!("exact window percentiles from the interval logs: {n} series-windows")),
        Err(e) => say(format!("window percentiles stay upper bounds: {e}")),
    }
    let criteria = verdict::criteria(&verdict::Inputs {
        windows: &recorded,
        book: &book,
        failure: failure.as_deref(),
        left: &stopped.left,
        floor_p999_us: floor,
    });
    let (v, pass) = verdict::verdict(criteria, &args.advisory);
    let summary = summary(args, &specs, &fault_list, &recorded, &book, &stopped, floor, v);
    let mut problems = Vec::new();
    if let Err(e) = std::fs::write(out.join("soak.csv"), windows::csv(&recorded)) {
        problems.push(format!("soak.csv: {e}"));
    }
    if let Err(e) = std::fs::write(out.join("soak.json"), format!("{summary:#}\n")) {
        problems.push(format!("soak.json: {e}"));
    }
    problems.extend(plots::write(&out, &recorded, floor));
    for p in &problems {
        say(p);
    }
    for (name, c) in summary["verdict"]["criteria"].as_object().into_iter().flatten() {
        say(format!(
            "{:<10} {:<10}{} {}",
            name,
            c["result"].as_str().unwrap_or("?"),
            if c["hard"] == true { "" } else { " (advisory)" },
            c["detail"].as_str().unwrap_or("")
        ));
    }
    say(format!("verdict: {}; outputs in {}", if pass { "PASS" } else { "FAIL" }, out.display()));
    if args.json {
        println!("{summary}");
    }
    if pass && problems.is_empty() {
        exit::OK
    } else {
        exit::FAILED
    }
}

/// One progress line for a window.
fn progress(w: &windows::Window) -> String {
    let lat = verdict::lateness_p999(w).map_or("-".into(), |v| format!("{v:.0}"));
    let rss: Vec<String> = SERVICES
        .iter()
        .map(|s| format!("{s} {}", w.service(s).process.map_or("-".into(), |p| format!("{}", p.rss_kib / 1024))))
        .collect();
    format!(
        "window {} t {:.0}-{:.0} s: lateness p99.9 ≤ {lat} µs, misses {}, lost {}+{}, collisions {}, goals {}/{} reached ({} refused, {} failed), faults {}, rss MiB {}",
        w.index,
        w.t0,
        w.t1,
        w.delta("controller", "deadline_misses"),
        w.delta("controller", "lost"),
        w.delta("plant", "lost"),
        w.delta("plant", "collisions"),
        w.goals.reached,
        w.goals.sent,
        w.goals.refused,
        w.goals.failed,
        w.faults,
        rss.join(" ")
    )
}

#[allow(clippy::too_many_arguments)]
fn summary(
    args: &Args,
    specs: &[String],
    faults: &[String],
    w: &[windows::Window],
    book: &goals::Book,
    stopped: &crate::deployment::Stopped,
    floor: Option<f64>,
    verdict: Value,
) -> Value {
    let total = |svc: &str, c: &str| w.iter().map(|x| x.delta(svc, c)).sum::<u64>();
    let c = book.counts();
    let per_service: serde_json::Map<String, Value> = SERVICES
        .iter()
        .map(|s| {
            let last = w.last().and_then(|x| x.service(s).process);
            let counters: serde_json::Map<String, Value> =
                windows::COUNTERS.iter().map(|k| (k.to_string(), json!(total(s, k)))).collect();
            (
                s.to_string(),
                json!({
                    "rss_kib_first": w.first().and_then(|x| x.service(s).process).map(|p| p.rss_kib),
                    "rss_kib_last": last.map(|p| p.rss_kib),
                    "hwm_kib_last": last.map(|p| p.hwm_kib),
                    "cpu_s_last": last.map(|p| p.cpu_s),
                    "counters": counters,
                }),
            )
        })
        .collect();
    let goals: Vec<Value> = book
        .goals
        .iter()
        .map(|g| {
            let (outcome, detail) = match &g.outcome {
                goals::Outcome::Pending => ("pending", Value::Null),
                goals::Outcome::Reached(s) => ("reached", json!(s)),
                goals::Outcome::Refused(r) => ("refused", json!(r)),
                goals::Outcome::Failed(r) => ("failed", json!(r)),
            };
            json!({ "id": g.id, "t_s": g.t, "q": g.q, "outcome": outcome, "detail": detail })
        })
        .collect();
    json!({
        "command": std::env::args().collect::<Vec<_>>().join(" "),
        "experiment": args.experiment.display().to_string(),
        "set": args.set,
        "seed": args.seed,
        "duration_s": args.duration,
        "window_s": args.window,
        "windows": w.len(),
        "ran_s": w.last().map_or(0.0, |x| x.t1) - w.first().map_or(0.0, |x| x.t0),
        "world": specs,
        "faults": faults,
        "restarts": stopped.restarts.iter().map(|(s, n)| (s.clone(), json!(n))).collect::<serde_json::Map<_, _>>(),
        "services": per_service,
        "collisions": total("plant", "collisions"),
        "lost": { "states_into_controller": total("controller", "lost"), "torques_into_plant": total("plant", "lost") },
        "deadline_misses": { "controller": total("controller", "deadline_misses"), "plant": total("plant", "deadline_misses") },
        "controller_lateness_p999_us": {
            "first_window": w.first().and_then(verdict::lateness_p999),
            "last_window": w.last().and_then(verdict::lateness_p999),
            "floor_first_window": w.first().and_then(verdict::floor_p999),
            "floor_last_window": w.last().and_then(verdict::floor_p999),
            "floor_whole_run": floor,
            "per_window": w.iter().map(|x| json!([verdict::lateness_p999(x), verdict::floor_p999(x)])).collect::<Vec<_>>(),
        },
        "window_percentiles": if w.iter().any(|x| x.service("controller").series.values().any(|s| s.exact)) {
            "exact (merged from the services' interval logs, status-log/)"
        } else {
            "upper bounds (the largest of the ~1 s status windows')"
        },
        "goals": { "sent": c.sent, "reached": c.reached, "refused": c.refused, "failed": c.failed, "pending": c.pending, "list": goals },
        "resources_left": stopped.left,
        "verdict": verdict,
    })
}
