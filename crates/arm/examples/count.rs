// Instruction-count probe: valgrind --tool=callgrind target/release/examples/count
use horizon_arm::*;
fn main() {
    let l = |length: f64| Link {
        length,
        mass: 2.0,
        inertia: 0.1,
        com: length / 2.0,
        ellipse: Ellipse { center: 0.1, a: 0.2, b: 0.05 },
        q: Limits::UNBOUNDED,
        qd: Limits::UNBOUNDED,
        tau: Limits::new(-30.0, 30.0),
    };
    let arm = Arm::new(&[l(0.32), l(0.21)], 0.0).unwrap();
    let which = std::env::args().nth(1).unwrap_or_default();
    let mut q = Joints::zeros();
    let mut acc = 0.0;
    for k in 0..10000 {
        q[0] = k as f64 * 1e-4;
        q[1] = 0.5;
        acc += match which.as_str() {
            "id" => arm.inverse_dynamics(&q, &q, &q)[0],
            "fd" => arm.forward_dynamics(&q, &q, &q)[0],
            "fdd" => arm.forward_dynamics_derivatives(&q, &q, &q).dq[(0, 0)],
            _ => 0.0,
        };
    }
    println!("{acc}");
}
