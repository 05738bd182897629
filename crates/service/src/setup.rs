//! What every service does before it touches shared memory: the start stamp
//! and the signal handler ([`begin`]), the checks and loads of the common
//! options ([`setup`]), and the one way a service gives up ([`fail`]).

use horizon_messages as msg;
use horizon_rt::{monotonic_ns, shutdown, OverrunPolicy};

use crate::args::CommonArgs;
use crate::ports::Ports;
use crate::runtime::Runtime;

/// Reports a fatal setup error on stderr (`horizon-SERVICE: MESSAGE`) and
/// exits with status 2.
pub fn fail(service: &str, msg: impl std::fmt::Display) -> ! {
    eprintln!("horizon-{service}: {msg}");
    std::process::exit(2)
}

/// The first line of every service `main`: takes the start stamp (for the
/// default epoch) and installs the SIGINT/SIGTERM handler, before the
/// arguments are parsed.
pub fn begin() -> u64 {
    let start_ns = monotonic_ns();
    shutdown::install();
    horizon_rt::silence::install();
    start_ns
}

/// What every service sets up from its [`CommonArgs`] before it touches
/// shared memory: the run's service names, the overrun policy and the
/// loaded experiment. Every failure exits through [`fail`] with a message
/// naming the option or the file (and, for an experiment file, the key).
pub struct Setup<E> {
    /// The service's short name (`plant`, `controller`, …).
    pub service: &'static str,
    /// CLOCK_MONOTONIC ns when the process started ([`begin`]).
    pub start_ns: u64,
    /// The iceoryx2 service names of the run (`--run-id`).
    pub names: msg::ServiceNames,
    /// What the deadline loop does on an overrun (`--overrun`).
    pub policy: OverrunPolicy,
    /// The loaded `--experiment`.
    pub experiment: E,
    /// Run time 0 (CLOCK_MONOTONIC ns): `--epoch-ns`, `--epoch-file` (read
    /// once, here) or 200 ms after the start.
    pub epoch_ns: u64,
}

/// [`Setup`] for `service` (e.g. `"plant"`): checks `--core`,
/// `--priority` and `--epoch-ns` / `--epoch-file` ([`CommonArgs::check`],
/// the file read once) and `--run-id`,
/// and loads `--experiment` with `load` (the services pass
/// `horizon_scenario::experiment::load`, which knows the built-ins).
pub fn setup<E, X: std::fmt::Display>(
    service: &'static str,
    common: &CommonArgs,
    start_ns: u64,
    load: impl FnOnce(&str) -> Result<E, X>,
) -> Setup<E> {
    common.check(start_ns).unwrap_or_else(|e| fail(service, e));
    // Checked just above: the file was readable a moment ago.
    let epoch_ns = common.epoch(start_ns).unwrap_or_else(|e| fail(service, e));
    let policy = common.policy();
    let names = msg::ServiceNames::new(&common.run_id).unwrap_or_else(|e| fail(service, e));
    let experiment = load(&common.experiment).unwrap_or_else(|e| fail(service, e));
    Setup { service, start_ns, names, policy, experiment, epoch_ns }
}

impl<E> Setup<E> {
    /// Exits with a setup error of this service.
    pub fn fail(&self, m: impl std::fmt::Display) -> ! {
        fail(self.service, m)
    }
    /// Creates this process's iceoryx2 node (the first touch of shared memory).
    pub fn connect(&self) -> Ports {
        Ports::new(self.service, &self.names)
    }
    /// The runtime of a run of `duration_s` seconds from the epoch
    /// ([`Setup::epoch_ns`]; 0 s: until SIGINT or SIGTERM), writing to
    /// `--out`, publishing its live status.
    pub fn runtime(&self, common: &CommonArgs, duration_s: f64) -> Runtime {
        let epoch_ns = self.epoch_ns;
        let end_ns = if duration_s == 0.0 { u64::MAX } else { epoch_ns + (duration_s * 1e9) as u64 };
        Runtime {
            service: self.service,
            run_id: common.run_id.clone(),
            out: common.out.clone(),
            epoch_ns,
            end_ns,
            start_ns: self.start_ns,
            telemetry: true,
            status_log: common.status_log.clone(),
        }
    }
}

impl Setup<horizon_scenario::Scenario> {
    /// The run length: `--duration`, else the experiment's `[run] duration`,
    /// else the task's duration and one more second to settle.
    pub fn duration(&self, common: &CommonArgs) -> f64 {
        let s = &self.experiment;
        common.run_duration(s.run.map(|r| r.duration), s.task.duration + 1.0)
    }
}
