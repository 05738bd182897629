//! The soak's seeded world: obstacle specs drawn from the seed (one roam,
//! one crossing; `horizon_world`'s `roam:` and `cross:` kinds, without end
//! and in constant memory), given alike to the obstacle source and to the
//! plant (which computes the true clearance from the same script), and the
//! script itself for the goal driver's "clear at the time sent".
//!
//! Avoidable by construction: both stay in the outer ring of the
//! workspace, beyond 0.8 of the arm's reach (where only the outer link
//! can meet them, and it can fold away: near the base the arm could not
//! get out of the way), and move slowly (a few cm/s).

use horizon_arm::Arm;
use horizon_world::ObstacleScript;
use rand::{Rng, SeedableRng};

/// The obstacle specs of seed `seed` for `arm`.
pub fn specs(seed: u64, arm: &Arm) -> Vec<String> {
    let mut rng = rand::rngs::SmallRng::seed_from_u64(seed ^ 0x5EED_0B57);
    let reach = arm.reach();
    let r = 0.03 * reach / 0.53;
    // A roam: a disk of 0.1 reach around a point at 0.95 reach.
    let a = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
    let (cx, cy) = (0.95 * reach * a.cos(), 0.95 * reach * a.sin());
    let roam = format!("roam:{},{cx:.4},{cy:.4},{:.4},{:.2},{r:.4}", rng.random_range(0..1u64 << 32), 0.1 * reach, 4.0);
    // A crossing: a chord at 0.9 reach from the base on the other side,
    // 0.9 reach long, one round trip in 30-50 s.
    let b = a + std::f64::consts::PI + rng.random_range(-0.6..0.6);
    let (nx, ny) = (b.cos(), b.sin());
    let (mx, my) = (0.9 * reach * nx, 0.9 * reach * ny);
    let half = 0.45 * reach;
    let (ax, ay, bx, by) = (mx - ny * half, my + nx * half, mx + ny * half, my - nx * half);
    let cross = format!(
        "cross:{ax:.4},{ay:.4},{bx:.4},{by:.4},{:.1},{r:.4},{:.3}",
        rng.random_range(30.0..50.0),
        rng.random_range(0.0..1.0)
    );
    vec![roam, cross]
}

/// The experiment's obstacles and `specs`, as the services evaluate them.
pub fn script(scenario: &horizon_scenario::Scenario, specs: &[String]) -> Result<ObstacleScript, String> {
    let mut s = ObstacleScript::from_scenario(scenario);
    for spec in specs {
        s.add_spec(spec).map_err(|e| e.to_string())?;
    }
    Ok(s)
}
