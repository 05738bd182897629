//! Seeded random experiments in closed loop on simulated time: 2–6 links,
//! horizontal and vertical arms, static and crossing obstacles
//! (`horizon_sim::random`). A case is kept when its one-shot solve is solved
//! and clear between nodes (otherwise the task may be impossible as
//! generated; skipped cases are counted and printed). Every kept case must
//! reach and hold the goal and never collide. Deterministic: simulated time,
//! a solve budget no solve reaches and a fixed plan delay, so a failing seed
//! reproduces (`cargo run -p horizon-bench --example closed_loop_suite --
//! --from SEED --count 1`).

use horizon_sim::{run_suite, summary, SUITE_CASES as CASES, SUITE_MIN_KEPT as MIN_KEPT};

/// The suite's notes: kept cases that fail with the planner as it is, by
/// seed, with why. Each is reported and stays in the suite (the rate below
/// counts it); a failure not listed here fails the test.
const KNOWN_FAILURES: &[(u64, &str)] = &[(
    100,
    "2 links, horizontal, static obstacle across link 2's sweep: the arm must fold its elbow past the \
     obstacle's end (the guide does, q2 up to 1.6 rad), but the windows of the first 0.1 s, before the \
     guide arrives, start it the other way; it leaves the guide, stalls on the wrong side, and of the \
     two re-guides from there one is infeasible in its 0.9 s",
)];

/// Share of kept cases that must reach and hold the goal (issue #12).
const MIN_RATE: f64 = 0.98;

#[test]
fn random_experiments_reach_and_hold_the_goal_without_collision() {
    let seeds: Vec<u64> = (0..CASES).collect();
    let started = std::time::Instant::now();
    let cases = run_suite(&seeds, 2);
    for c in &cases {
        eprintln!("{c}");
    }
    let sum = summary(&cases);
    eprintln!("\n{sum}");
    eprintln!("({} cases in {:.1} s wall time, 2 threads)", cases.len(), started.elapsed().as_secs_f64());

    let kept = cases.iter().filter(|c| c.kept()).count();
    let mut failing = Vec::new();
    for c in &cases {
        let why = c.failures();
        if why.is_empty() {
            continue;
        }
        match KNOWN_FAILURES.iter().find(|(s, _)| *s == c.seed) {
            Some((_, note)) => eprintln!("known failure, seed {}: {} ({note})", c.seed, why.join("; ")),
            None => failing.push(format!("seed {}: {}", c.seed, why.join("; "))),
        }
    }
    assert!(kept >= MIN_KEPT, "only {kept} of {CASES} cases kept (one-shot solved and clear); need {MIN_KEPT}");
    assert_eq!(sum.collision_steps, 0, "collisions in kept cases");
    let held = sum.rows[0].held;
    assert!(
        held as f64 >= MIN_RATE * kept as f64,
        "{held} of {kept} kept cases reached and held the goal; need {:.0} %",
        MIN_RATE * 100.0
    );
    for (seed, note) in KNOWN_FAILURES {
        if cases.iter().any(|c| c.seed == *seed && c.kept() && c.failures().is_empty()) {
            eprintln!("seed {seed} is listed as a known failure ({note}) but passes now: take it off the list");
        }
    }
    assert!(failing.is_empty(), "{} of {kept} kept cases failed:\n{}", failing.len(), failing.join("\n"));
}
