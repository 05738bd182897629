//! One run of solve_scenario per scenario x method with timing (not a benchmark).
//! Run: cargo run --release -p horizon-bench --example oneshot_profile [s1 s4 ...]
use horizon_bench::scenario;
use horizon_ocp::{solve_scenario, Method, SolveOptions};
use std::time::Instant;

fn main() {
    let mut names: Vec<String> = std::env::args().skip(1).collect();
    if names.is_empty() {
        names = ["s1", "s2", "s3", "s4", "s5", "s6"].iter().map(|s| s.to_string()).collect();
    }
    let methods: Vec<Method> = match std::env::var("METHOD") {
        Ok(m) => vec![Method::from_name(&m).expect("method")],
        Err(_) => Method::ALL.to_vec(),
    };
    for name in &names {
        let s = scenario(name);
        for &method in &methods {
            let mut opts = SolveOptions::from_section(&s.solver);
            opts.method = method;
            let t = Instant::now();
            let r = solve_scenario(&s, &opts).expect("solve");
            let wall = t.elapsed();
            println!(
                "{name} {:<15} N={:>2} {:?} iters={:>3} rounds={} checks={} vars={} cons={} J={:.5} wall={:>9.2?} solver={:>9.2?} per-round={:>9.2?}",
                method.name(), r.nodes, r.status, r.iterations, r.rounds, r.check_points, r.num_vars, r.num_cons, r.objective,
                wall, r.solve_time, r.solve_time / r.rounds as u32
            );
        }
    }
}
