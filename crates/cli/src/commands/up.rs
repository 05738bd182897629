//! `horizon up`: the service set as a long-running deployment under the
//! supervisor, until SIGINT/SIGTERM, under a stable set name
//! (`horizon/NAME/...`), one instance per name on the machine
//! ([`crate::instance`]); the stale resources of a crashed earlier instance
//! are removed at start; progress, supervision events and a periodic
//! one-line status go to stderr.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use horizon_messages as msg;
use horizon_rt::shutdown;
use horizon_service::telemetry;

use crate::deployment::{Deployment, Request};
use crate::exit;
use crate::graph::SERVICES;
use crate::limits::real;

/// `horizon up`'s command line.
#[derive(clap::Args, Debug)]
#[command(
    about = "Run the service set as a long-running deployment until SIGINT/SIGTERM",
    long_about = "Run the service set (plant, obstacles, planner, controller) as a long-running \
deployment under the supervisor until SIGINT or SIGTERM, then stop every process and check that \
no iceoryx2 resources are left.\n\n\
The services are named `horizon/NAME/...` after --set (default `default`), so that other tools \
find them: `horizon status --set NAME` reads their live status. One `horizon up` per set name \
runs on this machine: it holds an exclusive lock on /tmp/horizon/NAME.lock (the kernel releases \
it when the process dies, however it dies); a second one exits 1 naming the pid that holds it. \
Resources a crashed earlier instance left behind (its services killed with SIGKILL) are removed \
at start and reported.\n\n\
Supervision is the graph file's (see `horizon run --help`): the planner and the obstacle source \
restart on failure and rejoin the set's clock; the loss of the controller or the plant is a \
protective stop: the set is stopped and `horizon up` exits 1. Every service runs with \
`--duration 0` (until signalled); the plant writes no trajectory (it would grow without end).\n\n\
Progress on stderr: the start, every supervision event, and a status line every --status-every \
seconds.\n\n\
Examples:\n  \
horizon up                                    # data/experiments/default.toml, set `default`\n  \
horizon up data/experiments/exp2.toml --set lab --out /var/tmp/horizon-lab\n  \
horizon status --set lab\n\n\
Exit status: 0 stopped by SIGINT/SIGTERM and nothing left behind; 1 the set is already up, \
a protective stop, a service given up on, or resources left behind; 2 a bad file, graph or \
command line."
)]
pub struct Args {
    /// Experiment file (TOML with [rhc] and [run]).
    #[arg(value_name = "EXPERIMENT", default_value = "data/experiments/default.toml")]
    pub experiment: PathBuf,
    /// Placement, priorities and supervision of the services (as `horizon
    /// run --graph`). Default: `ops/graph.toml` if it exists.
    #[arg(long, value_name = "FILE")]
    pub graph: Option<PathBuf>,
    /// The set name: services `horizon/NAME/...`, lock /tmp/horizon/NAME.lock
    /// (1-64 of [A-Za-z0-9_.-]).
    #[arg(long, value_name = "NAME", default_value = "default")]
    pub set: String,
    /// Where each service's logs (`NAME.stdout.log`, `NAME.stderr.log`,
    /// appended to on every restart) and outputs (`NAME/`: histograms and
    /// summary, written when it stops) go. Default: /tmp/horizon/NAME/.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Where the service binaries are (default: next to this program).
    #[arg(long, value_name = "DIR")]
    pub bin_dir: Option<PathBuf>,
    /// Seconds between the status lines on stderr, in [1, 3600].
    #[arg(long, value_name = "S", default_value_t = 10.0, allow_hyphen_values = true,
          value_parser = real(1.0, false, 3600.0, "an interval in seconds"))]
    pub status_every: f64,
}

fn say(m: impl std::fmt::Display) {
    eprintln!("horizon up: {m}");
}

fn fail(code: u8, m: impl std::fmt::Display) -> u8 {
    say(m);
    code
}

/// One status line: per service its ticks, misses, lost and main series' p99.
fn status_line(set: &str) -> Option<String> {
    let s = telemetry::read(set, &SERVICES, Duration::from_millis(1200)).ok()?;
    let parts: Vec<String> = s
        .services
        .iter()
        .map(|e| match &e.status {
            None => format!("{} -", e.service),
            Some(st) => {
                let c = &st.counters;
                let p99 = st
                    .series()
                    .first()
                    .map(|x| {
                        format!(
                            " {} p99 {:.1} µs",
                            msg::service_status::name_str(&x.name),
                            x.window.p99_ns as f64 / 1e3
                        )
                    })
                    .unwrap_or_default();
                let rss = e.process.map(|p| format!(" rss {} KiB", p.rss_kib)).unwrap_or_default();
                format!(
                    "{} ticks {} misses {} lost {} rejected {}{p99}{rss}",
                    e.service, c.ticks, c.deadline_misses, c.lost, c.rejected
                )
            }
        })
        .collect();
    Some(parts.join(" | "))
}

/// Runs the command; returns the exit status.
pub fn run(args: &Args) -> u8 {
    // The set's iceoryx2 domain (HORIZON_IOX2_CONFIG, inherited by every
    // service): a bad file is bad input, refused before anything starts.
    if let Err(e) = msg::domain::config() {
        return fail(exit::BAD_INPUT, e);
    }
    shutdown::install();
    let no_extra = |_: &str| Vec::new();
    let request = Request {
        who: "horizon up",
        experiment: &args.experiment,
        graph: args.graph.as_deref(),
        set: &args.set,
        out: args.out.clone(),
        bin_dir: args.bin_dir.as_deref(),
        extra_args: &no_extra,
    };
    let mut set = match Deployment::start(&request) {
        Ok(d) => d,
        Err((code, e)) => return fail(code, e),
    };
    say(format!(
        "set {:?} up (pid {}, lock {}): {}; logs in {}; stop with SIGINT/SIGTERM",
        args.set,
        std::process::id(),
        set.lock_path.display(),
        set.pids(),
        set.out.display()
    ));

    // Goals: the file's goal as goal 1 on plan/goal, the goals the planner
    // accepts (`horizon goal --set NAME`) kept for a restarted planner.
    let n = set.scenario.arm.n();
    let file_goal: Option<Vec<f64>> = set.scenario.task.goal.q.map(|q| q.as_slice()[..n].to_vec());
    let file_goal_qd: Option<Vec<f64>> = set.scenario.task.goal.qd.map(|qd| qd.as_slice()[..n].to_vec());
    let goal_node = msg::node("up", &set.names).ok();
    let mut relay = goal_node.as_ref().and_then(|node| {
        super::run::goals::GoalRelay::start(
            node,
            &set.names,
            file_goal.as_deref(),
            file_goal_qd.as_deref(),
            set.epoch_ns,
        )
        .map_err(|e| say(format!("plan/goal: {e} (the planner keeps the file's goal)")))
        .ok()
    });
    let every = Duration::from_secs_f64(args.status_every);
    let mut next_status = Instant::now() + every.min(Duration::from_secs(3));
    let mut failure: Option<String> = None;
    loop {
        std::thread::sleep(Duration::from_millis(50));
        if shutdown::requested() {
            say("signal: stopping the set");
            break;
        }
        if let Some(f) = set.poll(|_, _| {}) {
            failure = Some(f).filter(|f| f != "every service is down");
            break;
        }
        if let Some(r) = relay.as_mut() {
            let t = set.t();
            for line in r.poll() {
                say(format!("t = {t:.1} s  {line}"));
            }
        }
        if Instant::now() >= next_status {
            next_status = Instant::now() + every;
            if let Some(line) = status_line(&args.set) {
                say(format!("t = {:.0} s  {line}", set.t()));
            }
        }
    }
    drop(relay);
    drop(goal_node);
    let stopped = set.stop(failure.as_deref());
    let restarts: Vec<String> = stopped.restarts.iter().map(|(s, n)| format!("{s} {n}")).collect();
    say(format!("set {:?} stopped; restarts: {}", args.set, restarts.join(", ")));
    if let Some(f) = failure {
        return fail(exit::FAILED, f);
    }
    if !stopped.left.is_empty() {
        return fail(exit::FAILED, format!("iceoryx2 resources left behind: {:?}", stopped.left));
    }
    exit::OK
}
