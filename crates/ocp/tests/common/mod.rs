//! Shared test fixtures: the thesis arms and scenarios, built from the types.
#![allow(dead_code)]

use std::f64::consts::PI;

use horizon_arm::{Arm, ArmState, Ellipse, Joints, Limits, Link, Point};
use horizon_scenario::{Goal, Method, MovingObstacle, Profile, Reference, Scenario, SolverSection, Task};

pub fn joints(v: &[f64]) -> Joints {
    let mut j = Joints::zeros();
    j.as_mut_slice()[..v.len()].copy_from_slice(v);
    j
}

pub fn two_link() -> Arm {
    let lim = |tau: f64| (Limits::new(-PI, PI), Limits::new(-10.0, 10.0), Limits::new(-tau, tau));
    let (q1, v1, t1) = lim(30.0);
    let (q2, v2, t2) = lim(6.0);
    Arm::new(
        &[
            Link {
                length: 0.32,
                mass: 9.244,
                inertia: 0.2097,
                com: 0.16,
                ellipse: Ellipse { center: 0.16, a: 0.065957f64.sqrt(), b: 0.0088631f64.sqrt() },
                q: q1,
                qd: v1,
                tau: t1,
            },
            Link {
                length: 0.21,
                mass: 3.529,
                inertia: 0.0206,
                com: 0.046,
                ellipse: Ellipse { center: 0.083545, a: 0.030155f64.sqrt(), b: 0.0041179f64.sqrt() },
                q: q2,
                qd: v2,
                tau: t2,
            },
        ],
        0.0,
    )
    .unwrap()
}

/// The thesis 3-link arm, with gravity so that every derivative path is exercised.
pub fn three_link(gravity: f64) -> Arm {
    let l = Link {
        length: 0.5,
        mass: 2.06,
        inertia: 0.42917,
        com: 0.25,
        ellipse: Ellipse { center: 0.25, a: 0.16, b: 0.01 },
        q: Limits::new(-PI, PI),
        qd: Limits::new(-10.0, 10.0),
        tau: Limits::new(-50.0, 50.0),
    };
    Arm::new(&[l, l, l], gravity).unwrap()
}

pub fn obstacle(x: f64, y: f64) -> MovingObstacle {
    MovingObstacle { at: Point::new(x, y), radius: 0.0, path: Vec::new() }
}

pub fn scenario(
    name: &str,
    arm: Arm,
    task: Task,
    obstacles: Vec<MovingObstacle>,
    method: Method,
    nodes: usize,
) -> Scenario {
    Scenario {
        name: name.into(),
        source: "test".into(),
        arm,
        task,
        obstacles,
        solver: SolverSection { method, nodes, ..Default::default() },
        rhc: None,
        run: None,
    }
}

pub fn tracking_task() -> Task {
    Task {
        duration: 2.0,
        start: ArmState::new(joints(&[0.0, PI / 3.0]), Joints::zeros()),
        goal: Goal { q: None, qd: Some(Joints::zeros()) },
        w_u: 1.0,
        w_e: 100.0,
        reference: Some(Reference {
            from: Point::new(0.425, 0.181865),
            to: Point::new(0.425, -0.181865),
            profile: Profile::Cosine,
        }),
    }
}

/// S1: 2-link tracking past an obstacle at (0.43, 0).
pub fn s1(method: Method, nodes: usize) -> Scenario {
    scenario("S1", two_link(), tracking_task(), vec![obstacle(0.43, 0.0)], method, nodes)
}

pub fn p2p_task(q0: [f64; 2], q1: [f64; 2], tf: f64) -> Task {
    Task {
        duration: tf,
        start: ArmState::new(joints(&q0), Joints::zeros()),
        goal: Goal { q: Some(joints(&q1)), qd: Some(Joints::zeros()) },
        w_u: 1.0,
        w_e: 100.0,
        reference: None,
    }
}

/// S4: point-to-point (0, π/6) → (−π/4, π/4), obstacle (0.30, 0.25), t_f = 5.
pub fn s4(method: Method, nodes: usize) -> Scenario {
    scenario(
        "S4",
        two_link(),
        p2p_task([0.0, PI / 6.0], [-PI / 4.0, PI / 4.0], 5.0),
        vec![obstacle(0.30, 0.25)],
        method,
        nodes,
    )
}
