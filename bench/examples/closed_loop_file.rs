//! One experiment file in closed loop on simulated time (`horizon_sim`):
//! outcome, planner and controller counters, and with `--trace` the
//! executed q every 0.1 s. For looking into one case without processes.
//! Run: cargo run --release -p horizon-bench --example closed_loop_file -- data/experiments/vertical.toml [--trace]

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(file) = args.iter().find(|a| !a.starts_with("--")) else {
        eprintln!("usage: closed_loop_file EXPERIMENT.toml [--trace]");
        std::process::exit(2);
    };
    let s = match horizon_scenario::load(file) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let o = match horizon_sim::closed_loop(&s, &horizon_sim::SimOptions { record: true, ..Default::default() }) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("{file}: {e}");
            std::process::exit(2);
        }
    };
    let one = horizon_sim::oneshot(&s);
    println!(
        "{file}: goal at {:?} (due {}), held {}, final error {:.4} rad",
        o.time_to_goal, s.task.duration, o.held, o.final_error
    );
    println!(
        "collision steps {}, min clearance {:.4}, effort {:.3} (one-shot {:?})",
        o.collisions,
        o.min_clearance,
        o.effort,
        one.map(|x| x.effort)
    );
    println!("planner {:?}", o.planner);
    println!("controller {:?}", o.controller);
    if args.iter().any(|a| a == "--trace") {
        let n = s.arm.n();
        for st in o.trajectory.iter().step_by(100) {
            println!(
                "t={:.2} q={:.3?} qd={:.2?} tau={:.2?}",
                st.t,
                &st.q.as_slice()[..n],
                &st.qd.as_slice()[..n],
                &st.tau.as_slice()[..n]
            );
        }
    }
}
