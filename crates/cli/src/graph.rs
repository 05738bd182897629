//! The graph file (`ops/graph.toml`, `--graph FILE`): where each service
//! runs (core, SCHED_FIFO priority, locked memory, extra arguments) and how
//! it is supervised (restart policy, backoff, budget, criticality), checked
//! before anything starts; and [`Launch`], the command line of each service
//! that follows from it (shared by every command that starts the set).

use std::io::Read;
use std::path::Path;

use horizon_supervisor::{Policy, PolicyKeys};
use serde::Deserialize;

/// One service's table.
#[allow(missing_docs)]
#[derive(Deserialize, Default, Debug, Clone)]
#[serde(deny_unknown_fields)]
pub struct Placement {
    // Signed, so that a negative value gets our message, not serde's.
    pub core: Option<i64>,
    pub priority: Option<i64>,
    #[serde(default)]
    pub lock_memory: bool,
    #[serde(default)]
    pub args: Vec<String>,
    /// `[obstacles]` only: the set's world is an outside publisher on
    /// world/obstacles (a perception stack, a Python script): the scripted
    /// obstacle source is not started and the plant judges collisions
    /// against the sets observed on the topic (`horizon-plant --external-obstacles`).
    #[serde(default)]
    pub external: bool,
    // Supervision (horizon_supervisor::PolicyKeys; serde cannot flatten
    // into a table that refuses unknown keys, so they are listed here).
    restart: Option<String>,
    critical: Option<bool>,
    restart_backoff_ms: Option<i64>,
    restart_backoff_max_ms: Option<i64>,
    max_restarts: Option<i64>,
    restart_window_s: Option<f64>,
}

impl Graph {
    /// Whether the world comes from outside (`[obstacles] external = true`).
    pub fn external_obstacles(&self) -> bool {
        self.obstacles.external
    }
    /// The services this graph starts, in start order: [`SERVICES`] without
    /// the obstacle source when the world comes from outside.
    pub fn services(&self) -> Vec<&'static str> {
        SERVICES.iter().copied().filter(|s| *s != "obstacles" || !self.external_obstacles()).collect()
    }
    /// The table of `service`.
    pub fn placement(&self, service: &str) -> &Placement {
        match service {
            "plant" => &self.plant,
            "obstacles" => &self.obstacles,
            "planner" => &self.planner,
            _ => &self.controller,
        }
    }
}

impl Placement {
    /// The service's supervision policy: its default with this table's keys over it.
    pub fn policy(&self, service: &str) -> Result<Policy, Vec<String>> {
        Policy::resolve(
            service,
            &PolicyKeys {
                restart: self.restart.clone(),
                critical: self.critical,
                restart_backoff_ms: self.restart_backoff_ms,
                restart_backoff_max_ms: self.restart_backoff_max_ms,
                max_restarts: self.max_restarts,
                restart_window_s: self.restart_window_s,
            },
        )
    }
}

/// The whole file: one table per service.
#[allow(missing_docs)]
#[derive(Deserialize, Default, Debug)]
#[serde(deny_unknown_fields)]
pub struct Graph {
    #[serde(default)]
    pub plant: Placement,
    #[serde(default)]
    pub obstacles: Placement,
    #[serde(default)]
    pub planner: Placement,
    #[serde(default)]
    pub controller: Placement,
}

/// The default placement file, used when `--graph` is not given.
pub const DEFAULT_GRAPH: &str = "ops/graph.toml";

/// Largest graph file (bytes): a placement file is a few hundred bytes.
const MAX_GRAPH_BYTES: u64 = 1 << 20;

/// Loads and checks a graph file as `horizon run --graph FILE` does, before
/// anything starts (for tests: the mutation fuzz goes through it).
pub fn check_graph_file(path: &Path) -> Result<(), String> {
    load_graph(Some(path)).map(|_| ())
}

/// Loads and checks a graph file (`given`, else [`DEFAULT_GRAPH`] when it
/// exists, else no placement at all); the error names the file and the key.
pub fn load_graph(given: Option<&Path>) -> Result<Graph, String> {
    let path = match given {
        Some(p) if !p.exists() => return Err(format!("--graph {}: no such file", p.display())),
        Some(p) => p,
        // No default graph file (run from outside the repository): no
        // pinning, no priorities (a plain default).
        None if !Path::new(DEFAULT_GRAPH).is_file() => return Ok(Graph::default()),
        None => Path::new(DEFAULT_GRAPH),
    };
    let text = read_small_file(path, MAX_GRAPH_BYTES).map_err(|e| format!("{}: {e}", path.display()))?;
    let graph: Graph = toml::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    check_graph(&graph)
        .map_err(|errors| errors.iter().map(|e| format!("{}: {e}", path.display())).collect::<Vec<_>>().join("\n"))?;
    Ok(graph)
}

/// A regular file of at most `cap` bytes, as text: a FIFO, a device or a
/// directory is refused before it is opened (a FIFO would block, /dev/zero
/// never ends), and the read itself stops after `cap` + 1 bytes.
fn read_small_file(path: &Path, cap: u64) -> Result<String, String> {
    let meta = std::fs::metadata(path).map_err(|e| e.to_string())?;
    if !meta.is_file() {
        return Err("expected a regular file (not a directory, FIFO or device)".into());
    }
    if meta.len() > cap {
        return Err(format!("expected a file of at most {cap} bytes, got {}", meta.len()));
    }
    let mut bytes = Vec::new();
    std::fs::File::open(path).and_then(|f| f.take(cap + 1).read_to_end(&mut bytes)).map_err(|e| e.to_string())?;
    if bytes.len() as u64 > cap {
        return Err(format!("expected a file of at most {cap} bytes, got more"));
    }
    String::from_utf8(bytes).map_err(|_| "expected UTF-8 text".to_string())
}

/// Each service's core and priority against this machine: the core an
/// online CPU, the priority within SCHED_FIFO's range.
fn check_graph(g: &Graph) -> Result<(), Vec<String>> {
    let mut errors = Vec::new();
    let cpus = horizon_rt::online_cpus();
    let (lo, hi) = horizon_rt::fifo_priorities();
    for (name, p) in
        [("plant", &g.plant), ("obstacles", &g.obstacles), ("planner", &g.planner), ("controller", &g.controller)]
    {
        if p.external && name != "obstacles" {
            errors.push(format!(
                "[{name}] external = true: only [obstacles] takes `external` (the world comes from outside)"
            ));
        }
        if let Some(core) = p.core {
            if !(0..cpus as i64).contains(&core) {
                errors.push(format!(
                    "[{name}] core = {core}: expected a CPU from 0 to {} (this machine has {cpus} online CPUs)",
                    cpus - 1
                ));
            }
        }
        if let Err(e) = p.policy(name) {
            errors.extend(e);
        }
        if let Some(prio) = p.priority {
            if !(lo as i64..=hi as i64).contains(&prio) {
                errors.push(format!(
                    "[{name}] priority = {prio}: expected a SCHED_FIFO priority from {lo} to {hi} (sched_get_priority_min/max)"
                ));
            }
        }
    }
    if errors.is_empty() {
        Ok(())
    } else {
        Err(errors)
    }
}

/// The services of a set, in start order (sources first, so no one waits on an empty topic long).
pub const SERVICES: [&str; 4] = ["plant", "obstacles", "planner", "controller"];

/// What every service of one set is started with.
pub struct Launch<'a> {
    /// Where the `horizon-NAME` binaries are.
    pub bins: &'a Path,
    /// The experiment file.
    pub experiment: &'a Path,
    /// The run id (set name) that namespaces the services.
    pub run_id: &'a str,
    /// Run time 0 (CLOCK_MONOTONIC ns).
    pub epoch_ns: u64,
    /// The run's length (s).
    pub duration_s: f64,
    /// Each service writes its outputs under `out/NAME` (none when `None`).
    pub out: Option<&'a Path>,
}

/// How the services of a set learn run time 0.
pub enum Epoch<'a> {
    /// `--epoch-ns NS`: the set is started together (`horizon run`).
    Ns(u64),
    /// `--epoch-file PATH`: each service reads it when it starts (the
    /// systemd units, started and restarted one by one).
    File(&'a Path),
}

impl Launch<'_> {
    /// The command line of service `name` under `graph`, without the
    /// program, with `--epoch-ns` [`Launch::epoch_ns`].
    pub fn args(&self, graph: &Graph, name: &str) -> Vec<std::ffi::OsString> {
        self.args_with_epoch(graph, name, Epoch::Ns(self.epoch_ns))
    }

    /// The command line of service `name` under `graph` with the epoch
    /// given as `epoch` (`epoch_ns` is then not used).
    pub fn args_with_epoch(&self, graph: &Graph, name: &str, epoch: Epoch<'_>) -> Vec<std::ffi::OsString> {
        let p = graph.placement(name);
        let mut a: Vec<std::ffi::OsString> = vec!["--experiment".into(), self.experiment.as_os_str().to_owned()];
        a.push("--run-id".into());
        a.push(self.run_id.into());
        match epoch {
            Epoch::Ns(ns) => {
                a.push("--epoch-ns".into());
                a.push(ns.to_string().into());
            }
            Epoch::File(f) => {
                a.push("--epoch-file".into());
                a.push(f.as_os_str().to_owned());
            }
        }
        a.push("--duration".into());
        a.push(self.duration_s.to_string().into());
        if let Some(out) = self.out {
            a.push("--out".into());
            a.push(out.join(name).into_os_string());
        }
        if let Some(core) = p.core {
            a.push("--core".into());
            a.push(core.to_string().into());
        }
        if let Some(prio) = p.priority {
            a.push("--priority".into());
            a.push(prio.to_string().into());
        }
        if p.lock_memory {
            a.push("--lock-memory".into());
        }
        if name == "plant" && graph.external_obstacles() {
            a.push("--external-obstacles".into());
        }
        a.extend(p.args.iter().map(Into::into));
        a
    }

    /// The program of service `name`.
    pub fn program(&self, name: &str) -> std::path::PathBuf {
        self.bins.join(format!("horizon-{name}"))
    }
}
