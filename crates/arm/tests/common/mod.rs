//! Shared helpers for the arm tests: the thesis arms and random arms.
#![allow(dead_code)]

use horizon_arm::{Arm, Ellipse, Joints, Limits, Link};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

pub fn two_link() -> Arm {
    let l1 = Link {
        length: 0.32,
        mass: 9.244,
        inertia: 0.2097,
        com: 0.16,
        ellipse: Ellipse { center: 0.16, a: 0.065957f64.sqrt(), b: 0.0088631f64.sqrt() },
        q: Limits::new(-3.1416, 3.1416),
        qd: Limits::new(-10.0, 10.0),
        tau: Limits::new(-30.0, 30.0),
    };
    let l2 = Link {
        length: 0.21,
        mass: 3.529,
        inertia: 0.0206,
        com: 0.046,
        ellipse: Ellipse { center: 0.083545, a: 0.030155f64.sqrt(), b: 0.0041179f64.sqrt() },
        q: Limits::new(-3.1416, 3.1416),
        qd: Limits::new(-10.0, 10.0),
        tau: Limits::new(-6.0, 6.0),
    };
    Arm::new(&[l1, l2], 0.0).unwrap()
}

pub fn rng(seed: u64) -> SmallRng {
    SmallRng::seed_from_u64(seed)
}

/// A random but physically plausible arm of n links.
pub fn random_arm(n: usize, gravity: f64, r: &mut SmallRng) -> Arm {
    let links: Vec<Link> = (0..n)
        .map(|_| {
            let length = r.random_range(0.1..0.6);
            Link {
                length,
                mass: r.random_range(0.5..10.0),
                inertia: r.random_range(0.005..0.3),
                com: r.random_range(0.0..length),
                ellipse: Ellipse { center: length / 2.0, a: length * 0.6, b: length * 0.2 },
                q: Limits::new(-3.2, 3.2),
                qd: Limits::new(-10.0, 10.0),
                tau: Limits::new(-30.0, 30.0),
            }
        })
        .collect();
    Arm::new(&links, gravity).unwrap()
}

pub fn random_joints(n: usize, scale: f64, r: &mut SmallRng) -> Joints {
    let mut v = Joints::zeros();
    for i in 0..n {
        v[i] = r.random_range(-scale..scale);
    }
    v
}

/// Relative error with a floor so that tiny entries compare absolutely.
pub fn rel_err(a: f64, b: f64) -> f64 {
    (a - b).abs() / (1.0 + a.abs().max(b.abs()))
}
