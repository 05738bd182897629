//! The random suite's seeds cover the designs evenly only if
//! `horizon_sim::random::design` cycles through every combination of links
//! (2–6), gravity and obstacle kind once per `DESIGN_CYCLE` seeds.

use std::collections::HashSet;

use horizon_sim::random::{design, ObstacleKind, DESIGN_CYCLE};

#[test]
fn one_design_cycle_holds_every_combination_once_and_then_repeats() {
    let cycle: Vec<_> = (0..DESIGN_CYCLE).map(design).collect();
    let distinct: HashSet<_> = cycle.iter().map(|d| (d.links, d.gravity, d.obstacle)).collect();
    assert_eq!(distinct.len() as u64, DESIGN_CYCLE, "a design repeats within one cycle");
    for links in 2..=6 {
        for gravity in [false, true] {
            for obstacle in [ObstacleKind::Static, ObstacleKind::Crossing] {
                assert!(
                    distinct.contains(&(links, gravity, obstacle)),
                    "{links} links, {gravity}, {obstacle:?} missing"
                );
            }
        }
    }
    for seed in 0..5 * DESIGN_CYCLE {
        assert_eq!(design(seed), design(seed + DESIGN_CYCLE), "seed {seed}");
    }
}
