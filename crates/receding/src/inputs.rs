//! What the planner accepts as its inputs. A received joint state or
//! obstacle set that lies — a NaN or an infinity, the wrong joint count, more
//! obstacles than a set holds, a negative radius, a stamp from the future —
//! is rejected by reason and never planned from; and the planner never plans
//! on a world (obstacle data) or a state older than a timeout: it publishes
//! nothing then, the controller runs out the horizon it has, brakes and
//! holds, and planning resumes when fresh data returns.
//!
//! Stamps are CLOCK_MONOTONIC publish times of one host (DESIGN §1); a stamp
//! is "from the future" when it is more than [`FUTURE_TOLERANCE_NS`] ahead
//! of the receiver's clock, which no honest sender on the same host can be.

use horizon_messages::{JointState, ObstacleSet, MAX_JOINTS, MAX_OBSTACLES};

/// The tolerance for stamps from the future (`horizon_messages::FUTURE_TOLERANCE_NS`).
pub use horizon_messages::FUTURE_TOLERANCE_NS;
/// Oldest obstacle data the planner plans on (ns): 25 periods of the 100 Hz
/// obstacle source. Older, the world is stale and no horizon is published.
pub const WORLD_TIMEOUT_NS: u64 = 250_000_000;
/// Oldest joint state the planner plans from (ns): 100 periods of the 1 kHz
/// plant.
pub const STATE_TIMEOUT_NS: u64 = 100_000_000;

/// Why a received message was not used.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Lie {
    /// A joint state for another arm (or a joint count past the message's capacity).
    WrongJoints,
    /// More obstacles than a set holds.
    BadCount,
    /// A NaN or an infinity in the data used, or a negative radius.
    NonFinite,
    /// Published more than [`FUTURE_TOLERANCE_NS`] after now.
    FutureStamp,
}

impl Lie {
    /// Number of reasons.
    pub const COUNT: usize = 4;
    /// The reason's name in the planner's summary.
    pub fn name(self) -> &'static str {
        match self {
            Lie::WrongJoints => "wrong_joints",
            Lie::BadCount => "bad_count",
            Lie::NonFinite => "non_finite",
            Lie::FutureStamp => "future_stamp",
        }
    }
}

/// Checks a joint state for an arm of `n` joints, received at `now_ns`.
pub fn check_state(s: &JointState, n: usize, now_ns: u64) -> Result<(), Lie> {
    if s.n as usize != n || n > MAX_JOINTS {
        return Err(Lie::WrongJoints);
    }
    if !s.t.is_finite() || s.q[..n].iter().chain(&s.qd[..n]).any(|v| !v.is_finite()) {
        return Err(Lie::NonFinite);
    }
    if horizon_messages::from_the_future(s.header.publish_ns, now_ns) {
        return Err(Lie::FutureStamp);
    }
    Ok(())
}

/// Checks an obstacle set received at `now_ns`.
pub fn check_obstacles(o: &ObstacleSet, now_ns: u64) -> Result<(), Lie> {
    if o.count as usize > MAX_OBSTACLES {
        return Err(Lie::BadCount);
    }
    let bad = |x: f64| !x.is_finite();
    if bad(o.t)
        || o.active().iter().any(|b| bad(b.x) || bad(b.y) || bad(b.vx) || bad(b.vy) || bad(b.radius) || b.radius < 0.0)
    {
        return Err(Lie::NonFinite);
    }
    if horizon_messages::from_the_future(o.header.publish_ns, now_ns) {
        return Err(Lie::FutureStamp);
    }
    Ok(())
}

/// Whether data published at `publish_ns` is older than `timeout_ns` at `now_ns`.
pub fn too_old(publish_ns: u64, now_ns: u64, timeout_ns: u64) -> bool {
    now_ns.saturating_sub(publish_ns) > timeout_ns
}

/// Counts of rejected messages by [`Lie`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LieCounts(pub [u64; Lie::COUNT]);

impl LieCounts {
    /// Counts one.
    pub fn add(&mut self, lie: Lie) {
        self.0[lie as usize] += 1;
    }
    /// All rejections.
    pub fn total(&self) -> u64 {
        self.0.iter().sum()
    }
}
