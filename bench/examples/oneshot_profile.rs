//! Runs of solve_scenario per scenario x method with timing (not a benchmark).
//! Run: cargo run --release -p horizon-bench --example oneshot_profile [s1 s4 ...]
//!
//! Environment: METHOD=<name> (one method only); BASELINE=1 (the CasADi +
//! IPOPT baseline's constraint set: 3 fixed checks per interval, no
//! refinement, one solve); NODES=<N> (override
//! the file's N); REPEAT=<k> (k timed runs, the median wall, pipeline
//! (`Report::pipeline_time`: the whole call minus the report's analysis) and
//! CPU times are printed; default 1); MARGIN=<m> (the adaptive check rows'
//! lower bound, `ClearanceOptions::check_margin`, default 1e-5; 0 gives the
//! pre-margin pipeline); VERBOSE=1 (solver iterations on stderr);
//! HORIZON_DEBUG_ROUNDS=1 (one line per refinement round on stderr);
//! FIXED=<k> (k fixed check points per interval, refinement rounds kept).
//! NODES_ONLY=1 (clearance at the nodes only, one solve: the bench group
//! `nodes_only`, the same NLP as `casadi_ocp.py --checks 0`);
//! NODES_FIRST=0 (adaptive mode without the nodes-only first stage:
//! `ClearanceOptions::nodes_first = false`); HOMOTOPY_PAUSE=0 (the
//! nodes-only stage runs to its optimum); CARRY_ORDERING=0 (AMD orders every
//! round's KKT matrix: `SolveOptions::carry_ordering = false`).
use horizon_bench::scenario;
use horizon_ocp::{solve_scenario, ClearanceMode, Method, SolveOptions};
use std::time::{Duration, Instant};

#[repr(C)]
struct Timespec {
    sec: i64,
    nsec: i64,
}
extern "C" {
    fn clock_gettime(clock: i32, ts: *mut Timespec) -> i32;
}

/// CPU time of this process (Linux CLOCK_PROCESS_CPUTIME_ID), comparable to
/// the baseline's `solve_cpu_ms` when the machine is loaded.
fn cpu_time() -> Duration {
    let mut ts = Timespec { sec: 0, nsec: 0 };
    // SAFETY: clock_gettime writes one timespec into the pointed-to struct.
    unsafe { clock_gettime(2, &mut ts) };
    Duration::new(ts.sec as u64, ts.nsec as u32)
}

fn main() {
    let mut names: Vec<String> = std::env::args().skip(1).collect();
    if names.is_empty() {
        names = ["s1", "s2", "s3", "s4", "s5", "s6"].iter().map(|s| s.to_string()).collect();
    }
    let methods: Vec<Method> = match std::env::var("METHOD") {
        Ok(m) => vec![Method::from_name(&m).expect("method")],
        Err(_) => Method::ALL.to_vec(),
    };
    let baseline = std::env::var_os("BASELINE").is_some();
    let repeat: usize = std::env::var("REPEAT").ok().and_then(|v| v.parse().ok()).unwrap_or(1).max(1);
    for name in &names {
        let s = scenario(name);
        for &method in &methods {
            let mut opts = SolveOptions::from_section(&s.solver);
            opts.method = method;
            opts.verbose = std::env::var_os("VERBOSE").is_some();
            if let Some(n) = std::env::var("NODES").ok().and_then(|v| v.parse().ok()) {
                opts.nodes = n;
            }
            if let Some(m) = std::env::var("MARGIN").ok().and_then(|v| v.parse().ok()) {
                opts.clearance.check_margin = m;
            }
            // FIXED=<k>: k fixed checks per interval, refinement rounds kept.
            if let Some(k) = std::env::var("FIXED").ok().and_then(|v| v.parse().ok()) {
                opts.clearance.mode = ClearanceMode::Fixed(k);
            }
            // NODES_ONLY=1: clearance at the nodes only (bench group `nodes_only`).
            if std::env::var("NODES_FIRST").is_ok_and(|v| v == "0") {
                opts.clearance.nodes_first = false;
            }
            // HOMOTOPY_PAUSE=0: the nodes-only stage runs to its optimum.
            if std::env::var("HOMOTOPY_PAUSE").is_ok_and(|v| v == "0") {
                opts.clearance.homotopy_pause = false;
            }
            if std::env::var("CARRY_ORDERING").is_ok_and(|v| v == "0") {
                opts.carry_ordering = false;
            }
            if std::env::var_os("NODES_ONLY").is_some() {
                opts.clearance.mode = ClearanceMode::NodesOnly;
            }
            if baseline {
                opts.clearance.mode = ClearanceMode::Fixed(3);
                opts.clearance.refine_rounds = 0;
            }
            let mut pipes: Vec<Duration> = Vec::with_capacity(repeat);
            let mut walls: Vec<Duration> = Vec::with_capacity(repeat);
            let mut cpus: Vec<Duration> = Vec::with_capacity(repeat);
            let mut r = None;
            for _ in 0..repeat {
                let (t, c) = (Instant::now(), cpu_time());
                let rep = solve_scenario(&s, &opts).expect("solve");
                walls.push(t.elapsed());
                pipes.push(rep.pipeline_time);
                r = Some(rep);
                cpus.push(cpu_time() - c);
            }
            walls.sort();
            pipes.sort();
            let pipe = pipes[pipes.len() / 2];
            cpus.sort();
            let (wall, cpu) = (walls[walls.len() / 2], cpus[cpus.len() / 2]);
            let r = r.unwrap();
            println!(
                "{name} {:<15} N={:>2} {:?} iters={:>3} rounds={} checks={} vars={} cons={} J={:.5} cont_h={:.2e} replay_dq={:.3e} replay_h={:.4e} wall={:>9.2?} pipeline={:>9.2?} cpu={:>9.2?} solver={:>9.2?} per-round={:>9.2?}",
                method.name(), r.nodes, r.status, r.iterations, r.rounds, r.check_points, r.num_vars, r.num_cons, r.objective,
                r.continuous_clearance, r.replay.q_error, r.replay.clearance,
                wall, pipe, cpu, r.solve_time, r.solve_time / r.rounds as u32
            );
        }
    }
}
