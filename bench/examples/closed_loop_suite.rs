//! The random closed-loop suite of `horizon-sim` (the test
//! `crates/sim/tests/random_suite.rs`) as a report, for bench/RESULTS.md:
//! per-case lines and the summary table, or one JSON object.
//! Run: cargo run --release -p horizon-bench --example closed_loop_suite --
//!      [--from SEED] [--count N] [--threads T] [--json]
//! Defaults: the test's seeds (0..SUITE_CASES) on 2 threads. Deterministic:
//! simulated time, an unreachable solve budget and a fixed plan delay, so
//! the figures do not depend on the machine (only the wall time does).
use horizon_sim::{run_suite, summary, SUITE_CASES};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let value = |name: &str, default: u64| -> u64 {
        match args.iter().position(|a| a == name) {
            None => default,
            Some(i) => match args.get(i + 1).and_then(|v| v.parse().ok()) {
                Some(v) => v,
                None => {
                    eprintln!("closed_loop_suite: {name}: expected a non-negative integer");
                    std::process::exit(2);
                }
            },
        }
    };
    let from = value("--from", 0);
    let count = value("--count", SUITE_CASES);
    let threads = value("--threads", 2) as usize;
    let json = args.iter().any(|a| a == "--json");
    let seeds: Vec<u64> = (from..from + count).collect();
    let started = std::time::Instant::now();
    let cases = run_suite(&seeds, threads);
    let wall = started.elapsed().as_secs_f64();
    let sum = summary(&cases);
    if json {
        let report = serde_json::json!({
            "from": from, "count": count, "threads": threads, "wall_s": wall,
            "summary": sum.to_json(),
            "cases": cases.iter().map(|c| c.to_json()).collect::<Vec<_>>(),
        });
        println!("{report}");
    } else {
        for c in &cases {
            println!("{c}");
        }
        println!("\n{sum}");
        println!("seeds {from}..{}, {threads} threads, {wall:.1} s wall time", from + count);
    }
}
