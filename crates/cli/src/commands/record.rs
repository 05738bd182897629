//! `horizon record`: record every topic of a running set to an MCAP file
//! until Ctrl-C / SIGTERM or `--duration`, then say what was recorded.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use horizon_messages::{self as msg, ServiceNames};
use horizon_rt::shutdown;

use crate::exit;
use crate::graph::SERVICES;
use crate::limits::{self, real};
use crate::record::{metadata, Recorder};

/// `horizon record`'s command line.
#[derive(clap::Args, Debug)]
#[command(
    about = "Record every topic of a running set to an MCAP file (for Foxglove, `horizon report`)",
    long_about = "Record every topic of a running set (`horizon up --set NAME`, `horizon run --set NAME`) \
to an MCAP file: arm/state, arm/torque, world/obstacles, plan/horizon, plan/goal, plan/goal_status \
and each service's status/SERVICE, one channel each, JSON messages with a JSON schema per message \
type, so Foxglove opens and plots it without plugins. Each message's log time is its publish stamp, \
its publish time the recorder's receive stamp (both CLOCK_MONOTONIC ns, also in the message as \
header.publish_ns and receive_ns).\n\n\
The recorder is an observer: its own process, with the deep subscriber queues the services admit \
for observers, so it never slows the loop; what it cannot keep is counted (dropped: its write \
queue was full; missed: gaps in the sequence numbers) and printed, never lost silently. The file \
is written as FILE.partial and renamed to FILE when the recording is complete. The recorder leaves \
as soon as the set stops (and `horizon run` waits for it, so nothing of the set is left behind).\n\n\
Examples:\n  \
horizon up --set lab &\n  \
horizon record --set lab --out lab.mcap --duration 10\n  \
horizon record --set lab --out lab.mcap --experiment data/experiments/default.toml   # until Ctrl-C\n  \
horizon report lab.mcap --out out/lab\n\n\
`horizon run --record FILE.mcap` records a run the same way, with the run's report inside.\n\n\
Exit status: 0 recorded; 1 no such set is running, or the recording failed; 2 a bad command line."
)]
pub struct Args {
    /// The set to record (its services are `horizon/NAME/...`).
    #[arg(long, value_name = "NAME", default_value = "default")]
    pub set: String,
    /// The MCAP file to write (written as FILE.partial until complete).
    #[arg(long, value_name = "FILE.mcap")]
    pub out: PathBuf,
    /// Stop after S seconds, in (0, 86400]; default: until Ctrl-C or SIGTERM.
    #[arg(long, value_name = "S", allow_hyphen_values = true,
          value_parser = real(0.0, true, limits::MAX_RUN_S, "a recording length in seconds"))]
    pub duration: Option<f64>,
    /// The experiment file the set runs, stored in the recording (for
    /// `horizon report`'s plots and clearance, and `horizon replay`).
    #[arg(long, value_name = "FILE")]
    pub experiment: Option<PathBuf>,
    /// Print exactly one JSON object on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
}

fn fail(code: u8, m: impl std::fmt::Display) -> u8 {
    eprintln!("horizon record: {m}");
    code
}

/// The metadata records a recording starts with: `horizon` (run id, when
/// and by what) and `experiment` (its path and text) when one is given.
pub fn start_metadata(run_id: &str, experiment: Option<&Path>) -> Result<Vec<mcap::records::Metadata>, String> {
    let mut m = vec![metadata(
        "horizon",
        &[
            ("run_id", run_id.to_string()),
            ("recorder", format!("horizon {}", env!("CARGO_PKG_VERSION"))),
            ("start_ns", msg::monotonic_ns().to_string()),
        ],
    )];
    if let Some(p) = experiment {
        let text = std::fs::read_to_string(p).map_err(|e| format!("{}: cannot read: {e}", p.display()))?;
        m.push(metadata("experiment", &[("path", p.display().to_string()), ("text", text)]));
    }
    Ok(m)
}

/// The `recording` metadata record: the per-topic counts as JSON.
pub fn counts_metadata(counts: &[crate::record::recorder::TopicCount]) -> mcap::records::Metadata {
    let v: serde_json::Map<String, serde_json::Value> = counts
        .iter()
        .map(|c| {
            let v = serde_json::json!({ "received": c.received, "dropped": c.dropped, "missed": c.missed });
            (c.topic.clone(), v)
        })
        .collect();
    metadata(
        "recording",
        &[
            ("counts", serde_json::Value::Object(v).to_string()),
            ("dropped", counts.iter().map(|c| c.dropped).sum::<u64>().to_string()),
            ("missed", counts.iter().map(|c| c.missed).sum::<u64>().to_string()),
        ],
    )
}

/// Whether a service of the set (or the `horizon run`/`up` that started it)
/// is still alive: any live node of the set but observers' (a recorder,
/// `horizon goal`, a Python client).
fn set_alive(names: &ServiceNames) -> bool {
    msg::leftover_nodes(names).iter().any(|(n, alive)| {
        *alive
            && (SERVICES.iter().any(|s| n.starts_with(&format!("{s}@")))
                || n.starts_with("run@")
                || n.starts_with("up@"))
    })
}

/// Runs the command; returns the exit status.
pub fn run(args: &Args) -> u8 {
    let names = match ServiceNames::new(&args.set) {
        Ok(n) => n,
        Err(e) => return fail(exit::BAD_INPUT, format!("--set: {e}")),
    };
    let dir = args.out.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if !dir.is_dir() || args.out.is_dir() {
        return fail(
            exit::BAD_INPUT,
            format!("--out {}: expected a file in an existing directory", args.out.display()),
        );
    }
    if let Some(p) = &args.experiment {
        if !p.is_file() {
            return fail(exit::BAD_INPUT, format!("--experiment {}: no such file", p.display()));
        }
    }
    msg::iceoryx2::prelude::set_log_level_from_env_or(msg::iceoryx2::prelude::LogLevel::Error);
    if msg::leftover_services(&names).is_empty() {
        return fail(
            exit::FAILED,
            format!(
                "no set named {:?} is running (no service horizon/{}/...; start one with `horizon up --set {}`)",
                args.set, args.set, args.set
            ),
        );
    }
    let meta = match start_metadata(names.run_id(), args.experiment.as_deref()) {
        Ok(m) => m,
        Err(e) => return fail(exit::BAD_INPUT, format!("--experiment {e}")),
    };
    shutdown::install();
    let mut rec = match Recorder::start(&names, &SERVICES, &args.out, meta) {
        Ok(r) => r,
        Err(e) => return fail(exit::FAILED, e),
    };
    eprintln!(
        "horizon record: recording set {} to {}{}",
        args.set,
        args.out.display(),
        args.duration.map_or(" until Ctrl-C".into(), |d| format!(" for {d} s"))
    );
    let start = Instant::now();
    let end = args.duration.map(|d| start + Duration::from_secs_f64(d));
    let mut next_check = start;
    let mut set_stopped = false;
    while !shutdown::requested() && end.is_none_or(|e| Instant::now() < e) {
        // A set that stops publishes nothing more: leave at once, so that
        // this node does not outlive it (`horizon run` checks that nothing
        // of its set is left, and waits for a recorder as for `horizon goal`).
        if Instant::now() >= next_check {
            next_check = Instant::now() + Duration::from_millis(100);
            if !set_alive(&names) {
                set_stopped = true;
                break;
            }
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    if set_stopped {
        eprintln!("horizon record: set {} stopped", args.set);
    }
    let counts = rec.stop_receiving();
    let summary = match rec.finish(vec![counts_metadata(&counts)]) {
        Ok(s) => s,
        Err(e) => return fail(exit::FAILED, e),
    };
    if args.json {
        println!("{}", summary.to_json());
    } else {
        summary.print();
    }
    if summary.dropped() > 0 {
        eprintln!("horizon record: {} samples dropped (the write queue was full)", summary.dropped());
    }
    exit::OK
}
