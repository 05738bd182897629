//! Builders of hand-made horizons (tests, tools and the seam for the planner
//! service: it fills a loaned [`Horizon`] the same way).

use horizon_arm::{Arm, Joints};
use horizon_messages::{horizon_flags, status, Header, Horizon, MAX_NODES};

/// Fills `h` with a window of a smooth rest-to-rest joint move from
/// `from` to `to` (quintic in time, `duration` s, starting at monotonic
/// `move_t0_ns`, held at `to` afterwards): `nodes` nodes over
/// [`offset`, `offset + span`] s of the move; the horizon's `t0_ns` is
/// `move_t0_ns + offset`, its header's publish stamp the clock now or
/// `t0_ns`, whichever is earlier. Torques from the arm's inverse dynamics.
#[allow(clippy::too_many_arguments)]
pub fn fill_move(
    h: &mut Horizon,
    arm: &Arm,
    seq: u64,
    move_t0_ns: u64,
    offset: f64,
    from: &Joints,
    to: &Joints,
    duration: f64,
    span: f64,
    nodes: usize,
) {
    let n = arm.n();
    let nodes = nodes.clamp(2, MAX_NODES);
    let t0_ns = move_t0_ns + (offset * 1e9) as u64;
    h.header = Header::derived(seq, t0_ns);
    // Never stamped after the time the plan is for: on simulated time (t0
    // far from the real clock) a real-clock stamp would be in the future of
    // the simulated now and refused (`Reject::FutureStamp`), depending on the
    // machine's uptime; on the real clock it is the real stamp, or earlier.
    h.header.publish_ns = h.header.publish_ns.min(t0_ns);
    h.n = n as u32;
    h.nodes = nodes as u32;
    h.status = status::SOLVED;
    h.flags = horizon_flags::HAS_TORQUE;
    h.t0_ns = t0_ns;
    h.valid_until_ns = 0;
    for k in 0..nodes {
        let rel = span * k as f64 / (nodes - 1) as f64;
        let t = offset + rel;
        let x = (t / duration).clamp(0.0, 1.0);
        let s = x * x * x * (10.0 - 15.0 * x + 6.0 * x * x);
        let moving = t < duration;
        let ds = if moving { 30.0 * x * x * (1.0 - x) * (1.0 - x) / duration } else { 0.0 };
        let dds = if moving { 60.0 * x * (1.0 - x) * (1.0 - 2.0 * x) / (duration * duration) } else { 0.0 };
        h.t[k] = rel;
        let mut q = Joints::zeros();
        let mut qd = Joints::zeros();
        let mut qdd = Joints::zeros();
        for i in 0..n {
            let d = to[i] - from[i];
            q[i] = from[i] + d * s;
            qd[i] = d * ds;
            qdd[i] = d * dds;
        }
        let tau = arm.inverse_dynamics(&q, &qd, &qdd);
        for i in 0..n {
            h.q[k][i] = q[i];
            h.qd[k][i] = qd[i];
            h.tau[k][i] = tau[i];
        }
        if k == 0 {
            for i in 0..n {
                h.q0[i] = q[i];
                h.qd0[i] = qd[i];
            }
        }
    }
}
