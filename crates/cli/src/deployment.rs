//! The service set as a deployment under the supervisor, under a stable set
//! name: what `horizon up` and `horizon soak` share. [`Deployment::start`]
//! checks the experiment, graph and set name, takes the set's lock
//! ([`crate::instance`]), removes the stale resources of a crashed earlier
//! instance and starts every service with `--duration 0` (until signalled);
//! [`Deployment::poll`] handles the supervisor's events; [`Deployment::stop`]
//! stops the set and waits for its iceoryx2 resources to go.

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use horizon_messages::{self as msg, ServiceNames};
use horizon_rt::monotonic_ns;
use horizon_scenario::Scenario;
use horizon_supervisor::{Event, ServiceSpec, Supervisor};

use crate::exit;
use crate::graph::{load_graph, Launch, SERVICES};
use crate::instance::{self, Instance};

/// What to start.
pub struct Request<'a> {
    /// The command's name for messages (`horizon up`).
    pub who: &'static str,
    /// Experiment file (TOML with [rhc] and [run]).
    pub experiment: &'a Path,
    /// `--graph` (default `ops/graph.toml` if it exists).
    pub graph: Option<&'a Path>,
    /// The set name.
    pub set: &'a str,
    /// Logs and outputs (default /tmp/horizon/SET/).
    pub out: Option<PathBuf>,
    /// Where the service binaries are (default: next to this program).
    pub bin_dir: Option<&'a Path>,
    /// Extra arguments per service (appended after the graph's).
    pub extra_args: &'a dyn Fn(&str) -> Vec<OsString>,
}

/// A started set.
pub struct Deployment {
    /// The supervisor of its processes.
    pub sup: Supervisor,
    /// Its iceoryx2 names.
    pub names: ServiceNames,
    /// Run time 0 of the whole deployment (CLOCK_MONOTONIC ns).
    pub epoch_ns: u64,
    /// Where logs and outputs go.
    pub out: PathBuf,
    /// The experiment.
    pub scenario: Scenario,
    /// The set's lock file.
    pub lock_path: PathBuf,
    who: &'static str,
    lock: Option<Instance>,
}

/// How a stopped set ended.
pub struct Stopped {
    /// Restarts per service.
    pub restarts: Vec<(String, u32)>,
    /// Its iceoryx2 resources still there after the stop (and a grace period).
    pub left: Vec<String>,
}

/// Everything of set `names` still in shared memory: its services and its
/// nodes (`name (alive|dead)`).
pub fn leftovers(names: &ServiceNames) -> Vec<String> {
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
fn clean_stale(who: &str, names: &ServiceNames) -> Result<(), String> {
    // Readers that come and go (`horizon status`, `horizon goal`, the Python
    // client's `python-PID@SET` nodes) are not processes of the set: they
    // leave on their own.
    let client = |n: &str| n.starts_with("status-reader-") || n.starts_with("goal@") || n.starts_with("python-");
    // A process killed a moment ago may still hold its node's monitoring
    // lock while its threads are torn down (its main thread already shows
    // as a zombie), so a node that looks alive gets a few seconds to die.
    let until = Instant::now() + STALE_GRACE;
    let nodes = loop {
        let nodes = msg::leftover_nodes(names);
        if !nodes.iter().any(|(n, a)| *a && !client(n)) || Instant::now() >= until {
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
    eprintln!(
        "{who}: stale resources of an earlier instance: {before:?}; removed {removed} dead nodes' resources{}",
        if after.is_empty() { String::new() } else { format!("; still there: {after:?}") }
    );
    if after.is_empty() {
        Ok(())
    } else {
        Err(format!("stale iceoryx2 resources of set {:?} could not be removed: {after:?}", names.run_id()))
    }
}

impl Deployment {
    /// Checks everything, takes the lock and starts the set; `Err` is the
    /// exit status and the reason (2 bad input, 1 anything else).
    pub fn start(r: &Request<'_>) -> Result<Deployment, (u8, String)> {
        let bad = |m: String| (exit::BAD_INPUT, m);
        let failed = |m: String| (exit::FAILED, m);
        let scenario = horizon_scenario::load(r.experiment).map_err(|e| bad(e.to_string()))?;
        if scenario.rhc.is_none() || scenario.run.is_none() {
            return Err(bad(format!(
                "{}: an experiment needs [rhc] and [run] tables (this is a one-shot scenario: use `horizon solve`)",
                r.experiment.display()
            )));
        }
        let graph = load_graph(r.graph).map_err(bad)?;
        let names = ServiceNames::new(r.set).map_err(|e| bad(format!("--set: {e}")))?;
        if let Err(problems) = horizon_scenario::precheck(&scenario) {
            let all: Vec<String> = problems.iter().map(|p| format!("{}: {p}", r.experiment.display())).collect();
            return Err(failed(all.join("\n")));
        }
        let bins = crate::commands::run::bin_dir(r.bin_dir).map_err(failed)?;
        // One per set name: the lock is held until this process ends.
        let lock = instance::acquire(r.set).map_err(failed)?;
        let out = r.out.clone().unwrap_or_else(|| PathBuf::from(instance::LOCK_DIR).join(r.set));
        std::fs::create_dir_all(&out)
            .map_err(|e| bad(format!("--out {}: cannot create the output directory: {e}", out.display())))?;
        msg::iceoryx2::prelude::set_log_level_from_env_or(msg::iceoryx2::prelude::LogLevel::Error);
        clean_stale(r.who, &names).map_err(failed)?;
        // One epoch for the whole deployment: every restart is given the
        // same `--epoch-ns` (the supervisor starts a service with the same
        // arguments every time), so it rejoins the set's clock.
        let epoch_ns = monotonic_ns() + 2_000_000_000;
        let launch =
            Launch { bins: &bins, experiment: r.experiment, run_id: r.set, epoch_ns, duration_s: 0.0, out: Some(&out) };
        let mut specs = Vec::with_capacity(SERVICES.len());
        // Without the obstacle source when the world comes from outside.
        for name in graph.services() {
            let (stdout, stderr) = (out.join(format!("{name}.stdout.log")), out.join(format!("{name}.stderr.log")));
            for f in [&stdout, &stderr] {
                std::fs::File::create(f).map_err(|e| failed(format!("{}: {e}", f.display())))?;
            }
            let mut a = launch.args(&graph, name);
            if name == "plant" {
                // A trajectory would grow without end.
                a.push("--no-trajectory".into());
            }
            a.extend((r.extra_args)(name));
            let policy =
                graph.placement(name).policy(name).unwrap_or_else(|_| horizon_supervisor::Policy::default_for(name));
            specs.push(ServiceSpec::new(name, launch.program(name), stdout, stderr).args(a).policy(policy));
        }
        let sup =
            Supervisor::start(specs).map_err(|e| failed(format!("cannot start horizon-{}: {}", e.service, e.error)))?;
        let lock_path = lock.path.clone();
        Ok(Deployment { sup, names, epoch_ns, out, scenario, lock_path, who: r.who, lock: Some(lock) })
    }

    /// `service pid, …` of the running processes.
    pub fn pids(&self) -> String {
        let pids: Vec<String> =
            SERVICES.iter().map(|s| format!("{s} {}", self.sup.pid(s).map_or("-".into(), |p| p.to_string()))).collect();
        pids.join(", ")
    }

    /// Run time now (s since the deployment's epoch).
    pub fn t(&self) -> f64 {
        (monotonic_ns() as f64 - self.epoch_ns as f64) * 1e-9
    }

    /// Handles the supervisor's events (each said on stderr, and given to
    /// `seen`); returns the reason to stop the set, if one came up: a
    /// protective stop, a service given up on, or every process down.
    pub fn poll(&mut self, mut seen: impl FnMut(f64, &Event)) -> Option<String> {
        let t = self.t();
        let mut failure = None;
        for event in self.sup.poll(Instant::now()) {
            eprintln!("{}: t = {t:.1} s  {event}", self.who);
            seen(t, &event);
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
        if failure.is_none() && self.sup.all_down() {
            failure = Some("every service is down".into());
        }
        failure
    }

    /// Stops the set (after `failure`, a protective stop lets the drive
    /// come to rest first) and waits a little for its resources to go;
    /// releases the lock.
    pub fn stop(mut self, failure: Option<&str>) -> Stopped {
        // A protective stop lets the drive come to rest first: the plant,
        // alone now, brakes and locks its holding brake within BRAKE_MAX_S.
        if failure.is_some_and(|f| f.starts_with("protective stop") && !f.contains("horizon-plant ")) {
            let until = Instant::now() + Duration::from_secs_f64(horizon_plant_model::BRAKE_MAX_S + 0.5);
            while Instant::now() < until && self.sup.pid("plant").is_some() {
                std::thread::sleep(Duration::from_millis(20));
            }
        }
        self.sup.stop_all(Duration::from_secs(5));
        // A `horizon status` reading at this moment holds its node and the
        // status services for up to its timeout (3 s): give it that long.
        let mut left = leftovers(&self.names);
        let until = Instant::now() + Duration::from_secs(4);
        while !left.is_empty() && Instant::now() < until {
            msg::cleanup_dead_nodes();
            std::thread::sleep(Duration::from_millis(100));
            left = leftovers(&self.names);
        }
        let restarts = self.sup.restarts().into_iter().map(|(s, n)| (s.to_string(), n)).collect();
        drop(self.lock.take());
        Stopped { restarts, left }
    }
}
