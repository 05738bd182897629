//! Scripted obstacle motions that are not waypoints: a circle and a seeded
//! random walk, both turned into piecewise-linear paths at load time (the
//! one motion type every consumer already understands).

use horizon_arm::Point;

/// Segments per revolution of a circle: chord error orbit·(1 − cos(π/64))
/// ≈ 1.2e-3·orbit, below a millimetre for any orbit under 0.8 m.
pub const CIRCLE_SEGMENTS: usize = 64;

/// Uniform motion on a circle of radius `orbit` about `center`, one turn per
/// `period` s, counter-clockwise, at angle `phase` (rad) at t = 0; sampled
/// until `until` s and held there. Returns (position at t = 0, path).
pub fn circle(center: Point, orbit: f64, period: f64, phase: f64, until: f64) -> (Point, Vec<(f64, Point)>) {
    let at_angle = |t: f64| {
        let a = phase + std::f64::consts::TAU * t / period;
        center + Point::new(a.cos(), a.sin()) * orbit
    };
    let dt = period / CIRCLE_SEGMENTS as f64;
    let steps = (until / dt).ceil() as usize;
    let path = (1..=steps).map(|k| (k as f64 * dt, at_angle(k as f64 * dt))).collect();
    (at_angle(0.0), path)
}

/// A random walk from `at`: a knot every `every` s, each displaced from the
/// previous by independent uniform steps in [−step, step] along x and y,
/// linear between knots, held after `until`. The generator is SplitMix64
/// written out here, so a seed gives the same walk on every machine and
/// every version of horizon (a dependency's RNG may change its stream).
pub fn walk(seed: u64, at: Point, step: f64, every: f64, until: f64) -> Vec<(f64, Point)> {
    let mut state = seed;
    let mut uniform = move || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        // 53 random bits → [0, 1) → [−1, 1).
        ((z >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    let knots = (until / every).ceil() as usize;
    let mut p = at;
    (1..=knots)
        .map(|k| {
            p += Point::new(uniform(), uniform()) * step;
            (k as f64 * every, p)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circle_stays_on_its_orbit_and_turns_once_per_period() {
        let c = Point::new(0.5, -0.1);
        let (at, path) = circle(c, 0.2, 2.0, 0.5, 4.0);
        assert!(((at - c).norm() - 0.2).abs() < 1e-12);
        assert_eq!(path.len(), 2 * CIRCLE_SEGMENTS);
        for (_, p) in &path {
            assert!(((p - c).norm() - 0.2).abs() < 1e-12);
        }
        // One period later it is back where it started.
        let (t, p) = path[CIRCLE_SEGMENTS - 1];
        assert!((t - 2.0).abs() < 1e-12 && (p - at).norm() < 1e-12);
        // Counter-clockwise: a quarter period turns by +π/2.
        let (_, q) = path[CIRCLE_SEGMENTS / 4 - 1];
        let (a0, a1) = ((at - c).y.atan2((at - c).x), (q - c).y.atan2((q - c).x));
        assert!((a1 - a0 - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
    }

    #[test]
    fn walk_is_seeded_bounded_and_pinned() {
        let at = Point::new(0.3, 0.3);
        let a = walk(7, at, 0.05, 0.25, 5.0);
        let b = walk(7, at, 0.05, 0.25, 5.0);
        let c = walk(8, at, 0.05, 0.25, 5.0);
        assert_eq!(a.len(), 20);
        assert_eq!(a, b, "same seed, same walk");
        assert_ne!(a, c, "another seed, another walk");
        let mut prev = at;
        for (_, p) in &a {
            let d = p - prev;
            assert!(d.x.abs() <= 0.05 && d.y.abs() <= 0.05);
            prev = *p;
        }
        assert!((a.last().unwrap().1 - at).norm() > 1e-3, "the walk moves");
        // The stream is ours and fixed: pin the first knot of seed 7.
        let (t, p) = a[0];
        assert_eq!(t, 0.25);
        let pinned = Point::new(0.3 + 0.05 * first_uniforms(7).0, 0.3 + 0.05 * first_uniforms(7).1);
        assert!((p - pinned).norm() < 1e-15);
    }

    /// The first two SplitMix64 draws, computed independently of `walk`.
    fn first_uniforms(seed: u64) -> (f64, f64) {
        fn mix(z: u64) -> u64 {
            let z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
            let z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
            z ^ (z >> 31)
        }
        let g = 0x9E3779B97F4A7C15u64;
        let u = |z: u64| ((mix(z) >> 11) as f64 / 9007199254740992.0) * 2.0 - 1.0;
        (u(seed.wrapping_add(g)), u(seed.wrapping_add(g.wrapping_mul(2))))
    }
}
