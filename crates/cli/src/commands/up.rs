//! `horizon up`: the service set as a long-running deployment under the
//! supervisor, until SIGINT/SIGTERM, under a stable set name
//! (`horizon/NAME/...`), one instance per name on the machine
//! ([`crate::instance`]); the stale resources of a crashed earlier instance
//! are removed at start; progress, supervision events and a periodic
//! one-line status go to stderr.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use horizon_messages::{self as msg, ServiceNames};
use horizon_rt::{monotonic_ns, shutdown};
use horizon_service::telemetry;
use horizon_supervisor::{Event, ServiceSpec, Supervisor};

use crate::exit;
use crate::graph::{load_graph, Launch, SERVICES};
use crate::instance;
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

/// Everything of set `names` still in shared memory: its services and its
/// nodes (`name (alive|dead)`).
fn leftovers(names: &ServiceNames) -> Vec<String> {
    msg::leftover_services(names)
        .into_iter()
        .chain(
            msg::leftover_nodes(names)
                .into_iter()
                .map(|(n, alive)| format!("{n} ({})", if alive { "alive" } else { "dead" })),
        )
        .collect()
}

/// How long a node of the set that looks alive at start is given to die
/// (a process killed a moment before).
const STALE_GRACE: Duration = Duration::from_secs(5);

/// The stale resources of a crashed earlier instance, removed: refuses
/// (Err) when a process of the set is still alive (an orphaned service of
/// a `horizon up` killed alone, or a `horizon run --set` of the same name).
fn clean_stale(names: &ServiceNames) -> Result<(), String> {
    // Readers that come and go (`horizon status`, `horizon goal`, the Python
    // client's `python-PID@SET` nodes) are not
    // processes of the set: they leave on their own.
    let client = |n: &str| n.starts_with("status-reader-") || n.starts_with("goal@") || n.starts_with("python-");
    // A process killed a moment ago may still hold its node's monitoring
    // lock while its threads are torn down (its main thread already shows
    // as a zombie), so a node that looks alive gets a few seconds to die.
    let until = std::time::Instant::now() + STALE_GRACE;
    let nodes = loop {
        let nodes = msg::leftover_nodes(names);
        if !nodes.iter().any(|(n, a)| *a && !client(n)) || std::time::Instant::now() >= until {
            break nodes;
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    let alive: Vec<&str> = nodes.iter().filter(|(n, a)| *a && !client(n)).map(|(n, _)| n.as_str()).collect();
    if !alive.is_empty() {
        return Err(format!(
            "set {:?} has live processes without a `horizon up` (nodes {alive:?}): stop them first \
             (`pgrep -af 'run-id {}'` lists them)",
            names.run_id(),
            names.run_id()
        ));
    }
    let before = leftovers(names);
    if before.is_empty() {
        return Ok(());
    }
    let removed = msg::cleanup_dead_nodes();
    // What must be gone is what the dead left; a reader still alive may hold
    // a service of the set open a little longer.
    let after: Vec<String> = msg::leftover_nodes(names)
        .into_iter()
        .filter(|(n, alive)| !alive || !client(n))
        .map(|(n, alive)| format!("{n} ({})", if alive { "alive" } else { "dead" }))
        .collect();
    say(format!(
        "stale resources of an earlier instance: {before:?}; removed {removed} dead nodes' resources{}",
        if after.is_empty() { String::new() } else { format!("; still there: {after:?}") }
    ));
    if after.is_empty() {
        Ok(())
    } else {
        Err(format!("stale iceoryx2 resources of set {:?} could not be removed: {after:?}", names.run_id()))
    }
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
    let scenario = match horizon_scenario::load(&args.experiment) {
        Ok(s) => s,
        Err(e) => return fail(exit::BAD_INPUT, e),
    };
    if scenario.rhc.is_none() || scenario.run.is_none() {
        return fail(
            exit::BAD_INPUT,
            format!(
                "{}: an experiment needs [rhc] and [run] tables (this is a one-shot scenario: use `horizon solve`)",
                args.experiment.display()
            ),
        );
    }
    let graph = match load_graph(args.graph.as_deref()) {
        Ok(g) => g,
        Err(e) => return fail(exit::BAD_INPUT, e),
    };
    let names = match ServiceNames::new(&args.set) {
        Ok(n) => n,
        Err(e) => return fail(exit::BAD_INPUT, format!("--set: {e}")),
    };
    if let Err(problems) = horizon_scenario::precheck(&scenario) {
        for p in problems {
            say(format!("{}: {p}", args.experiment.display()));
        }
        return exit::FAILED;
    }
    let bins = match super::run::bin_dir(args.bin_dir.as_deref()) {
        Ok(d) => d,
        Err(e) => return fail(exit::FAILED, e),
    };
    // One per set name: the lock is held until this process ends.
    let lock = match instance::acquire(&args.set) {
        Ok(l) => l,
        Err(e) => return fail(exit::FAILED, e),
    };
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from(instance::LOCK_DIR).join(&args.set));
    if let Err(e) = std::fs::create_dir_all(&out) {
        return fail(exit::BAD_INPUT, format!("--out {}: cannot create the output directory: {e}", out.display()));
    }

    shutdown::install();
    msg::iceoryx2::prelude::set_log_level_from_env_or(msg::iceoryx2::prelude::LogLevel::Error);
    if let Err(e) = clean_stale(&names) {
        return fail(exit::FAILED, e);
    }
    // One epoch for the whole deployment: every restart is given the same
    // `--epoch-ns` (the supervisor starts a service with the same
    // arguments every time), so it rejoins the set's clock.
    let epoch = monotonic_ns() + 2_000_000_000;
    let launch = Launch {
        bins: &bins,
        experiment: &args.experiment,
        run_id: &args.set,
        epoch_ns: epoch,
        duration_s: 0.0,
        out: Some(&out),
    };
    let mut specs = Vec::with_capacity(SERVICES.len());
    for name in graph.services() {
        let (stdout, stderr) = (out.join(format!("{name}.stdout.log")), out.join(format!("{name}.stderr.log")));
        for f in [&stdout, &stderr] {
            if let Err(e) = std::fs::File::create(f) {
                return fail(exit::FAILED, format!("{}: {e}", f.display()));
            }
        }
        let mut a = launch.args(&graph, name);
        if name == "plant" {
            a.push("--no-trajectory".into());
        }
        let policy =
            graph.placement(name).policy(name).unwrap_or_else(|_| horizon_supervisor::Policy::default_for(name));
        specs.push(ServiceSpec::new(name, launch.program(name), stdout, stderr).args(a).policy(policy));
    }
    let mut sup = match Supervisor::start(specs) {
        Ok(s) => s,
        Err(e) => return fail(exit::FAILED, format!("cannot start horizon-{}: {}", e.service, e.error)),
    };
    let pids: Vec<String> =
        SERVICES.iter().map(|s| format!("{s} {}", sup.pid(s).map_or("-".into(), |p| p.to_string()))).collect();
    say(format!(
        "set {:?} up (pid {}, lock {}): {}; logs in {}; stop with SIGINT/SIGTERM",
        args.set,
        std::process::id(),
        lock.path.display(),
        pids.join(", "),
        out.display()
    ));

    // Goals: the file's goal as goal 1 on plan/goal, the goals the planner
    // accepts (`horizon goal --set NAME`) kept for a restarted planner.
    let n = scenario.arm.n();
    let file_goal: Option<Vec<f64>> = scenario.task.goal.q.map(|q| q.as_slice()[..n].to_vec());
    let file_goal_qd: Option<Vec<f64>> = scenario.task.goal.qd.map(|qd| qd.as_slice()[..n].to_vec());
    let goal_node = msg::node("up", &names).ok();
    let mut relay = goal_node.as_ref().and_then(|node| {
        super::run::goals::GoalRelay::start(node, &names, file_goal.as_deref(), file_goal_qd.as_deref(), epoch)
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
        let t = (monotonic_ns() as f64 - epoch as f64) * 1e-9;
        for event in sup.poll(Instant::now()) {
            say(format!("t = {t:.1} s  {event}"));
            match &event {
                // A dead process's node holds publisher and subscriber
                // slots: free them before its restart opens new ones.
                Event::Exited { status, .. } if !status.success() => {
                    msg::cleanup_dead_nodes();
                }
                Event::CriticalFailure { service, reason } => {
                    failure.get_or_insert(format!("protective stop: horizon-{service} lost ({reason})"));
                }
                Event::GaveUp { service, reason } => {
                    failure.get_or_insert(format!("horizon-{service} stays down ({reason})"));
                }
                _ => {}
            }
        }
        if failure.is_some() || sup.all_down() {
            break;
        }
        if let Some(r) = relay.as_mut() {
            for line in r.poll() {
                say(format!("t = {t:.1} s  {line}"));
            }
        }
        if Instant::now() >= next_status {
            next_status = Instant::now() + every;
            if let Some(line) = status_line(&args.set) {
                say(format!("t = {t:.0} s  {line}"));
            }
        }
    }
    // A protective stop lets the drive come to rest first: the plant, alone
    // now, brakes and locks its holding brake within BRAKE_MAX_S.
    if failure.as_deref().is_some_and(|f| f.starts_with("protective stop") && !f.contains("horizon-plant ")) {
        let until = Instant::now() + Duration::from_secs_f64(horizon_plant_model::BRAKE_MAX_S + 0.5);
        while Instant::now() < until && sup.pid("plant").is_some() {
            std::thread::sleep(Duration::from_millis(20));
        }
    }
    drop(relay);
    drop(goal_node);
    sup.stop_all(Duration::from_secs(5));
    // A `horizon status` reading at this moment holds its node and the
    // status services for up to its timeout (3 s): give it that long.
    let mut left = leftovers(&names);
    let until = Instant::now() + Duration::from_secs(4);
    while !left.is_empty() && Instant::now() < until {
        msg::cleanup_dead_nodes();
        std::thread::sleep(Duration::from_millis(100));
        left = leftovers(&names);
    }
    let restarts: Vec<String> = sup.restarts().into_iter().map(|(s, n)| format!("{s} {n}")).collect();
    say(format!("set {:?} stopped; restarts: {}", args.set, restarts.join(", ")));
    drop(lock);
    if let Some(f) = failure {
        return fail(exit::FAILED, f);
    }
    if !left.is_empty() {
        return fail(exit::FAILED, format!("iceoryx2 resources left behind: {left:?}"));
    }
    exit::OK
}
