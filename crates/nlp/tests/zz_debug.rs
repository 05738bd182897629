mod common;
use std::sync::atomic::AtomicBool;
use common::*;
use horizon_nlp::{Settings, Solver, Start};
#[test]
fn dbg_chain() {
    let n: usize = std::env::var("LINKS").ok().and_then(|s| s.parse().ok()).unwrap_or(20);
    let amp: f64 = std::env::var("AMP").ok().and_then(|s| s.parse().ok()).unwrap_or(0.0);
    let mut p = Chain { links: n, length: 2.0 };
    let mut x0 = p.straight_line();
    for k in 0..=n { x0[2*k+1] = -amp * (std::f64::consts::PI * k as f64 / n as f64).sin(); }
    let st: f64 = std::env::var("ST").ok().and_then(|s| s.parse().ok()).unwrap_or(1e-9);
    let mut s = Solver::new(&p, Settings { verbose: std::env::var("V").is_ok(), max_iter: 200, static_regularization: st, ..Default::default() }).unwrap();
    let info = s.solve(&mut p, &Start::Cold(&x0), &AtomicBool::new(false));
    eprintln!("{info:?}");
}
#[test]
fn dbg_hs071() {
    let mut p = Hs071;
    let mut s = Solver::new(&p, Settings { verbose: true, ..Default::default() }).unwrap();
    let info = s.solve(&mut p, &Start::Cold(&[1.0, 5.0, 5.0, 1.0]), &AtomicBool::new(false));
    eprintln!("{info:?}\n{:?}", s.solution());
}
#[test]
fn dbg_perf() {
    let mut p = PointMass { nodes: 16, h: 0.1, start: [0.0; 4], goal: [1.0, 0.0, 0.0, 0.0], amax: 20.0, drag: 0.2,
        obstacles: vec![([0.5, 0.05], 0.15), ([0.8, -0.2], 0.1)] };
    let no = AtomicBool::new(false);
    let mut s = Solver::new(&p, Settings::default()).unwrap();
    eprintln!("kkt nnz {:?}", s.kkt_nonzeros());
    let x0 = p.straight_line();
    let t = std::time::Instant::now();
    let cold = s.solve(&mut p, &Start::Cold(&x0), &no);
    eprintln!("cold {:?} {} it {:?}", cold.status, cold.iterations, t.elapsed());
    let mut prev = s.solution().clone();
    let mut times = vec![]; let mut its = vec![];
    for step in 0..200 {
        let t = (step % 20) as f64 * 0.005;
        p.start = [t, 0.0, 0.05, 0.0];
        let info = s.solve(&mut p, &Start::Warm(&prev), &no);
        times.push(info.timings.total.as_secs_f64() * 1e6); its.push(info.iterations);
        if !info.status.is_success() { eprintln!("step {step}: {:?}", info.status); }
        prev = s.solution().clone();
    }
    times.sort_by(|a, b| a.partial_cmp(b).unwrap());
    its.sort();
    eprintln!("warm median {:.1}us p90 {:.1}us max {:.1}us; iters median {} max {}", times[100], times[180], times[199], its[100], its[199]);
    for n in [100usize, 500] {
        let mut p = PointMass { nodes: n, h: 2.0 / (n - 1) as f64, start: [0.0; 4], goal: [1.0, 0.0, 0.0, 0.0], amax: 10.0, drag: 0.2,
            obstacles: vec![([0.5, 0.03], 0.2), ([0.8, -0.2], 0.1)] };
        let mut s = Solver::new(&p, Settings::default()).unwrap();
        let x0 = p.straight_line();
        let info = s.solve(&mut p, &Start::Cold(&x0), &no);
        eprintln!("solves {} facts {}", info.kkt_solves, info.factorizations); eprintln!("n={} vars: {:?} {} it, resto {}, {:?} (fact {:?} solve {:?} eval {:?}) kkt {:?}", 6*n, info.status, info.iterations, info.restoration_iterations, info.timings.total, info.timings.factorization, info.timings.kkt_solve, info.timings.evaluation, s.kkt_nonzeros());
    }
}
