//! `horizon status`: the live counters and percentiles of a set started by
//! `horizon up`, read from its services' status topics
//! ([`horizon_service::telemetry::read`]) with each process's memory and
//! CPU time from /proc.

use std::time::Duration;

use horizon_messages::service_status::name_str;
use horizon_messages::{ServiceNames, StatusPercentiles};
use horizon_service::telemetry;
use serde_json::json;

use crate::exit;
use crate::graph::SERVICES;
use crate::instance;

/// `horizon status`'s command line.
#[derive(clap::Args, Debug)]
#[command(
    about = "Show the live counters and latency percentiles of a set started by `horizon up`",
    long_about = "Show the live status of a set started by `horizon up`: per service its pid, \
run time, counters (ticks, deadline misses, published, received, rejected, lost = gaps in the \
sequence numbers of the control path's inputs), and for each latency series (the loop's \
wake-up lateness, hops, the planner's solve time) the last window's and the whole run's \
count, p50, p99, p99.9 and max in µs; and from /proc its resident memory, high-water mark \
and CPU time.\n\n\
Each service publishes its status about once a second on `horizon/NAME/status/SERVICE`; a \
window is the time between two of them. Counters are totals since the process started (a \
restarted service starts again from 0 under a new pid).\n\n\
Examples:\n  \
horizon status\n  \
horizon status --set lab --json\n\n\
Exit status: 0 the set is up (a service that published nothing within 3 s is shown as `-`, \
null in JSON); 1 no set of that name is running; 2 a bad command line."
)]
pub struct Args {
    /// The set name (as given to `horizon up --set`).
    #[arg(long, value_name = "NAME", default_value = "default")]
    pub set: String,
    /// Print exactly one JSON object on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
}

fn us(p: &StatusPercentiles) -> String {
    if p.count == 0 {
        return format!("{:>8} {:>9} {:>9} {:>9} {:>9}", 0, "-", "-", "-", "-");
    }
    let f = |ns: u64| format!("{:.1}", ns as f64 / 1e3);
    format!("{:>8} {:>9} {:>9} {:>9} {:>9}", p.count, f(p.p50_ns), f(p.p99_ns), f(p.p999_ns), f(p.max_ns))
}

/// Runs the command; returns the exit status.
pub fn run(args: &Args) -> u8 {
    if let Err(e) = ServiceNames::new(&args.set) {
        eprintln!("horizon status: --set: {e}");
        return exit::BAD_INPUT;
    }
    let Some(up_pid) = instance::holder(&args.set) else {
        eprintln!(
            "horizon status: no set named {:?} is running (no `horizon up --set {}` holds {})",
            args.set,
            args.set,
            instance::lock_path(&args.set).display()
        );
        return exit::FAILED;
    };
    horizon_messages::iceoryx2::prelude::set_log_level_from_env_or(
        horizon_messages::iceoryx2::prelude::LogLevel::Error,
    );
    let status = match telemetry::read(&args.set, &SERVICES, Duration::from_secs(3)) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("horizon status: {e}");
            return exit::FAILED;
        }
    };
    if args.json {
        let mut v = status.to_json();
        v["up_pid"] = json!(up_pid);
        println!("{v}");
        return exit::OK;
    }
    println!("set {} (horizon up pid {up_pid})", args.set);
    for e in &status.services {
        let Some(s) = &e.status else {
            println!("{:<11} - (no status within 3 s)", e.service);
            continue;
        };
        let c = &s.counters;
        let secs = |a: u64, b: u64| a.saturating_sub(b) as f64 * 1e-9;
        let proc = e
            .process
            .map(|p| format!("rss {} KiB (peak {} KiB), cpu {:.1} s", p.rss_kib, p.hwm_kib, p.cpu_s))
            .unwrap_or_else(|| "process gone".into());
        println!(
            "{:<11} pid {} (start {}), up {:.1} s; {proc}",
            e.service,
            s.pid,
            s.incarnation,
            secs(s.window_end_ns, s.start_ns)
        );
        println!(
            "{:<11} ticks {}  deadline misses {}  published {}  received {}  rejected {}  lost {}",
            "", c.ticks, c.deadline_misses, c.published, c.received, c.rejected, c.lost
        );
        if !s.series().is_empty() {
            println!(
                "{:<11} {:<16} {:>8} {:>9} {:>9} {:>9} {:>9}   (µs; window {:.1} s | whole run)",
                "",
                "series",
                "count",
                "p50",
                "p99",
                "p99.9",
                "max",
                secs(s.window_end_ns, s.window_start_ns)
            );
        }
        for x in s.series() {
            println!("{:<11} {:<16} {} | {}", "", name_str(&x.name), us(&x.window), us(&x.run));
        }
    }
    exit::OK
}
