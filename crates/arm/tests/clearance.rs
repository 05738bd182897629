//! Link-ellipse clearance: the thesis's sign error (eq. 3.14/4.11) would make
//! these fail at any link angle other than 0 and π.

mod common;
use common::*;
use horizon_arm::{Joints, Obstacle, Point};

fn q2(a: f64, b: f64) -> Joints {
    Joints::from_column_slice(&[a, b, 0., 0., 0., 0., 0., 0.])
}

/// A point at (s_a·A, s_b·B) in link `link`'s ellipse frame, A and B the
/// (inflated) semi-axes.
fn point_in_frame(arm: &horizon_arm::Arm, q: &Joints, link: usize, s_a: f64, s_b: f64, r: f64) -> Point {
    let (c, phi) = arm.ellipse_pose(q, link);
    let e = arm.link(link).ellipse;
    let u = Point::new(phi.cos(), phi.sin());
    let v = Point::new(-phi.sin(), phi.cos());
    c + u * (s_a * (e.a + r)) + v * (s_b * (e.b + r))
}

#[test]
fn points_inside_and_outside_each_ellipse_at_several_angles() {
    let arm = two_link();
    let samples = [
        (0.9, 0.0, true),
        (1.1, 0.0, false),
        (-0.95, 0.0, true),
        (0.0, 0.9, true),
        (0.0, -1.2, false),
        (0.6, 0.6, true),
        (0.8, -0.8, false),
        (0.0, 0.0, true),
    ];
    for &(a1, a2) in &[(0.0, 0.0), (0.4, 1.0471975511965976), (1.3, -0.7), (-2.5, 2.0), (3.0, 0.2)] {
        let q = q2(a1, a2);
        for link in 0..2 {
            for &(sa, sb, inside) in &samples {
                for &r in &[0.0, 0.03] {
                    let o = Obstacle { at: point_in_frame(&arm, &q, link, sa, sb, r), radius: r };
                    let h = arm.link_clearance(&q, link, &o);
                    assert!(
                        (h - (sa * sa + sb * sb - 1.0)).abs() < 1e-9,
                        "q=({a1},{a2}) link {link} ({sa},{sb}) r={r}: h={h}"
                    );
                    assert_eq!(h < 0.0, inside, "q=({a1},{a2}) link {link} ({sa},{sb}) r={r}");
                }
            }
        }
    }
}

#[test]
fn thesis_experiment_2_start_is_inside_link_2() {
    // DESIGN §3: with the thesis's data, (0, π/3) is inside link 2's ellipse
    // for the obstacle at (0.43, 0.15).
    let arm = two_link();
    let q = q2(0.0, std::f64::consts::FRAC_PI_3);
    let c = arm.clearance(&q, &[Obstacle::point(0.43, 0.15)]);
    assert!(c.value < 0.0 && c.link == 1, "{c:?}");
    // And S1's obstacle at (0.43, 0) is clear of the S1 start pose.
    assert!(arm.clearance(&q, &[Obstacle::point(0.43, 0.0)]).is_clear());
}

#[test]
fn clearance_gradient_matches_finite_differences() {
    let mut r = rng(21);
    for n in 1..=8 {
        let arm = random_arm(n, 0.0, &mut r);
        for _ in 0..5 {
            let q = random_joints(n, 3.0, &mut r);
            let o = Obstacle::round(
                rand::Rng::random_range(&mut r, -1.0..1.0),
                rand::Rng::random_range(&mut r, -1.0..1.0),
                0.05,
            );
            for link in 0..n {
                let (h, g) = arm.link_clearance_gradient(&q, link, &o);
                assert!((h - arm.link_clearance(&q, link, &o)).abs() < 1e-12);
                for k in 0..n {
                    let mut e = Joints::zeros();
                    e[k] = 1e-6;
                    let fd = (arm.link_clearance(&(q + e), link, &o) - arm.link_clearance(&(q - e), link, &o)) / 2e-6;
                    assert!(rel_err(fd, g[k]) < 1e-6, "n={n} link {link} dq{k}: {} vs {fd}", g[k]);
                }
            }
        }
    }
}

#[test]
fn clearance_hessian_matches_duals_and_finite_differences() {
    use horizon_arm::clearance::link_clearance_generic;
    use horizon_arm::kinematics::frames;
    use horizon_arm::num_dual::HyperDual64;
    let mut r = rng(22);
    for n in 1..=8 {
        let arm = random_arm(n, 0.0, &mut r);
        for _ in 0..5 {
            let q = random_joints(n, 3.0, &mut r);
            let o = Obstacle::round(
                rand::Rng::random_range(&mut r, -1.0..1.0),
                rand::Rng::random_range(&mut r, -1.0..1.0),
                0.05,
            );
            for link in 0..n {
                let (h, g, hess) = arm.link_clearance_hessian(&q, link, &o);
                assert!((h - arm.link_clearance(&q, link, &o)).abs() < 1e-12);
                let (_, g2) = arm.link_clearance_gradient(&q, link, &o);
                for k in 0..n {
                    assert_eq!(g[k], g2[k]);
                    for m in 0..n {
                        // Exact second derivative on hyper-dual numbers.
                        let mut x: Vec<HyperDual64> = (0..n).map(|i| HyperDual64::from(q[i])).collect();
                        x[k].eps1 = 1.0;
                        x[m].eps2 = 1.0;
                        let exact = link_clearance_generic(&arm, &frames(&arm, &x), link, &o).eps1eps2;
                        assert!(
                            (hess[(k, m)] - exact).abs() <= 1e-10 * (1.0 + exact.abs()),
                            "n={n} link {link} ({k},{m}): {} vs {exact}",
                            hess[(k, m)]
                        );
                        // And central differences of the gradient.
                        let mut e = Joints::zeros();
                        e[m] = 1e-6;
                        let fd = (arm.link_clearance_gradient(&(q + e), link, &o).1[k]
                            - arm.link_clearance_gradient(&(q - e), link, &o).1[k])
                            / 2e-6;
                        assert!(
                            (fd - hess[(k, m)]).abs() < 1e-5 * (1.0 + fd.abs()),
                            "n={n} link {link} ({k},{m}): {} vs fd {fd}",
                            hess[(k, m)]
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn passive_links_never_reach_and_active_links_are_not_missed() {
    let arm = two_link();
    // Far beyond reach: every link passive.
    let far = Obstacle::point(2.0, 0.0);
    assert!(!arm.link_can_reach(0, &far) && !arm.link_can_reach(1, &far));
    // Close to the base: link 1 can reach it, link 2 cannot.
    let near = Obstacle::point(0.03, 0.02);
    assert!(arm.link_can_reach(0, &near));
    assert!(!arm.link_can_reach(1, &near));
    // A moving obstacle that passes through reach is active.
    assert!(arm.link_can_reach_segment(1, Point::new(2.0, 0.0), Point::new(0.3, 0.1), 0.0));
    // Conservative: wherever a sampled pose touches an obstacle, the test says reachable.
    let mut r = rng(22);
    for n in [2, 3, 5] {
        let arm = random_arm(n, 0.0, &mut r);
        for _ in 0..300 {
            let q = random_joints(n, 3.2, &mut r);
            let o = Obstacle::round(
                rand::Rng::random_range(&mut r, -2.0..2.0),
                rand::Rng::random_range(&mut r, -2.0..2.0),
                0.02,
            );
            for link in 0..n {
                if arm.link_clearance(&q, link, &o) < 0.0 {
                    assert!(arm.link_can_reach(link, &o), "n={n}: link {link} called passive but touches {o:?}");
                }
            }
        }
    }
}

#[test]
fn saturation_respects_limits_and_rejects_nan() {
    let arm = two_link();
    let t = arm.saturate(&Joints::from_column_slice(&[100.0, f64::NAN, 5.0, 0., 0., 0., 0., 0.]));
    assert_eq!((t[0], t[1], t[2]), (30.0, 0.0, 0.0));
}
