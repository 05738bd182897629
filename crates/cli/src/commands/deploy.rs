//! `horizon deploy`: the service set as a long-running deployment managed
//! by the system's service manager instead of `horizon run`'s supervisor.
//!
//! `horizon deploy systemd --out DIR` writes, from the graph file, one unit
//! per service (`horizon-NAME-SERVICE.service`), a oneshot epoch unit
//! (`horizon-NAME-epoch.service`) and a target that groups them
//! (`horizon-NAME.target`). What `horizon run` does itself, systemd does
//! from the units:
//!
//! * placement: `CPUAffinity=` from `core`, `CPUSchedulingPolicy=fifo` and
//!   `CPUSchedulingPriority=` from `priority` (with `LimitRTPRIO=` so that
//!   the service's own `--priority` is granted to a non-root `User=` too),
//!   `LimitMEMLOCK=infinity` for `lock_memory`; the services still get
//!   `--core`, `--priority`, `--lock-memory` and report what was granted.
//! * supervision: `Restart=` from `restart` (on-failure, always, no),
//!   `RestartSec=` from `restart_backoff_ms` (systemd before 254 has no
//!   doubling: the delay stays at the first backoff), `StartLimitBurst=`
//!   `max_restarts` + 1 starts within `StartLimitIntervalSec=`
//!   `restart_window_s` (the supervisor allows that many restarts after
//!   the first start; one more and the unit stays failed).
//! * protective stop: the target `BindsTo=` every critical service. A
//!   critical unit that fails (its process dies, its watchdog fires, or it
//!   runs out of restarts) becomes inactive, so systemd stops the target,
//!   and the target's stop reaches every unit through `PartOf=`. `BindsTo=`
//!   was chosen because it is declarative, exists in every systemd, and
//!   reacts to the unit's state, whatever ended it; `OnFailure=` would need
//!   a helper unit that calls `systemctl stop`, and `PropagatesStopTo=`
//!   (systemd 249+) propagates stop *requests* only, not a process that
//!   died. While a critical unit waits for an automatic restart it counts
//!   as activating, so, as under the supervisor, only a critical service
//!   that stays down stops the set.
//! * order: epoch, plant, obstacles, planner, controller (`After=` chain,
//!   `horizon run`'s start order; systemd stops in the reverse order, the
//!   plant last).
//! * the epoch: services started or restarted one by one still share run
//!   time 0. The epoch unit (`Type=oneshot`, `RemainAfterExit=yes`) runs
//!   `horizon deploy epoch /run/horizon-NAME/epoch` once per start of the
//!   target: CLOCK_MONOTONIC now + 2 s, as `horizon run` picks it, written
//!   atomically in its `RuntimeDirectory=`. Every service gets
//!   `--epoch-file` with that path and reads it when it starts; a service
//!   restarted later reads the same epoch. Stopping or restarting the
//!   target stops the epoch unit too (`PartOf=`), which removes the folder,
//!   so the next start writes a new epoch; a reboot empties `/run` (and
//!   CLOCK_MONOTONIC starts again).
//! * liveness: the controller is `Type=notify` with `WatchdogSec=`: it
//!   sends `READY=1` once its deadline loop runs and `WATCHDOG=1` while the
//!   loop advances (horizon_rt's `Notifier`, a thread that is not
//!   real-time), so a hung loop is killed (SIGABRT) and, the controller
//!   being critical, the set stops. The other services are `Type=simple`:
//!   `After=` waits for a notify unit's readiness, which comes at the
//!   epoch, so a notifying plant would hold the planner's start-up past it;
//!   and for a simple unit the watchdog would run from the fork, before
//!   the loop could kick it.
//! * the run never ends by itself: `--duration 0` (run until SIGTERM, the
//!   services' common flag for long-running sets); `systemctl stop` sends
//!   SIGTERM and each service prints its summary line to the journal.
//!
//! Everything is checked before anything is written (exit 2 naming the
//! flag, file or key), and the set is written all or nothing: every unit to
//! a temporary file in `--out` first, then each renamed into place.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};

use horizon_messages::ServiceNames;
use horizon_rt::monotonic_ns;
use horizon_supervisor::{Policy, Restart};

use crate::exit;
use crate::graph::{load_graph, Epoch, Graph, Launch, SERVICES};
use crate::limits::whole;

/// `horizon deploy`'s command line.
#[derive(clap::Args, Debug)]
#[command(
    about = "Deploy the service set as long-running system services (systemd units)",
    long_about = "Deploy the service set as long-running system services.\n\n\
`horizon deploy systemd --out DIR` writes one systemd unit per service from the graph file, \
an epoch unit and a target that groups them; the README's Deployment section shows how to \
install, start, watch and stop them. `horizon deploy epoch FILE` is what the epoch unit runs."
)]
pub struct Args {
    /// What to deploy to.
    #[command(subcommand)]
    pub target: Target,
}

/// The deployment targets: `systemd` (the units) and `epoch` (what the
/// epoch unit runs).
// No doc comments on the variants: clap would take them over the `about`
// and `long_about` of their argument structs.
#[allow(missing_docs)]
#[derive(clap::Subcommand, Debug)]
pub enum Target {
    Systemd(SystemdArgs),
    Epoch(EpochArgs),
}

/// `horizon deploy systemd`'s command line.
#[derive(clap::Args, Debug)]
#[command(
    about = "Write systemd units for the service set: one per service, an epoch unit and a target",
    long_about = "Write systemd units for the service set, from the graph file: \
horizon-NAME-{plant,obstacles,planner,controller}.service, horizon-NAME-epoch.service (run time 0 \
shared by every service, rewritten at each start of the target) and horizon-NAME.target, which \
starts them all and stops them all when a critical service fails (a protective stop).\n\n\
From each service's table: core → CPUAffinity=, priority → CPUSchedulingPolicy=fifo, \
CPUSchedulingPriority= and LimitRTPRIO=, lock_memory → LimitMEMLOCK=infinity, restart → \
Restart= (on-failure, always, no), restart_backoff_ms → RestartSec=, max_restarts and \
restart_window_s → StartLimitBurst= (restarts + 1 starts) and StartLimitIntervalSec=, critical → \
the target BindsTo= the unit. The controller is Type=notify with WatchdogSec= (READY=1 once its \
deadline loop runs, WATCHDOG=1 while the loop advances). Every path in the units is absolute: \
the service binaries (--bin-dir, else next to this program), this program (the epoch unit) and \
the experiment. The services run until stopped (--duration 0).\n\n\
Examples:\n  \
horizon deploy systemd --out out/units\n  \
horizon deploy systemd --set lab --graph ops/graph.toml --experiment data/experiments/exp2.toml \
--bin-dir target/release --out out/units\n  \
sudo cp out/units/horizon-lab* /etc/systemd/system/ && sudo systemctl daemon-reload\n  \
sudo systemctl start horizon-lab.target\n\n\
Exit status: 0 the units were written; 1 they could not be written; 2 a bad graph file, \
experiment, --set, --bin-dir or --out (an existing file that is not a directory), named with \
what was expected."
)]
pub struct SystemdArgs {
    /// Placement and supervision of the services (the graph file of `horizon run`).
    /// Default: `ops/graph.toml` if it exists, else no pinning and no priorities.
    #[arg(long, value_name = "FILE")]
    pub graph: Option<PathBuf>,
    /// The set name: units `horizon-NAME-*`, services `horizon/NAME/...`
    /// (1-64 of [A-Za-z0-9_.-]).
    #[arg(long, value_name = "NAME", default_value = "default")]
    pub set: String,
    /// The experiment every service loads (its arm, obstacles, planner settings).
    #[arg(long, value_name = "FILE", default_value = "data/experiments/default.toml")]
    pub experiment: PathBuf,
    /// Where the service binaries are (default: next to this program).
    #[arg(long, value_name = "DIR")]
    pub bin_dir: Option<PathBuf>,
    /// The controller's WatchdogSec= (ms, 100-600000): systemd kills it when
    /// its loop has not advanced for this long.
    #[arg(long, value_name = "MS", default_value_t = 2000, allow_hyphen_values = true,
          value_parser = whole::<u64>(100, 600_000, "a watchdog timeout in ms"))]
    pub watchdog_ms: u64,
    /// Write the units into this directory (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// `horizon deploy epoch`'s command line.
#[derive(clap::Args, Debug)]
#[command(
    about = "Write run time 0 of a set (CLOCK_MONOTONIC ns) to an epoch file, atomically",
    long_about = "Write run time 0 of a set to FILE: CLOCK_MONOTONIC now + --ahead-ms, one decimal \
number in ns and a newline, atomically (a temporary file beside it, then a rename). The epoch unit \
of `horizon deploy systemd` runs it at each start of the set; every service reads the file with \
--epoch-file when it starts, so services started or restarted one by one share the epoch."
)]
pub struct EpochArgs {
    /// The epoch file to write (its folder must exist).
    #[arg(value_name = "FILE")]
    pub file: PathBuf,
    /// How far ahead (ms, 0-60000): the services' set-up (the planner
    /// builds its transcription) happens before run time 0.
    #[arg(long, value_name = "MS", default_value_t = EPOCH_AHEAD_MS, allow_hyphen_values = true,
          value_parser = whole::<u64>(0, 60_000, "a delay in ms"))]
    pub ahead_ms: u64,
}

/// Run time 0 lies this far after the epoch unit runs, as in `horizon run`.
const EPOCH_AHEAD_MS: u64 = 2_000;

/// Runs `horizon deploy`.
pub fn run(args: &Args) -> u8 {
    match &args.target {
        Target::Systemd(a) => systemd(a),
        Target::Epoch(a) => epoch(a),
    }
}

fn fail(code: u8, m: impl std::fmt::Display) -> u8 {
    eprintln!("horizon deploy: {m}");
    code
}

fn epoch(a: &EpochArgs) -> u8 {
    let ns = monotonic_ns() + a.ahead_ms * 1_000_000;
    match horizon_service::write_epoch_file(&a.file, ns) {
        Ok(()) => {
            println!("{ns}");
            exit::OK
        }
        Err(e) => fail(exit::FAILED, e),
    }
}

/// Everything a unit is made of, checked.
struct Plan {
    set: String,
    graph: Graph,
    /// Where the graph came from (for the units' header).
    graph_name: String,
    bins: PathBuf,
    horizon: PathBuf,
    experiment: PathBuf,
    watchdog_ms: u64,
}

impl Plan {
    fn unit(&self, what: &str) -> String {
        format!("horizon-{}-{what}.service", self.set)
    }
    fn target(&self) -> String {
        format!("horizon-{}.target", self.set)
    }
    fn epoch_file(&self) -> PathBuf {
        PathBuf::from(format!("/run/horizon-{}/epoch", self.set))
    }
}

fn systemd(a: &SystemdArgs) -> u8 {
    let plan = match check(a) {
        Ok(p) => p,
        Err(e) => return fail(exit::BAD_INPUT, e),
    };
    let units = match render(&plan) {
        Ok(u) => u,
        Err(e) => return fail(exit::BAD_INPUT, e),
    };
    if let Err(e) = std::fs::create_dir_all(&a.out) {
        return fail(exit::BAD_INPUT, format!("--out {}: cannot create the directory: {e}", a.out.display()));
    }
    if let Err(e) = write_all(&a.out, &units) {
        return fail(exit::FAILED, e);
    }
    let out = std::fs::canonicalize(&a.out).unwrap_or_else(|_| a.out.clone());
    println!("horizon deploy: wrote {} units for set {:?} to {}:", units.len(), plan.set, out.display());
    for (name, _) in &units {
        println!("  {}", out.join(name).display());
    }
    let t = plan.target();
    println!(
        "\nInstall and start (as root):\n  \
         cp {dir}/horizon-{set}.target {dir}/horizon-{set}-*.service /etc/systemd/system/\n  \
         systemctl daemon-reload\n  \
         systemctl start {t}            # `systemctl enable {t}` to start it at boot\n\
         Watch:\n  \
         systemctl status {t} 'horizon-{set}-*'\n  \
         journalctl -f -u 'horizon-{set}-*'\n\
         Stop:\n  \
         systemctl stop {t}",
        dir = out.display(),
        set = plan.set,
    );
    exit::OK
}

/// Every input checked, paths made absolute.
fn check(a: &SystemdArgs) -> Result<Plan, String> {
    ServiceNames::new(&a.set).map_err(|e| format!("--set {:?}: {e}", a.set))?;
    if a.out.exists() && !a.out.is_dir() {
        return Err(format!(
            "--out {}: exists and is not a directory (expected a directory for the units)",
            a.out.display()
        ));
    }
    let graph = load_graph(a.graph.as_deref())?;
    let graph_name = match &a.graph {
        Some(g) => g.display().to_string(),
        None if Path::new(crate::graph::DEFAULT_GRAPH).is_file() => crate::graph::DEFAULT_GRAPH.to_string(),
        None => "none (no pinning, no priorities)".to_string(),
    };
    if !a.experiment.is_file() {
        return Err(format!(
            "--experiment {}: no such file (expected an experiment TOML file)",
            a.experiment.display()
        ));
    }
    let experiment =
        std::fs::canonicalize(&a.experiment).map_err(|e| format!("--experiment {}: {e}", a.experiment.display()))?;
    let spec =
        experiment.to_str().ok_or_else(|| format!("--experiment {}: expected a UTF-8 path", experiment.display()))?;
    horizon_scenario::experiment::load(spec).map_err(|e| format!("--experiment: {e}"))?;
    let bins = match &a.bin_dir {
        Some(d) => std::fs::canonicalize(d).map_err(|e| format!("--bin-dir {}: {e}", d.display()))?,
        None => this_program()?.parent().map(Path::to_path_buf).ok_or("cannot locate this program's folder")?,
    };
    for s in SERVICES {
        let p = bins.join(format!("horizon-{s}"));
        if !p.is_file() {
            return Err(format!(
                "{}: service binary not found (expected horizon-{s} in {}; build them with \
                 `cargo build --release --workspace`, or pass --bin-dir)",
                p.display(),
                if a.bin_dir.is_some() { "--bin-dir" } else { "this program's folder" }
            ));
        }
    }
    Ok(Plan {
        set: a.set.clone(),
        graph,
        graph_name,
        bins,
        horizon: this_program()?,
        experiment,
        watchdog_ms: a.watchdog_ms,
    })
}

fn this_program() -> Result<PathBuf, String> {
    std::env::current_exe().and_then(std::fs::canonicalize).map_err(|e| format!("cannot locate this program: {e}"))
}

/// One argument of an `Exec*=` line: as is when it is plain, else in double
/// quotes with `\` and `"` escaped; `%` (specifiers) and `$` (variables)
/// doubled so that systemd passes them through. Unit files are UTF-8.
fn exec_word(arg: &OsStr) -> Result<String, String> {
    let s = arg.to_str().ok_or_else(|| format!("{}: expected a UTF-8 path or argument", arg.to_string_lossy()))?;
    if s.chars().any(|c| c.is_control()) {
        return Err(format!("{s:?}: expected an argument without control characters"));
    }
    let escaped = s.replace('%', "%%").replace('$', "$$");
    let plain = !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || "_./:=+,@-".contains(c));
    Ok(if plain { escaped } else { format!("\"{}\"", escaped.replace('\\', "\\\\").replace('"', "\\\"")) })
}

fn exec_line(program: &Path, args: &[std::ffi::OsString]) -> Result<String, String> {
    let mut words = vec![exec_word(program.as_os_str())?];
    for a in args {
        words.push(exec_word(a)?);
    }
    Ok(words.join(" "))
}

/// systemd's spelling of a restart policy.
fn restart_name(r: Restart) -> &'static str {
    match r {
        Restart::OnFailure => "on-failure",
        Restart::Always => "always",
        Restart::Never => "no",
    }
}

/// A duration in ms as systemd reads it.
fn ms(d: std::time::Duration) -> String {
    format!("{}ms", d.as_millis())
}

fn header(plan: &Plan) -> String {
    format!(
        "# Generated by `horizon deploy systemd` (set {}, graph {}): change the graph file and\n\
         # generate again rather than editing this file.\n",
        plan.set, plan.graph_name
    )
}

/// The unit of service `name`, started after `after` (the previous in the chain).
fn service_unit(plan: &Plan, name: &str, after: &str) -> Result<String, String> {
    let p = plan.graph.placement(name);
    let policy = p.policy(name).map_err(|e| e.join("\n"))?;
    let launch = Launch {
        bins: &plan.bins,
        experiment: &plan.experiment,
        run_id: &plan.set,
        epoch_ns: 0, // not used: the epoch comes from the file
        duration_s: 0.0,
        out: None,
    };
    let epoch_file = plan.epoch_file();
    let exec = exec_line(&launch.program(name), &launch.args_with_epoch(&plan.graph, name, Epoch::File(&epoch_file)))?;
    let Policy { restart, critical, backoff, budget } = policy;
    let mut u = header(plan);
    u += "[Unit]\n";
    u += &format!(
        "Description=horizon set {set}: {name}{crit}\n",
        set = plan.set,
        crit = if critical { " (critical: its loss stops the set)" } else { "" }
    );
    u += &format!("PartOf={}\n", plan.target());
    u += &format!("Requires={}\n", plan.unit("epoch"));
    u += &format!("After={after}\n");
    u += &format!("StartLimitIntervalSec={}\n", ms(budget.window));
    u += &format!("StartLimitBurst={}\n", budget.restarts.saturating_add(1));
    u += "\n[Service]\n";
    if name == "controller" {
        u += "Type=notify\nNotifyAccess=main\n";
        u += &format!("WatchdogSec={}ms\n", plan.watchdog_ms);
    } else {
        u += "Type=simple\n";
    }
    u += &format!("ExecStart={exec}\n");
    u += &format!("Restart={}\n", restart_name(restart));
    u += &format!("RestartSec={}\n", ms(backoff.initial));
    if let Some(core) = p.core {
        u += &format!("CPUAffinity={core}\n");
    }
    if let Some(prio) = p.priority {
        u += &format!("CPUSchedulingPolicy=fifo\nCPUSchedulingPriority={prio}\nLimitRTPRIO={prio}\n");
    }
    if p.lock_memory {
        u += "LimitMEMLOCK=infinity\n";
    }
    u += "\n[Install]\n";
    u += &format!("WantedBy={}\n", plan.target());
    Ok(u)
}

fn epoch_unit(plan: &Plan) -> Result<String, String> {
    let file = plan.epoch_file();
    let exec = exec_line(&plan.horizon, &["deploy".into(), "epoch".into(), file.into_os_string()])?;
    let mut u = header(plan);
    u += "[Unit]\n";
    u += &format!("Description=horizon set {}: run time 0 of its services (the epoch file)\n", plan.set);
    u += &format!("PartOf={}\n", plan.target());
    u += "\n[Service]\nType=oneshot\nRemainAfterExit=yes\n";
    u += &format!("RuntimeDirectory=horizon-{}\n", plan.set);
    u += &format!("ExecStart={exec}\n");
    u += "\n[Install]\n";
    u += &format!("WantedBy={}\n", plan.target());
    Ok(u)
}

fn target_unit(plan: &Plan) -> String {
    let services = plan.graph.services();
    let units: Vec<String> = services.iter().map(|s| plan.unit(s)).collect();
    let critical: Vec<String> = services
        .iter()
        .filter(|s| plan.graph.placement(s).policy(s).map(|p| p.critical).unwrap_or(false))
        .map(|s| plan.unit(s))
        .collect();
    let wanted: Vec<String> = std::iter::once(plan.unit("epoch")).chain(units.iter().cloned()).collect();
    let mut u = header(plan);
    u += "[Unit]\n";
    u += &format!("Description=horizon set {}: plant, obstacles, planner and controller\n", plan.set);
    u += &format!("Wants={}\n", wanted.join(" "));
    if !critical.is_empty() {
        // The protective stop: a critical unit that goes down takes the target down.
        u += &format!("BindsTo={}\n", critical.join(" "));
    }
    u += &format!("After={}\n", wanted.join(" "));
    u += "\n[Install]\nWantedBy=multi-user.target\n";
    u
}

/// Every unit of the set: (file name, text).
fn render(plan: &Plan) -> Result<Vec<(String, String)>, String> {
    let mut units = vec![(plan.target(), target_unit(plan)), (plan.unit("epoch"), epoch_unit(plan)?)];
    let mut after = plan.unit("epoch");
    // With `[obstacles] external = true` the world is an outside publisher: no obstacle unit.
    for name in plan.graph.services() {
        let chain = if after == plan.unit("epoch") { after.clone() } else { format!("{} {after}", plan.unit("epoch")) };
        units.push((plan.unit(name), service_unit(plan, name, &chain)?));
        after = plan.unit(name);
    }
    Ok(units)
}

/// All or nothing: every unit to a temporary file first (synced), then each
/// renamed over its name; on any error the temporary files are removed and
/// the units already there are left as they were.
fn write_all(dir: &Path, units: &[(String, String)]) -> Result<(), String> {
    use std::io::Write;
    let tmp = |name: &str| dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let cleanup = || {
        for (name, _) in units {
            let _ = std::fs::remove_file(tmp(name));
        }
    };
    for (name, text) in units {
        let written =
            std::fs::File::create(tmp(name)).and_then(|mut f| f.write_all(text.as_bytes()).and_then(|_| f.sync_all()));
        if let Err(e) = written {
            cleanup();
            return Err(format!("{}: cannot write: {e}", dir.join(name).display()));
        }
    }
    for (name, _) in units {
        if let Err(e) = std::fs::rename(tmp(name), dir.join(name)) {
            cleanup();
            return Err(format!("{}: cannot write: {e}", dir.join(name).display()));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exec_words_are_quoted_and_escaped() {
        assert_eq!(exec_word(OsStr::new("/usr/bin/horizon-plant")).unwrap(), "/usr/bin/horizon-plant");
        assert_eq!(exec_word(OsStr::new("--core")).unwrap(), "--core");
        assert_eq!(exec_word(OsStr::new("/a b/c")).unwrap(), "\"/a b/c\"");
        assert_eq!(exec_word(OsStr::new("50%")).unwrap(), "\"50%%\"");
        assert_eq!(exec_word(OsStr::new("$HOME")).unwrap(), "\"$$HOME\"");
        assert_eq!(exec_word(OsStr::new("a\"b\\c")).unwrap(), "\"a\\\"b\\\\c\"");
        assert_eq!(exec_word(OsStr::new("")).unwrap(), "\"\"");
        assert!(exec_word(OsStr::new("a\nb")).is_err());
    }
}
