//! What the control law's tests share: the light chains under gravity
//! and a joint vector from a slice.

#![allow(dead_code)]

use horizon_arm::{Arm, Ellipse, Joints, Limits, Link};

/// Gravity (m/s²).
pub const G: f64 = 9.81;

/// A chain of `n` uniform rods (0.3 m, 1 kg) whose torque limits are
/// `factor` × the largest gravity torque each joint can see (arm stretched
/// level): joint i holds Σ_{j ≥ i} m g (distance of link j's centre of mass).
pub fn light_chain(n: usize, factor: f64) -> Arm {
    let (len, mass) = (0.3, 1.0);
    let links: Vec<Link> = (0..n)
        .map(|i| {
            let lever: f64 = (0..n - i).map(|k| (k as f64 + 0.5) * len).sum();
            let tau = factor * mass * G * lever;
            Link {
                length: len,
                mass,
                inertia: mass * len * len / 12.0,
                com: len / 2.0,
                ellipse: Ellipse { center: len / 2.0, a: 0.6 * len, b: 0.05 },
                q: Limits::new(-std::f64::consts::PI, std::f64::consts::PI),
                qd: Limits::new(-10.0, 10.0),
                tau: Limits::new(-tau, tau),
            }
        })
        .collect();
    Arm::new(&links, G).unwrap()
}

pub fn joints(v: &[f64]) -> Joints {
    let mut j = Joints::zeros();
    j.as_mut_slice()[..v.len()].copy_from_slice(v);
    j
}
