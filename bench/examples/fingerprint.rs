//! Bitwise fingerprint of the solver's results: one line per one-shot solve
//! (every shipped scenario × method) and per closed-loop run on simulated
//! time (every shipped experiment), with the f64 bits of the objective and a
//! hash of the solution's bits. A refactor that claims "no change of
//! behaviour" diffs this output before and after: any change of an iterate
//! changes the final bits.
//! Run: cargo run --release -p horizon-bench --example fingerprint > fp.txt
use horizon_bench::data_dir;
use horizon_ocp::{solve_scenario, Method, SolveOptions};
use horizon_sim::{closed_loop, SimOptions};

/// FNV-1a over the bits of a slice of f64.
fn hash(values: impl IntoIterator<Item = f64>) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for v in values {
        for b in v.to_bits().to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}

fn main() {
    let dir = data_dir();
    for name in ["s1", "s2", "s3", "s4", "s5", "s6"] {
        let s = horizon_bench::scenario(name);
        for &method in Method::ALL.iter() {
            let mut opts = SolveOptions::from_section(&s.solver);
            opts.method = method;
            match solve_scenario(&s, &opts) {
                Ok(r) => println!(
                    "oneshot {name} {:?} status={:?} iters={} rounds={} J={:016x} x={:016x} traj={:016x}",
                    method,
                    r.status,
                    r.iterations,
                    r.rounds,
                    r.objective.to_bits(),
                    hash(r.x.iter().copied()),
                    hash(r.dense.iter().flat_map(|p| p.q.iter().chain(p.tau.iter()).copied().collect::<Vec<_>>()))
                ),
                Err(e) => println!("oneshot {name} {method:?} error {e}"),
            }
        }
    }
    let mut files: Vec<_> = std::fs::read_dir(dir.join("experiments")).unwrap().map(|e| e.unwrap().path()).collect();
    files.sort();
    for p in files {
        let s = horizon_scenario::load(&p).unwrap();
        let o = closed_loop(&s, &SimOptions::default()).unwrap();
        println!(
            "closed {} stats={:?} J={:016x} effort={:016x} clear={:016x} traj={:016x}",
            p.file_name().unwrap().to_string_lossy(),
            o.planner,
            o.mean_objective.to_bits(),
            o.effort.to_bits(),
            o.min_clearance.to_bits(),
            hash(o.trajectory.iter().flat_map(|st| st.q.iter().chain(st.tau.iter()).copied().collect::<Vec<_>>()))
        );
    }
}
