//! Shared fixtures for horizon's benchmarks.

use horizon_arm::{Arm, Ellipse, Joints, Limits, Link};

/// The thesis's 2-link arm (Table 4.1) built in code so the benchmarks do
/// not depend on file loading.
pub fn two_link() -> Arm {
    let link = |length, mass, inertia, com, center: f64, a2: f64, b2: f64, tau: f64| Link {
        length,
        mass,
        inertia,
        com,
        ellipse: Ellipse { center, a: a2.sqrt(), b: b2.sqrt() },
        q: Limits::new(-3.1416, 3.1416),
        qd: Limits::new(-10.0, 10.0),
        tau: Limits::new(-tau, tau),
    };
    Arm::new(
        &[
            link(0.32, 9.244, 0.2097, 0.16, 0.16, 0.065957, 0.0088631, 30.0),
            link(0.21, 3.529, 0.0206, 0.046, 0.083545, 0.030155, 0.0041179, 6.0),
        ],
        0.0,
    )
    .expect("thesis arm is valid")
}

/// A uniform n-link arm (lengths 0.5/n·2, like the thesis's 3-link arm scaled).
pub fn uniform_arm(n: usize) -> Arm {
    let l = 1.5 / n as f64;
    let links: Vec<Link> = (0..n)
        .map(|_| Link {
            length: l,
            mass: 2.06,
            inertia: 2.06 * l * l / 12.0,
            com: l / 2.0,
            ellipse: Ellipse { center: l / 2.0, a: 0.32 * l / 0.5, b: 0.02 * l / 0.5 },
            q: Limits::new(-3.1416, 3.1416),
            qd: Limits::new(-10.0, 10.0),
            tau: Limits::new(-50.0, 50.0),
        })
        .collect();
    Arm::new(&links, 9.81).expect("uniform arm is valid")
}

/// A fixed, non-trivial joint vector.
pub fn joints(n: usize, seed: f64) -> Joints {
    let mut v = Joints::zeros();
    for i in 0..n {
        v[i] = (seed * (i as f64 + 1.0)).sin();
    }
    v
}
