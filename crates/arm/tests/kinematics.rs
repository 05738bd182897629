mod common;
use common::*;
use horizon_arm::Joints;

#[test]
fn tip_of_straight_two_link_arm() {
    let arm = two_link();
    let tip = arm.tip(&Joints::zeros());
    assert!((tip.x - 0.53).abs() < 1e-15 && tip.y.abs() < 1e-15);
    let mut q = Joints::zeros();
    q[0] = std::f64::consts::FRAC_PI_2;
    q[1] = -std::f64::consts::FRAC_PI_2;
    let tip = arm.tip(&q);
    assert!((tip.x - 0.21).abs() < 1e-12 && (tip.y - 0.32).abs() < 1e-12);
    assert!((arm.reach() - 0.53).abs() < 1e-15);
    assert!((arm.inner_reach() - 0.11).abs() < 1e-12);
}

#[test]
fn jacobian_and_its_derivative_match_finite_differences() {
    let mut r = rng(11);
    for n in 1..=8 {
        let arm = random_arm(n, 0.0, &mut r);
        let q = random_joints(n, 3.0, &mut r);
        let qd = random_joints(n, 2.0, &mut r);
        let j = arm.tip_jacobian(&q);
        let h = 1e-6;
        for k in 0..n {
            let mut e = Joints::zeros();
            e[k] = h;
            let fd = (arm.tip(&(q + e)) - arm.tip(&(q - e))) / (2.0 * h);
            assert!((fd.x - j[(0, k)]).abs() < 1e-8 && (fd.y - j[(1, k)]).abs() < 1e-8, "n={n} J col {k}");
        }
        let jd = arm.tip_jacobian_dot(&q, &qd);
        let fd = (arm.tip_jacobian(&(q + qd * h)) - arm.tip_jacobian(&(q - qd * h))) / (2.0 * h);
        assert!((fd - jd).abs().max() < 1e-7, "n={n} Jdot");
        // Ellipse centres sit on their link axes.
        let pts = arm.joint_points(&q);
        for l in 0..n {
            let (c, phi) = arm.ellipse_pose(&q, l);
            let axis = (pts[l + 1] - pts[l]).normalize();
            let along = (c - pts[l]).dot(&axis);
            assert!((along - arm.link(l).ellipse.center).abs() < 1e-12);
            assert!(((c - pts[l]) - axis * along).norm() < 1e-12);
            assert!((phi.cos() - axis.x).abs() < 1e-12 && (phi.sin() - axis.y).abs() < 1e-12);
        }
    }
}
