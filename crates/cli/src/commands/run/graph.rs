//! The graph file (`ops/graph.toml`, `--graph FILE`): where each service
//! runs (core, SCHED_FIFO priority, locked memory, extra arguments) and how
//! it is supervised (restart policy, backoff, budget, criticality), checked
//! before anything starts.

use std::io::Read;
use std::path::Path;

use horizon_supervisor::{Policy, PolicyKeys};
use serde::Deserialize;

/// One service's table.
#[derive(Deserialize, Default, Debug, Clone)]
#[serde(deny_unknown_fields)]
pub(super) struct Placement {
    // Signed, so that a negative value gets our message, not serde's.
    pub core: Option<i64>,
    pub priority: Option<i64>,
    #[serde(default)]
    pub lock_memory: bool,
    #[serde(default)]
    pub args: Vec<String>,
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
#[derive(Deserialize, Default, Debug)]
#[serde(deny_unknown_fields)]
pub(super) struct Graph {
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
pub(super) const DEFAULT_GRAPH: &str = "ops/graph.toml";

/// Largest graph file (bytes): a placement file is a few hundred bytes.
const MAX_GRAPH_BYTES: u64 = 1 << 20;

/// Loads and checks a graph file as `horizon run --graph FILE` does, before
/// anything starts (for tests: the mutation fuzz goes through it).
pub fn check_graph_file(path: &Path) -> Result<(), String> {
    load_graph(Some(path)).map(|_| ())
}

pub(super) fn load_graph(given: Option<&Path>) -> Result<Graph, String> {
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
    check_graph(&graph).map_err(|errors| {
        errors.iter().map(|e| format!("{}: {e}", path.display())).collect::<Vec<_>>().join("\nhorizon run: ")
    })?;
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
