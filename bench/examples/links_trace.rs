//! The n-link problem of `benches/scaling.rs` (b) — uniform arm, gravity
//! 9.81, N = 16 trapezoidal, rest-to-rest, no obstacle, one cold solve from
//! the straight line, tolerance 1e-6 — solved for n = 2..8 under settings
//! variants, one summary line per (variant, n). Not a benchmark: iteration
//! counts and solver counters only (deterministic).
//!
//! Run: cargo run --release -p horizon-bench --example links_trace -- [VARIANT ...]
//!
//! A VARIANT is `default` or a comma-separated list of `key=value` settings
//! overrides applied on top of the bench's settings (tolerance 1e-6), e.g.
//! `barrier=adaptive`, `mu_init=1`, `scaling=false`,
//! `acceptable_tolerance=1e-4,acceptable_iter=5`. Keys: see `apply` below.
//!
//! Environment:
//! * `LINKS=2,3,8` — the arms to solve (default 2..=8);
//! * `TRACE=1` — the solver's per-iteration log (`Settings::verbose`) on stderr,
//!   preceded by a `# n=<n> <variant>` line (parse it with `links_trace.awk`);
//! * `TAU_MAX=<Nm>` — torque limit of every joint (default 50, as
//!   `horizon_bench::uniform_arm`) and `GRAVITY=<m/s²>` (default 9.81):
//!   *problem* changes, for the diagnosis only; `GOAL_SCALE=<s>` (default
//!   0.5: goal q_i = s/n·(i+1), the bench's task) for robustness checks;
//!   `Q_MAX`, `QD_MAX` (joint and joint-rate limits, default 3.1416 and 10);
//! * `ARM=split` — `horizon_bench::split_arm(n)` (one 4.12 kg arm cut into n
//!   links, its base gravity torque inside the limit for every n) instead of
//!   the 2.06 kg-per-link `uniform_arm` of the scaling bench's (b) task;
//! * `BLOCKING=1` — for every iteration k, solves again with `max_iter = k`
//!   and `k + 1` (deterministic replays; the returned point is the current
//!   iterate) and counts, per block (q, q̇, q̈, τ), the variables whose
//!   distance to a bound shrank by more than 50× in iteration k+1 — with
//!   τ = 0.99 the fraction-to-the-boundary rule leaves 1 % of the distance
//!   to the blocking bound — and prints one line per iteration with α < 0.99.
//!
//! Columns: status; iterations (`Info::iterations`, restoration included);
//! `resto` (`Info::restoration_iterations`); `xfact` = factorisations −
//! iterations (the extra factorisations of the inertia correction);
//! `rej` = constraint evaluations − Jacobian evaluations (trial points,
//! second-order-correction trials included, that the line search rejected);
//! `mu` (`Info::mu`, final barrier parameter); objective; `act` = torque
//! variables within 1e-3 of their bound at the solution (of 16 n);
//! `clamp0` = torque variables the straight-line guess (gravity torque,
//! clamped to the bounds) had to clamp; `|g|0` = ‖∇f(x0)‖∞ (the objective
//! is scaled by min(1, 100/‖∇f‖∞)); `rows>100` = constraint rows whose
//! Jacobian max-norm at x0 exceeds 100 (those get scaled down), and the
//! smallest row scale min(1, 100/‖∇g_i‖∞).

use horizon_arm::ArmState;
use horizon_bench::joints;
use horizon_nlp::{Barrier, NlpProblem, Settings, Solver, Start};
use horizon_ocp::{guess, transcribe, CheckPlan, Method, Ocp};
use horizon_scenario::Goal;
use std::sync::atomic::AtomicBool;

fn apply(s: &mut Settings, spec: &str) {
    if spec == "default" {
        return;
    }
    for kv in spec.split(',') {
        let (k, v) = kv.split_once('=').unwrap_or_else(|| panic!("bad override {kv:?}"));
        let f = || v.parse::<f64>().unwrap_or_else(|_| panic!("{k}: bad number {v:?}"));
        let u = || v.parse::<usize>().unwrap_or_else(|_| panic!("{k}: bad integer {v:?}"));
        let b = || v.parse::<bool>().unwrap_or_else(|_| panic!("{k}: bad bool {v:?}"));
        match k {
            "tolerance" => s.tolerance = f(),
            "mu_init" => s.mu_init = f(),
            "barrier" => {
                s.barrier = match v {
                    "monotone" => Barrier::Monotone,
                    "adaptive" => Barrier::Adaptive,
                    "adaptive_warm" => Barrier::AdaptiveWarm,
                    _ => panic!("barrier: monotone | adaptive | adaptive_warm"),
                }
            }
            "scaling" => s.scaling = b(),
            "acceptable_tolerance" => s.acceptable_tolerance = f(),
            "acceptable_constr_viol_tol" => s.acceptable_constr_viol_tol = f(),
            "acceptable_iter" => s.acceptable_iter = u(),
            "refinement_steps" => s.refinement_steps = u(),
            "least_squares_init" => s.least_squares_init = b(),
            "bound_push" => s.bound_push = f(),
            "bound_frac" => s.bound_frac = f(),
            "bound_relax_factor" => s.bound_relax_factor = f(),
            "mu_linear_decrease" => s.mu_linear_decrease = f(),
            "mu_superlinear_decrease" => s.mu_superlinear_decrease = f(),
            "barrier_tol_factor" => s.barrier_tol_factor = f(),
            "tau_min" => s.tau_min = f(),
            "second_order_correction" => s.second_order_correction = b(),
            "max_soc" => s.max_soc = u(),
            "static_regularization" => s.static_regularization = f(),
            "restoration_penalty" => s.restoration_penalty = f(),
            "max_iter" => s.max_iter = u(),
            _ => panic!("unknown setting {k}"),
        }
    }
}

/// See `BLOCKING` in the module documentation.
fn blocking(
    solver: &mut Solver,
    tr: &mut horizon_ocp::Transcription,
    x0: &[f64],
    n: usize,
    iters: usize,
    cancel: &AtomicBool,
) {
    let verbose = solver.settings().verbose;
    solver.settings_mut().verbose = false;
    let max_iter = solver.settings().max_iter;
    let (lo, hi) = {
        let (l, h) = tr.variable_bounds();
        (l.to_vec(), h.to_vec())
    };
    // Block of each variable: 0 q, 1 q̇, 2 q̈, 3 τ; node index.
    let mut block = vec![(9usize, 0usize); x0.len()];
    for (k, p) in tr.layout.points.iter().enumerate() {
        for (b, o) in [(0, Some(p.q)), (1, p.qd), (2, p.a), (3, p.tau)] {
            if let Some(o) = o {
                for i in 0..n {
                    block[o + i] = (b, k);
                }
            }
        }
    }
    let dist = |x: &[f64], j: usize| -> f64 {
        if lo[j] == hi[j] {
            return f64::INFINITY;
        }
        (x[j] - lo[j]).min(hi[j] - x[j])
    };
    let at = |solver: &mut Solver, tr: &mut horizon_ocp::Transcription, k: usize| -> Vec<f64> {
        solver.settings_mut().max_iter = k;
        solver.solve(tr, &Start::Cold(x0), cancel);
        solver.solution().x.clone()
    };
    let mut prev = at(solver, tr, 0);
    let names = ["q", "qd", "qdd", "tau"];
    let mut totals = [0usize; 4];
    let mut blocked_iters = 0usize;
    for k in 0..iters {
        let next = at(solver, tr, k + 1);
        let mut count = [0usize; 4];
        let mut nodes = Vec::new();
        for j in 0..x0.len() {
            let (d0, d1) = (dist(&prev, j), dist(&next, j));
            if d0.is_finite() && d1 < d0 / 50.0 {
                count[block[j].0] += 1;
                nodes.push(format!("{}[{}]", names[block[j].0], block[j].1));
            }
        }
        if count.iter().sum::<usize>() > 0 {
            blocked_iters += 1;
            for b in 0..4 {
                totals[b] += count[b];
            }
            nodes.truncate(6);
            eprintln!(
                "#blk n={n} iter {:>4}: q {} qd {} qdd {} tau {}  e.g. {}",
                k + 1,
                count[0],
                count[1],
                count[2],
                count[3],
                nodes.join(" ")
            );
        }
        prev = next;
    }
    println!(
        "#blocking n={n}: {blocked_iters} of {iters} iterations end within 1/50 of their previous distance to a bound; variables by block: q {} qd {} qdd {} tau {}",
        totals[0], totals[1], totals[2], totals[3]
    );
    solver.settings_mut().max_iter = max_iter;
    solver.settings_mut().verbose = verbose;
    solver.solve(tr, &Start::Cold(x0), cancel);
}

fn env_f(name: &str, default: f64) -> f64 {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

fn main() {
    let mut variants: Vec<String> = std::env::args().skip(1).collect();
    if variants.is_empty() {
        variants.push("default".into());
    }
    let links: Vec<usize> = match std::env::var("LINKS") {
        Ok(v) => v.split(',').map(|x| x.trim().parse().expect("LINKS")).collect(),
        Err(_) => (2..=8).collect(),
    };
    let trace = std::env::var("TRACE").is_ok_and(|v| v == "1");
    let (tau_max, gravity) = (env_f("TAU_MAX", 50.0), env_f("GRAVITY", 9.81));
    let goal_scale = env_f("GOAL_SCALE", 0.5);
    // ARM=split: horizon_bench::split_arm (one arm cut into n links; TAU_MAX,
    // GRAVITY, Q_MAX, QD_MAX are then ignored).
    let split = std::env::var("ARM").is_ok_and(|v| v == "split");
    // BASE0=<rad>: start (and goal) base angle offset, e.g. -1.5708 to start hanging.
    let base0 = env_f("BASE0", 0.0);
    let (q_max, qd_max) = (env_f("Q_MAX", 3.1416), env_f("QD_MAX", 10.0));
    let cancel = AtomicBool::new(false);
    println!("# tau_max {tau_max} gravity {gravity} goal_scale {goal_scale} q_max {q_max} qd_max {qd_max}");
    println!(
        "{:<44} {:>2} {:<13} {:>5} {:>5} {:>5} {:>5} {:>8} {:>11} {:>4} {:>6} {:>8} {:>8} {:>9}",
        "variant",
        "n",
        "status",
        "iters",
        "resto",
        "xfact",
        "rej",
        "mu",
        "objective",
        "act",
        "clamp0",
        "|g|0",
        "rows>100",
        "min_rowsc"
    );
    for spec in &variants {
        for &n in &links {
            let mut settings = Settings { tolerance: 1e-6, ..Default::default() };
            apply(&mut settings, spec);
            settings.verbose = trace;
            // The problem of benches/scaling.rs (b).
            let arm = if split {
                horizon_bench::split_arm(n)
            } else {
                horizon_bench::uniform_arm_with(n, tau_max, gravity, q_max, qd_max)
            };
            let mut q0 = joints(n, 0.0);
            q0[0] = base0;
            let start = ArmState::new(q0, joints(n, 0.0));
            let mut goal_q = joints(n, 0.0);
            for i in 0..n {
                goal_q[i] = goal_scale / n as f64 * (i as f64 + 1.0);
            }
            goal_q[0] += base0;
            let goal = Goal { q: Some(goal_q), qd: Some(joints(n, 0.0)) };
            let ocp = Ocp::from_parts(arm.clone(), start, goal, None, 1.0, 0.0, None, Vec::new(), 0.0, 1.0);
            let nodes = 16;
            let mut tr = transcribe(&ocp, Method::Trapezoidal, nodes, &CheckPlan::nodes_only(nodes - 1), true).unwrap();
            let x0 = guess::straight_line(&tr, &ocp);

            // Scale diagnostics at x0 (what the gradient-based scaling sees).
            let mut grad = vec![0.0; tr.num_vars()];
            tr.gradient(&x0, &mut grad);
            let gmax = grad.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let js = tr.jacobian_structure();
            let mut jv = vec![0.0; js.len()];
            tr.jacobian_values(&x0, &mut jv);
            let mut rowmax = vec![0.0f64; tr.num_cons()];
            for (&(r, _), v) in js.iter().zip(&jv) {
                rowmax[r] = rowmax[r].max(v.abs());
            }
            let big_rows = rowmax.iter().filter(|&&v| v > 100.0).count();
            let min_scale = rowmax.iter().map(|&v| if v > 100.0 { 100.0 / v } else { 1.0 }).fold(1.0f64, f64::min);
            // Torque variables clamped in the guess (gravity torque beyond the limit).
            let tau_offsets: Vec<usize> = tr.layout.points.iter().map(|p| p.tau.unwrap()).collect();
            let tau_of = |x: &[f64]| -> Vec<f64> { tau_offsets.iter().flat_map(|&o| x[o..o + n].to_vec()).collect() };
            let clamp0 = tau_of(&x0).iter().filter(|t| t.abs() >= tau_max - 1e-12).count();

            if trace {
                eprintln!("# n={n} {spec}");
            }
            let mut solver = Solver::new(&tr, settings).unwrap();
            let info = solver.solve(&mut tr, &Start::Cold(&x0), &cancel);
            let x = solver.solution().x.clone();
            let act = tau_of(&x).iter().filter(|t| t.abs() >= tau_max - 1e-3).count();
            let blk_max = |off: fn(&horizon_ocp::PointVars) -> Option<usize>| -> f64 {
                tr.layout
                    .points
                    .iter()
                    .filter_map(off)
                    .flat_map(|o| x[o..o + n].to_vec())
                    .fold(0.0f64, |a, v| a.max(v.abs()))
            };
            let (qmax, qdmax, qddmax, taumax) =
                (blk_max(|p| Some(p.q)), blk_max(|p| p.qd), blk_max(|p| p.a), blk_max(|p| p.tau));
            let (lo, hi) = tr.variable_bounds();
            let near = |off: fn(&horizon_ocp::PointVars) -> Option<usize>| -> usize {
                tr.layout
                    .points
                    .iter()
                    .filter_map(off)
                    .flat_map(|o| o..o + n)
                    .filter(|&j| lo[j] < hi[j] && (x[j] - lo[j] < 1e-3 || hi[j] - x[j] < 1e-3))
                    .count()
            };
            let (qact, qdact) = (near(|p| Some(p.q)), near(|p| p.qd));
            if std::env::var("BLOCKING").is_ok_and(|v| v == "1") {
                blocking(&mut solver, &mut tr, &x0, n, info.iterations, &cancel);
            }
            let ev = info.evaluations;
            println!(
                "{:<44} {:>2} {:<13} {:>5} {:>5} {:>5} {:>5} {:>8.1e} {:>11.5e} {:>4} {:>6} {:>8.2} {:>8} {:>9.3}",
                spec,
                n,
                format!("{:?}", info.status),
                info.iterations,
                info.restoration_iterations,
                info.factorizations as i64 - info.iterations as i64,
                ev.constraints as i64 - ev.jacobian as i64,
                info.mu,
                info.objective,
                act,
                clamp0,
                gmax,
                big_rows,
                min_scale
            );
            if std::env::var("EXTENT").is_ok_and(|v| v == "1") {
                println!("#extent n={n} {spec}: max|q| {qmax:.3} max|qd| {qdmax:.3} max|qdd| {qddmax:.3} max|tau| {taumax:.3}  within 1e-3 of a bound: q {qact} qd {qdact} tau {act} (of {} each, less the fixed ones)", 16 * n);
            }
        }
    }
}
