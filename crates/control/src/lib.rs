//! # horizon-control — track the newest valid horizon, or brake
//!
//! The pure control law of horizon's 1 kHz controller, separated from all I/O
//! so that it can be tested on simulated time (the service in
//! `services/controller` feeds it from iceoryx2 and publishes its output).
//!
//! Each tick:
//!
//! 1. a newly received [`Horizon`] is offered with [`Controller::offer`]. It is
//!    **validated** and either copied into the controller's own preallocated
//!    slot (becoming the active plan) or rejected with a counted
//!    [`Reject`] reason: wrong joint count, invalid node count or times, non-
//!    finite data, a solver status that is not a success (a least-violating
//!    `SOLVED_ELASTIC` plan counts as one only with `CLEAR_OF_OBSTACLES`: it
//!    cuts into the planner's safety margin, never into an obstacle), stale (now past its
//!    validity: `valid_until_ns`, or `t0_ns` + the default validity, i.e. the
//!    control horizon, when the planner leaves it 0), or planned from a state
//!    too far from the measured one (the plan evaluated now differs from the
//!    measured state by more than a threshold in q or q̇ — the arm is not
//!    where the plan thinks it is, e.g. because it was braking while the
//!    planner solved). A rejected horizon never replaces the active one.
//! 2. [`Controller::tick`] computes the torque. With an active plan, the
//!    plan is interpolated at the current time — cubic Hermite on q with q̇ as
//!    slopes (so q̇_ref and q̈_ref are its first and second derivatives), linear
//!    on τ — and tracked by computed-torque PD, either in joint space
//!
//!    τ = M(q)(q̈_ref + Kp(q_ref − q) + Kd(q̇_ref − q̇)) + C(q,q̇)q̇ + g(q)
//!
//!    or in the workspace, the thesis's eq. 5.3 (§5.3.4) written correctly:
//!    with x = p_tip(q), ẋ = J q̇ and x_d, ẋ_d, ẍ_d the tip motion of the plan,
//!
//!    a = ẍ_d + Kd_x(ẋ_d − ẋ) + Kp_x(x_d − x),
//!    q̈* = J⁺(a − J̇q̇) + (I − J⁺J)(Kp(q_ref − q) + Kd(q̇_ref − q̇)),
//!    τ = M(q) q̈* + C(q,q̇)q̇ + g(q),
//!
//!    or, with the planner's time-varying LQR gains (`Law::PlannedGains`,
//!    for a horizon that carries them, `HAS_GAINS` and `HAS_TORQUE`),
//!
//!    τ = τ_plan(t) + K(t)·[q_ref − q; q̇_ref − q̇],
//!
//!    with K interpolated linearly between the nodes' K_k (n × 2n) like τ;
//!    a horizon without gains is tracked by the joint-space law instead.
//!
//!    In the workspace law J⁺ = Jᵀ(JJᵀ + λ²I)⁻¹ is a damped pseudo-inverse (the thesis's
//!    J⁻¹ exists only for n = 2 away from singularities; its printed eq. 5.3
//!    also mixes up the order of J⁻ᵀ M J⁻¹ and drops the J̇q̇ term, which are
//!    fixed here). The joint-space term in the null space keeps redundant
//!    arms (n > 2) on the plan.
//! 3. With no valid plan (none yet, the active one expired, or every new one
//!    rejected) the controller **brakes**: τ = C q̇ + g − M·k_b·q̇, i.e.
//!    q̈ = −k_b q̇, while within limits; beyond them, the joints that need
//!    more apply their limit and every other joint still gets q̈_i = −k_b q̇_i
//!    (the torque box projected on in the M⁻¹ metric, not clipped joint by
//!    joint), until every |q̇| < `rest_speed`; then
//!    it **holds** the position it came to rest at with a PD law on top of
//!    gravity compensation.
//! 4. Whatever happens, the output is saturated to the arm's torque limits
//!    ([`Arm::saturate`]), and non-finite values become 0.
//!
//! Nothing here allocates, locks or does I/O after [`Controller::new`]
//! (proven by `tests/no_alloc.rs` with a counting global allocator).

use horizon_arm::{hermite, Arm, JointMatrix, Joints, Point};
use horizon_messages::{mode, status, Horizon, MAX_JOINTS, MAX_NODES};

mod tick; pub use tick::{ControlLoop, ControlStep};

/// Which computed-torque law tracks the plan.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Law {
    /// Joint space computed-torque PD.
    Joint,
    /// Workspace (tip) computed-torque PD, thesis eq. 5.3 (corrected).
    Workspace,
    /// τ = τ_plan + K(t)·[q_ref − q; q̇_ref − q̇] with the horizon's gains;
    /// joint-space PD when a horizon carries none.
    PlannedGains,
}

impl Law {
    pub fn from_name(s: &str) -> Option<Law> {
        match s {
            "joint" => Some(Law::Joint),
            "workspace" => Some(Law::Workspace),
            "planned-gains" => Some(Law::PlannedGains),
            _ => None,
        }
    }
    pub fn name(&self) -> &'static str {
        match self {
            Law::Joint => "joint",
            Law::Workspace => "workspace",
            Law::PlannedGains => "planned-gains",
        }
    }
    /// The law an experiment's `[controller] law` selects.
    pub fn from_scenario(l: horizon_scenario::TrackingLaw) -> Law {
        match l {
            horizon_scenario::TrackingLaw::Joint => Law::Joint,
            horizon_scenario::TrackingLaw::Workspace => Law::Workspace,
            horizon_scenario::TrackingLaw::PlannedGains => Law::PlannedGains,
        }
    }
}

/// Controller settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerConfig {
    pub law: Law,
    /// Joint-space PD gains (1/s², 1/s): natural frequency √kp.
    pub kp: f64,
    pub kd: f64,
    /// Workspace PD gains (1/s², 1/s).
    pub kp_x: f64,
    pub kd_x: f64,
    /// Damping λ of the pseudo-inverse (m).
    pub damping: f64,
    /// Validity of a horizon that gives no `valid_until_ns`, after its
    /// `t0_ns` (ns). Default: the control horizon, 0.3 s.
    pub default_validity_ns: u64,
    /// Reject a horizon whose state now differs from the measured one by more
    /// than this in any joint (rad) …
    pub max_q_error: f64,
    /// … or in any joint velocity (rad/s).
    pub max_qd_error: f64,
    /// Braking rate k_b (1/s): q̈ = −k_b q̇ while within limits.
    pub brake_rate: f64,
    /// Speed under which a braking arm counts as at rest (rad/s).
    pub rest_speed: f64,
    /// Holding PD gains (1/s², 1/s).
    pub hold_kp: f64,
    pub hold_kd: f64,
    /// Use the plan's own dynamics q̈ = FD(q_ref, q̇_ref, τ_ref) as the
    /// reference acceleration instead of the Hermite second derivative (only
    /// when the horizon carries torques, `HAS_TORQUE`).
    pub plan_acceleration: bool,
    /// Execute least-violating plans that the planner found clear of the
    /// obstacles themselves (`SOLVED_ELASTIC` + `CLEAR_OF_OBSTACLES`). Off:
    /// only plans solved as posed run (the strict rule), the rest brake.
    pub run_relaxed_plans: bool,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        ControllerConfig {
            law: Law::Joint,
            kp: 400.0,
            kd: 40.0,
            kp_x: 400.0,
            kd_x: 40.0,
            damping: 0.01,
            default_validity_ns: 300_000_000,
            max_q_error: 0.15,
            max_qd_error: 1.5,
            brake_rate: 10.0,
            rest_speed: 0.02,
            hold_kp: 100.0,
            hold_kd: 20.0,
            plan_acceleration: false,
            run_relaxed_plans: true,
        }
    }
}

/// Why a horizon was not executed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reject {
    /// Its joint count is not the arm's.
    WrongJoints,
    /// Fewer than 2 or more than `MAX_NODES` nodes, or times not strictly increasing.
    BadNodes,
    /// A NaN or infinity in its times, states or torques.
    NonFinite,
    /// Solver status is not a success (nor a least-violating plan clear of
    /// the obstacles themselves: `status::is_executable`).
    Status,
    /// Now is past its validity (or past its last node).
    Stale,
    /// Planned from a state too far from the measured one.
    FarState,
}

impl Reject {
    pub const COUNT: usize = 6;
    pub const ALL: [Reject; Reject::COUNT] =
        [Reject::WrongJoints, Reject::BadNodes, Reject::NonFinite, Reject::Status, Reject::Stale, Reject::FarState];
    pub fn name(&self) -> &'static str {
        match self {
            Reject::WrongJoints => "wrong_joints",
            Reject::BadNodes => "bad_nodes",
            Reject::NonFinite => "non_finite",
            Reject::Status => "status",
            Reject::Stale => "stale",
            Reject::FarState => "far_state",
        }
    }
}

/// The controller's counters.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counters {
    pub ticks: u64,
    pub offered: u64,
    pub accepted: u64,
    /// Of the accepted: least-violating plans clear of the obstacles
    /// (`SOLVED_ELASTIC` with `CLEAR_OF_OBSTACLES`).
    pub accepted_relaxed: u64,
    /// Rejections by [`Reject`] reason (index = `Reject as usize`).
    pub rejected: [u64; Reject::COUNT],
    /// Active plans that ran out of validity while being tracked.
    pub expired: u64,
    pub tracking_ticks: u64,
    /// Tracking ticks that applied the horizon's feedback gains.
    pub gains_ticks: u64,
    pub braking_ticks: u64,
    pub holding_ticks: u64,
    pub no_state_ticks: u64,
    pub saturated_ticks: u64,
}

impl Counters {
    pub fn rejected(&self, r: Reject) -> u64 {
        self.rejected[r as usize]
    }
    pub fn rejected_total(&self) -> u64 {
        self.rejected.iter().sum()
    }
}

/// One reference point of a plan.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct RefPoint {
    pub q: Joints,
    pub qd: Joints,
    pub qdd: Joints,
    pub tau: Joints,
    /// Segment k (t[k] ≤ s ≤ t[k+1]) and the fraction of it at s, for
    /// interpolating per-node data (gains) like τ.
    pub seg: usize,
    pub frac: f64,
}

/// The controller's output for one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Output {
    /// Saturated torque.
    pub tau: Joints,
    /// [`mode`] bits.
    pub mode: u32,
    /// Seq of the plan tracked (0: none).
    pub horizon_seq: u64,
}

/// Finds the segment k with t[k] ≤ s ≤ t[k+1] starting from `cursor`
/// (monotone in time, so amortised O(1)), and clamps s into the plan.
fn segment(h: &Horizon, s: f64, cursor: &mut usize) -> (usize, f64) {
    let m = h.nodes as usize;
    let s = s.clamp(h.t[0], h.t[m - 1]);
    let mut k = (*cursor).min(m - 2);
    while k > 0 && s < h.t[k] {
        k -= 1;
    }
    while k + 2 < m && s > h.t[k + 1] {
        k += 1;
    }
    *cursor = k;
    (k, s)
}

/// Interpolates a (validated) plan at `s` seconds after its `t0_ns`: cubic
/// Hermite on q with q̇ as slopes, linear on τ. Outside the node range the
/// end nodes are held.
pub fn interpolate(h: &Horizon, n: usize, s: f64, cursor: &mut usize) -> RefPoint {
    let (k, s) = segment(h, s, cursor);
    let (t0, t1) = (h.t[k], h.t[k + 1]);
    let dt = t1 - t0;
    let x = ((s - t0) / dt).clamp(0.0, 1.0);
    let [h00, h10, h01, h11] = hermite::basis(x);
    let [d00, d10, d01, d11] = hermite::basis_d1(x);
    let [s00, s10, s01, s11] = hermite::basis_d2(x);
    let mut r = RefPoint { seg: k, frac: x, ..RefPoint::default() };
    for i in 0..n {
        let (p0, p1) = (h.q[k][i], h.q[k + 1][i]);
        let (m0, m1) = (h.qd[k][i] * dt, h.qd[k + 1][i] * dt);
        r.q[i] = h00 * p0 + h10 * m0 + h01 * p1 + h11 * m1;
        r.qd[i] = (d00 * p0 + d10 * m0 + d01 * p1 + d11 * m1) / dt;
        r.qdd[i] = (s00 * p0 + s10 * m0 + s01 * p1 + s11 * m1) / (dt * dt);
        r.tau[i] = h.tau[k][i] + (h.tau[k + 1][i] - h.tau[k][i]) * x;
    }
    r
}

/// The controller: the active plan, the braking state and the counters.
pub struct Controller {
    arm: Arm,
    cfg: ControllerConfig,
    active: Box<Horizon>,
    has_active: bool,
    active_expires_ns: u64,
    cursor: usize,
    hold: Option<Joints>,
    seen_seq: u64,
    pub counters: Counters,
}

impl Controller {
    /// Allocates the plan slot; nothing allocates after this.
    pub fn new(arm: Arm, cfg: ControllerConfig) -> Controller {
        Controller {
            arm,
            cfg,
            active: Horizon::boxed_zeroed(),
            has_active: false,
            active_expires_ns: 0,
            cursor: 0,
            hold: None,
            seen_seq: 0,
            counters: Counters::default(),
        }
    }
    pub fn arm(&self) -> &Arm {
        &self.arm
    }
    pub fn config(&self) -> &ControllerConfig {
        &self.cfg
    }
    /// The active plan, if any.
    pub fn active(&self) -> Option<&Horizon> {
        self.has_active.then_some(&*self.active)
    }
    /// Seq of the newest horizon offered.
    pub fn seen_seq(&self) -> u64 {
        self.seen_seq
    }

    fn expiry_ns(&self, h: &Horizon) -> u64 {
        let valid =
            if h.valid_until_ns != 0 { h.valid_until_ns } else { h.t0_ns.saturating_add(self.cfg.default_validity_ns) };
        valid.min(h.end_ns())
    }

    /// Checks a horizon against the measured state (q, q̇) at `now_ns`.
    pub fn validate(&self, h: &Horizon, q: &Joints, qd: &Joints, now_ns: u64) -> Result<(), Reject> {
        let n = self.arm.n();
        if h.n as usize != n {
            return Err(Reject::WrongJoints);
        }
        let m = h.nodes as usize;
        if !(2..=MAX_NODES).contains(&m) {
            return Err(Reject::BadNodes);
        }
        let finite_rows =
            |a: &[[f64; MAX_JOINTS]; MAX_NODES]| a[..m].iter().all(|r| r[..n].iter().all(|x| x.is_finite()));
        if !h.t[..m].iter().all(|x| x.is_finite())
            || !finite_rows(&h.q)
            || !finite_rows(&h.qd)
            || !finite_rows(&h.tau)
            || !h.q0[..n].iter().chain(h.qd0[..n].iter()).all(|x| x.is_finite())
        {
            return Err(Reject::NonFinite);
        }
        if h.flags & horizon_messages::horizon_flags::HAS_GAINS != 0
            && !h.gains[..m].iter().all(|g| g[..2 * n * n].iter().all(|x| x.is_finite()))
        {
            return Err(Reject::NonFinite);
        }
        if h.t[..m].windows(2).any(|w| w[1].partial_cmp(&w[0]) != Some(core::cmp::Ordering::Greater)) {
            return Err(Reject::BadNodes);
        }
        let executable = if self.cfg.run_relaxed_plans {
            status::is_executable(h.status, h.flags)
        } else {
            status::is_success(h.status)
        };
        if !executable {
            return Err(Reject::Status);
        }
        if now_ns >= self.expiry_ns(h) {
            return Err(Reject::Stale);
        }
        let s = (now_ns as f64 - h.t0_ns as f64) * 1e-9;
        let mut cursor = 0;
        let r = interpolate(h, n, s, &mut cursor);
        for i in 0..n {
            if (r.q[i] - q[i]).abs() > self.cfg.max_q_error || (r.qd[i] - qd[i]).abs() > self.cfg.max_qd_error {
                return Err(Reject::FarState);
            }
        }
        Ok(())
    }

    /// Offers a newly received horizon: validates it against the measured
    /// state and, if valid, copies it into the active slot.
    pub fn offer(&mut self, h: &Horizon, q: &Joints, qd: &Joints, now_ns: u64) -> Result<(), Reject> {
        self.counters.offered += 1;
        self.seen_seq = h.header.seq;
        match self.validate(h, q, qd, now_ns) {
            Ok(()) => {
                // Only the used rows (and the gains only when present): a few
                // KiB for a 16-node plan rather than the whole ~150 KiB message.
                self.active.copy_used_from(h);
                self.active_expires_ns = self.expiry_ns(h);
                self.has_active = true;
                self.cursor = 0;
                self.hold = None;
                self.counters.accepted += 1;
                if h.status == status::SOLVED_ELASTIC {
                    self.counters.accepted_relaxed += 1;
                }
                Ok(())
            }
            Err(r) => {
                self.counters.rejected[r as usize] += 1;
                Err(r)
            }
        }
    }

    /// Drops the active plan (e.g. on operator request).
    pub fn drop_plan(&mut self) {
        self.has_active = false;
    }

    /// One control tick on the measured state at `now_ns`.
    pub fn tick(&mut self, q: &Joints, qd: &Joints, now_ns: u64) -> Output {
        self.counters.ticks += 1;
        let n = self.arm.n();
        if !q.as_slice()[..n].iter().chain(qd.as_slice()[..n].iter()).all(|x| x.is_finite()) {
            self.counters.no_state_ticks += 1;
            return Output { tau: Joints::zeros(), mode: mode::NO_STATE, horizon_seq: 0 };
        }
        if self.has_active && now_ns >= self.active_expires_ns {
            self.has_active = false;
            self.counters.expired += 1;
        }
        let (raw, mut mode_bits, seq) = if self.has_active {
            self.counters.tracking_ticks += 1;
            let s = (now_ns as f64 - self.active.t0_ns as f64) * 1e-9;
            let r = interpolate(&self.active, n, s, &mut self.cursor);
            let (tau, law_bits) = if self.uses_gains() {
                self.counters.gains_ticks += 1;
                (self.track_gains(&r, q, qd), mode::GAINS)
            } else {
                let (tau, limited) = self.track(&r, q, qd);
                let law = if self.cfg.law == Law::Workspace { mode::WORKSPACE } else { 0 };
                (tau, if limited { law | mode::SATURATED } else { law })
            };
            (tau, mode::TRACKING | law_bits, self.active.header.seq)
        } else {
            let (tau, m) = self.brake_or_hold(q, qd);
            (tau, m, 0)
        };
        let tau = self.arm.saturate(&raw);
        // (The brake may already have put joints at their limits itself.)
        if mode_bits & mode::SATURATED != 0 || (0..n).any(|i| tau[i] != raw[i]) {
            mode_bits |= mode::SATURATED;
            self.counters.saturated_ticks += 1;
        }
        Output { tau, mode: mode_bits, horizon_seq: seq }
    }

    /// Output when no fresh measured state exists: gravity compensation at
    /// the last known position (`None`: zero torque).
    pub fn no_state(&mut self, last_q: Option<&Joints>) -> Output {
        self.counters.ticks += 1;
        self.counters.no_state_ticks += 1;
        let tau = match last_q {
            Some(q) if q.iter().all(|x| x.is_finite()) => self.arm.saturate(&self.arm.gravity_torque(q)),
            _ => Joints::zeros(),
        };
        Output { tau, mode: mode::NO_STATE, horizon_seq: 0 }
    }

    fn reference_acceleration(&self, r: &RefPoint) -> Joints {
        if self.cfg.plan_acceleration && self.active.flags & horizon_messages::horizon_flags::HAS_TORQUE != 0 {
            let a = self.arm.forward_dynamics(&r.q, &r.qd, &r.tau);
            if a.iter().all(|x| x.is_finite()) {
                return a;
            }
        }
        r.qdd
    }

    /// Whether the active plan is tracked with its own gains.
    fn uses_gains(&self) -> bool {
        use horizon_messages::horizon_flags::{HAS_GAINS, HAS_TORQUE};
        self.cfg.law == Law::PlannedGains && self.active.flags & HAS_GAINS != 0 && self.active.flags & HAS_TORQUE != 0
    }

    /// τ = τ_plan(s) + K(s)·[q_ref − q; q̇_ref − q̇], K linear between nodes.
    fn track_gains(&self, r: &RefPoint, q: &Joints, qd: &Joints) -> Joints {
        let n = self.arm.n();
        let h = &*self.active;
        let (k, x) = (r.seg, r.frac);
        let k1 = (k + 1).min((h.nodes as usize).saturating_sub(1));
        let mut tau = r.tau;
        for row in 0..n {
            let mut acc = 0.0;
            for c in 0..2 * n {
                let g = h.gain(k, n, row, c) * (1.0 - x) + h.gain(k1, n, row, c) * x;
                let e = if c < n { r.q[c] - q[c] } else { r.qd[c - n] - qd[c - n] };
                acc += g * e;
            }
            tau[row] += acc;
        }
        tau
    }

    /// The computed-torque law's torque, and whether it was beyond the limits.
    fn track(&self, r: &RefPoint, q: &Joints, qd: &Joints) -> (Joints, bool) {
        let n = self.arm.n();
        let mut e = Joints::zeros();
        for i in 0..n {
            e[i] = self.cfg.kp * (r.q[i] - q[i]) + self.cfg.kd * (r.qd[i] - qd[i]);
        }
        let qdd_ref = self.reference_acceleration(r);
        let m = self.arm.mass_matrix(q);
        let b = self.arm.bias(q, qd);
        let qdd_cmd = match self.cfg.law {
            // PlannedGains reaches here only for a horizon without gains.
            Law::Joint | Law::PlannedGains => qdd_ref + e,
            Law::Workspace => {
                let j = self.arm.tip_jacobian(q);
                let jd = self.arm.tip_jacobian_dot(q, qd);
                let jr = self.arm.tip_jacobian(&r.q);
                let jrd = self.arm.tip_jacobian_dot(&r.q, &r.qd);
                let x = self.arm.tip(q);
                let xd: Point = j * qd;
                let x_ref = self.arm.tip(&r.q);
                let xd_ref: Point = jr * r.qd;
                let xdd_ref: Point = jr * qdd_ref + jrd * r.qd;
                let a = xdd_ref + (xd_ref - xd) * self.cfg.kd_x + (x_ref - x) * self.cfg.kp_x;
                // J⁺ = Jᵀ (J Jᵀ + λ² I)⁻¹ with a closed-form 2×2 inverse.
                let jjt = j * j.transpose();
                let l2 = self.cfg.damping * self.cfg.damping;
                let (a11, a12, a22) = (jjt[(0, 0)] + l2, jjt[(0, 1)], jjt[(1, 1)] + l2);
                let det = a11 * a22 - a12 * a12;
                let inv = nalgebra_2x2(a22 / det, -a12 / det, a11 / det);
                let jpinv = j.transpose() * inv; // MAX×2
                let task = jpinv * (a - jd * qd);
                let mut null = JointMatrix::identity() - jpinv * j;
                for i in n..MAX_JOINTS {
                    null[(i, i)] = 0.0;
                }
                task + null * e
            }
        };
        // Beyond the limits, the nearest feasible acceleration in the
        // kinetic-energy metric, not a joint-by-joint clip: the clip drops
        // the coupling torques the unsaturated joints rely on, and a long
        // arm under gravity whipped its light outer links past 100 rad/s
        // (a 6-link random case of crates/sim's suite).
        self.feasible_torque(&m, &b, &qdd_cmd)
    }

    fn brake_or_hold(&mut self, q: &Joints, qd: &Joints) -> (Joints, u32) {
        let n = self.arm.n();
        let m = self.arm.mass_matrix(q);
        let b = self.arm.bias(q, qd);
        if self.hold.is_none() && (0..n).all(|i| qd[i].abs() < self.cfg.rest_speed) {
            self.hold = Some(*q);
        }
        match self.hold {
            Some(q_hold) => {
                self.counters.holding_ticks += 1;
                let mut a = Joints::zeros();
                for i in 0..n {
                    a[i] = self.cfg.hold_kp * (q_hold[i] - q[i]) - self.cfg.hold_kd * qd[i];
                }
                (m * a + b, mode::HOLDING)
            }
            None => {
                self.counters.braking_ticks += 1;
                let (tau, limited) = self.feasible_torque(&m, &b, &(qd * -self.cfg.brake_rate));
                (tau, if limited { mode::BRAKING | mode::SATURATED } else { mode::BRAKING })
            }
        }
    }

    /// The torque within the limits whose acceleration is nearest to `qdd`
    /// in the arm's kinetic-energy metric: τ minimising
    /// ‖q̈(τ) − q̈*‖²_M = (τ − τ*)ᵀ M⁻¹ (τ − τ*), τ* = M q̈* + b, over the
    /// torque box. τ* itself when it is within the limits. Otherwise the
    /// joints at a limit apply it and every other joint still gets exactly
    /// its q̈*_i, the coupling of the limited ones accounted for (a small
    /// active-set loop). Clipping τ* joint by joint instead (the Euclidean
    /// projection) drops the coupling torques the others relied on: a braking
    /// arm in a vertical plane whose shoulder saturates then folds and speeds
    /// up (from 2 rad/s to 12 rad/s on a 6-link arm, tests/gravity_hold.rs).
    /// Stack only; `tick` saturates the result anyway. Also says whether τ*
    /// was beyond the limits.
    fn feasible_torque(&self, m: &JointMatrix, b: &Joints, qdd: &Joints) -> (Joints, bool) {
        let n = self.arm.n();
        let (lo, hi) = self.arm.torque_limits();
        let target = m * qdd + b;
        // Which joints sit at a limit: 0 free, +1 at hi, −1 at lo.
        let mut at = [0i8; MAX_JOINTS];
        for i in 0..n {
            at[i] = if target[i] > hi[i] {
                1
            } else if target[i] < lo[i] {
                -1
            } else {
                0
            };
        }
        if at[..n].iter().all(|&a| a == 0) {
            return (target, false);
        }
        let mut tau = target;
        for _ in 0..4 * n {
            // Limited joints A apply their limit, free joints F get q̈*:
            // M_AA q̈_A = τ_A − b_A − M_AF q̈*_F, then τ_F = b_F + M_F· q̈.
            let mut acc = *qdd;
            let mut maa = JointMatrix::identity();
            let mut rhs = Joints::zeros();
            for i in (0..n).filter(|&i| at[i] != 0) {
                rhs[i] = if at[i] > 0 { hi[i] } else { lo[i] } - b[i];
                for j in 0..n {
                    if at[j] != 0 {
                        maa[(i, j)] = m[(i, j)];
                    } else {
                        rhs[i] -= m[(i, j)] * qdd[j];
                    }
                }
            }
            let Some(ch) = maa.cholesky() else { break };
            let qa = ch.solve(&rhs);
            for i in (0..n).filter(|&i| at[i] != 0) {
                acc[i] = qa[i];
            }
            let t = m * acc + b;
            for i in 0..n {
                tau[i] = if at[i] > 0 {
                    hi[i]
                } else if at[i] < 0 {
                    lo[i]
                } else {
                    t[i]
                };
            }
            // A free joint beyond its limit joins A; else a limited joint
            // whose acceleration error says it would rather move off its
            // limit (the KKT sign) leaves A; else done.
            let mut changed = false;
            for i in 0..n {
                if at[i] == 0 && (tau[i] > hi[i] || tau[i] < lo[i]) {
                    at[i] = if tau[i] > hi[i] { 1 } else { -1 };
                    changed = true;
                }
            }
            if !changed {
                let mut worst = (0.0, n);
                for i in (0..n).filter(|&i| at[i] != 0) {
                    let wrong = f64::from(at[i]) * (acc[i] - qdd[i]);
                    if wrong > worst.0 + 1e-9 {
                        worst = (wrong, i);
                    }
                }
                if worst.1 == n {
                    break;
                }
                at[worst.1] = 0;
            }
        }
        (tau, true)
    }
}

fn nalgebra_2x2(a11: f64, a12: f64, a22: f64) -> nalgebra::Matrix2<f64> {
    nalgebra::Matrix2::new(a11, a12, a12, a22)
}

/// Builders of hand-made horizons (tests, tools and the seam for the planner
/// service: it fills a loaned [`Horizon`] the same way).
pub mod plan {
    use super::*;
    use horizon_messages::{horizon_flags, Header};

    /// Fills `h` with a window of a smooth rest-to-rest joint move from
    /// `from` to `to` (quintic in time, `duration` s, starting at monotonic
    /// `move_t0_ns`, held at `to` afterwards): `nodes` nodes over
    /// [`offset`, `offset + span`] s of the move; the horizon's `t0_ns` is
    /// `move_t0_ns + offset`. Torques from the arm's inverse dynamics.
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use horizon_arm::{ArmState, Integrator};

    pub fn two_link() -> Arm {
        Arm::thesis_two_link(0.0)
    }

    const S: u64 = 1_000_000_000;

    #[test]
    fn hermite_reproduces_a_cubic() {
        // q(t) = t³ on nodes; Hermite with exact slopes is exact for cubics.
        let mut h = Horizon::boxed_zeroed();
        h.n = 1;
        h.nodes = 5;
        for k in 0..5 {
            let t = 0.1 * k as f64;
            h.t[k] = t;
            h.q[k][0] = t * t * t;
            h.qd[k][0] = 3.0 * t * t;
            h.tau[k][0] = k as f64;
        }
        let mut c = 0;
        for s in [0.0, 0.05, 0.13, 0.27, 0.4] {
            let r = interpolate(&h, 1, s, &mut c);
            assert!((r.q[0] - s * s * s).abs() < 1e-12, "{s}");
            assert!((r.qd[0] - 3.0 * s * s).abs() < 1e-12);
            assert!((r.qdd[0] - 6.0 * s).abs() < 1e-9);
        }
        let r = interpolate(&h, 1, 0.15, &mut c);
        assert!((r.tau[0] - 1.5).abs() < 1e-12, "linear torque");
        // The cursor also works backwards.
        let r = interpolate(&h, 1, 0.01, &mut c);
        assert!((r.q[0] - 1e-6).abs() < 1e-12);
    }

    fn valid_plan(arm: &Arm, seq: u64, t0: u64, from: &Joints, to: &Joints) -> Box<Horizon> {
        let mut h = Horizon::boxed_zeroed();
        plan::fill_move(&mut h, arm, seq, t0, 0.0, from, to, 1.0, 1.2, 32);
        h
    }

    /// Arm, controller, measured (q, q̇), a goal and "now" for the offer tests.
    fn offer_fixture() -> (Arm, Controller, Joints, Joints, Joints, u64) {
        let arm = two_link();
        let c = Controller::new(arm.clone(), ControllerConfig::default());
        let q = Joints::from_column_slice(&[0.0, 1.0, 0., 0., 0., 0., 0., 0.]);
        let goal = Joints::from_column_slice(&[0.5, 0.5, 0., 0., 0., 0., 0., 0.]);
        (arm, c, q, Joints::zeros(), goal, 100 * S)
    }

    #[test]
    fn rejects_each_reason_and_counts() {
        let (arm, mut c, q, qd, goal, now) = offer_fixture();

        let mut h = valid_plan(&arm, 1, now, &q, &goal);
        h.status = status::MAX_ITERATIONS;
        assert_eq!(c.offer(&h, &q, &qd, now), Err(Reject::Status));

        let h = valid_plan(&arm, 2, now - S, &q, &goal); // validity 0.3 s: stale
        assert_eq!(c.offer(&h, &q, &qd, now), Err(Reject::Stale));

        let mut h = valid_plan(&arm, 3, now, &q, &goal);
        h.valid_until_ns = now - 1;
        assert_eq!(c.offer(&h, &q, &qd, now), Err(Reject::Stale));

        let far = Joints::from_column_slice(&[0.4, 1.0, 0., 0., 0., 0., 0., 0.]);
        let h = valid_plan(&arm, 4, now, &far, &goal);
        assert_eq!(c.offer(&h, &q, &qd, now), Err(Reject::FarState));

        let mut h = valid_plan(&arm, 5, now, &q, &goal);
        h.qd[3][1] = f64::NAN;
        assert_eq!(c.offer(&h, &q, &qd, now), Err(Reject::NonFinite));

        let mut h = valid_plan(&arm, 6, now, &q, &goal);
        h.nodes = 1;
        assert_eq!(c.offer(&h, &q, &qd, now), Err(Reject::BadNodes));
        h.nodes = 32;
        h.t[5] = h.t[4];
        assert_eq!(c.offer(&h, &q, &qd, now), Err(Reject::BadNodes));

        let mut h = valid_plan(&arm, 7, now, &q, &goal);
        h.n = 3;
        assert_eq!(c.offer(&h, &q, &qd, now), Err(Reject::WrongJoints));

        let zero = Horizon::boxed_zeroed();
        assert!(c.offer(&zero, &q, &qd, now).is_err(), "a zeroed horizon is never executed");

        assert!(c.active().is_none());
        let out = c.tick(&q, &qd, now);
        assert_ne!(out.mode & (mode::BRAKING | mode::HOLDING), 0);
        assert_eq!(out.horizon_seq, 0);

        let h = valid_plan(&arm, 8, now, &q, &goal);
        assert_eq!(c.offer(&h, &q, &qd, now), Ok(()));
        let out = c.tick(&q, &qd, now + 1_000_000);
        assert_ne!(out.mode & mode::TRACKING, 0);
        assert_eq!(out.horizon_seq, 8);

        let k = c.counters;
        assert_eq!(k.rejected(Reject::Status), 1);
        assert_eq!(k.rejected(Reject::Stale), 2);
        assert_eq!(k.rejected(Reject::FarState), 1);
        assert_eq!(k.rejected(Reject::NonFinite), 1);
        assert_eq!(k.rejected(Reject::BadNodes), 2); // nodes = 1, equal times
        assert_eq!(k.rejected(Reject::WrongJoints), 2); // n = 3, zeroed (n = 0)
        assert_eq!(k.accepted, 1);
        assert_eq!(k.offered, 10);
    }

    /// A least-violating (`SOLVED_ELASTIC`) plan runs only when the planner
    /// marked it clear of the obstacles themselves; other failed statuses
    /// never run, whatever their flags.
    #[test]
    fn relaxed_plans_run_only_when_clear_of_obstacles() {
        use horizon_messages::horizon_flags::CLEAR_OF_OBSTACLES;
        let (arm, mut c, q, qd, goal, now) = offer_fixture();

        let mut h = valid_plan(&arm, 1, now, &q, &goal);
        h.status = status::SOLVED_ELASTIC;
        h.flags &= !CLEAR_OF_OBSTACLES;
        assert_eq!(c.offer(&h, &q, &qd, now), Err(Reject::Status));
        let mut h = valid_plan(&arm, 2, now, &q, &goal);
        h.status = status::INFEASIBLE;
        h.flags |= CLEAR_OF_OBSTACLES;
        assert_eq!(c.offer(&h, &q, &qd, now), Err(Reject::Status));
        assert!(c.active().is_none());

        let mut h = valid_plan(&arm, 3, now, &q, &goal);
        h.status = status::SOLVED_ELASTIC;
        h.flags |= CLEAR_OF_OBSTACLES;
        assert_eq!(c.offer(&h, &q, &qd, now), Ok(()));
        let out = c.tick(&q, &qd, now + 1_000_000);
        assert_ne!(out.mode & mode::TRACKING, 0);
        assert_eq!(out.horizon_seq, 3);
        let k = c.counters;
        assert_eq!((k.rejected(Reject::Status), k.accepted, k.accepted_relaxed), (2, 1, 1));

        // The strict rule: only plans solved as posed.
        let mut strict =
            Controller::new(arm.clone(), ControllerConfig { run_relaxed_plans: false, ..ControllerConfig::default() });
        assert_eq!(strict.offer(&h, &q, &qd, now), Err(Reject::Status));
        assert!(strict.active().is_none());
    }

    /// Simulates the loop on simulated time: plant (RK4) + controller.
    fn simulate(
        c: &mut Controller,
        s: &mut ArmState,
        t0: u64,
        ticks: u64,
        mut each: impl FnMut(&mut Controller, &ArmState, u64),
    ) -> (f64, u32) {
        let arm = c.arm().clone();
        let integ = Integrator::new(4);
        let mut max_tau_ratio: f64 = 0.0;
        let mut modes = 0;
        for k in 0..ticks {
            let now = t0 + k * 1_000_000;
            each(c, s, now);
            let out = c.tick(&s.q, &s.qd, now);
            modes |= out.mode;
            for i in 0..arm.n() {
                max_tau_ratio = max_tau_ratio.max(out.tau[i].abs() / arm.link(i).tau.hi);
            }
            *s = integ.step(&arm, s, &out.tau, 1e-3);
        }
        (max_tau_ratio, modes)
    }

    #[test]
    fn tracks_a_valid_plan_in_both_laws() {
        for law in [Law::Joint, Law::Workspace] {
            let arm = two_link();
            let mut c = Controller::new(arm.clone(), ControllerConfig { law, ..Default::default() });
            let from = Joints::from_column_slice(&[0.0, std::f64::consts::FRAC_PI_3, 0., 0., 0., 0., 0., 0.]);
            let to = Joints::from_column_slice(&[0.785, 0.785, 0., 0., 0., 0., 0., 0.]);
            let t0 = 10 * S;
            let mut s = ArmState::new(from, Joints::zeros());
            // A "planner" republishes a 0.6 s window of one move every 100 ms.
            let mut seq = 0;
            let mut h = Horizon::boxed_zeroed();
            let (ratio, modes) = simulate(&mut c, &mut s, t0, 2500, |c, st, now| {
                if (now - t0).is_multiple_of(100 * 1_000_000) {
                    seq += 1;
                    let offset = (now - t0) as f64 * 1e-9;
                    plan::fill_move(&mut h, c.arm(), seq, t0, offset, &from, &to, 1.5, 0.6, 16);
                    assert_eq!(c.offer(&h, &st.q, &st.qd, now), Ok(()));
                }
            });
            assert!(ratio <= 1.0 + 1e-12);
            assert_ne!(modes & mode::TRACKING, 0);
            assert!((s.q - to).amax() < 0.02, "{law:?}: reached {:?}", &s.q.as_slice()[..2]);
            assert!(c.counters.accepted >= 20, "{:?}", c.counters);
        }
    }

    /// A 3-node hold plan with hand-made gains: q_ref is exactly the nodes'
    /// q (q̇ = 0), τ_plan and K are linear between nodes.
    fn gains_plan(now: u64, flags: u32) -> Box<Horizon> {
        use horizon_messages::horizon_flags::{HAS_GAINS, HAS_TORQUE};
        let mut h = Horizon::boxed_zeroed();
        h.header.seq = 5;
        h.n = 2;
        h.nodes = 3;
        h.status = status::SOLVED;
        h.flags = flags & (HAS_GAINS | HAS_TORQUE);
        h.t0_ns = now;
        let k0 = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0];
        for k in 0..3 {
            h.t[k] = 0.1 * k as f64;
            h.q[k][0] = 0.1;
            h.q[k][1] = 0.5;
            h.tau[k][0] = 1.0 + k as f64;
            h.tau[k][1] = -0.5 * k as f64;
            for (c, g) in k0.iter().enumerate() {
                h.gains[k][c] = g * (1.0 + k as f64); // K_k = (k + 1) K_0
            }
        }
        h.q0[0] = 0.1;
        h.q0[1] = 0.5;
        h
    }

    #[test]
    fn planned_gains_law_applies_the_horizon_gains_exactly() {
        use horizon_messages::horizon_flags::{HAS_GAINS, HAS_TORQUE};
        let arm = two_link();
        let now = 50 * S;
        let mut c = Controller::new(arm.clone(), ControllerConfig { law: Law::PlannedGains, ..Default::default() });
        let h = gains_plan(now, HAS_GAINS | HAS_TORQUE);
        let q = Joints::from_column_slice(&[0.08, 0.52, 0., 0., 0., 0., 0., 0.]);
        let qd = Joints::from_column_slice(&[0.1, -0.2, 0., 0., 0., 0., 0., 0.]);
        assert_eq!(c.offer(&h, &q, &qd, now), Ok(()));
        // Halfway through segment 0: K = 1.5 K_0, τ_plan = (1.5, −0.25);
        // e = (0.02, −0.02, −0.1, 0.2): K_0 e = (0.48, 0.88).
        let out = c.tick(&q, &qd, now + 50_000_000);
        assert_eq!(out.mode, mode::TRACKING | mode::GAINS);
        assert_eq!(out.horizon_seq, 5);
        assert!((out.tau[0] - (1.5 + 1.5 * 0.48)).abs() < 1e-9, "{}", out.tau[0]);
        assert!((out.tau[1] - (-0.25 + 1.5 * 0.88)).abs() < 1e-9, "{}", out.tau[1]);
        // At node 1 exactly: K = 2 K_0, τ_plan = (2, −0.5).
        let out = c.tick(&q, &qd, now + 100_000_000);
        assert!((out.tau[0] - (2.0 + 2.0 * 0.48)).abs() < 1e-9, "{}", out.tau[0]);
        assert!((out.tau[1] - (-0.5 + 2.0 * 0.88)).abs() < 1e-9, "{}", out.tau[1]);
        // Saturation still applies: a large error saturates joint 2 at 6 N m.
        let far = Joints::from_column_slice(&[0.0, 0.4, 0., 0., 0., 0., 0., 0.]);
        let out = c.tick(&far, &Joints::from_column_slice(&[-1.0, -1.0, 0., 0., 0., 0., 0., 0.]), now + 100_000_000);
        assert_eq!(out.tau[1], 6.0);
        assert_ne!(out.mode & mode::SATURATED, 0);

        // Without gains the same horizon is tracked by the joint PD law.
        let mut pd = Controller::new(arm.clone(), ControllerConfig { law: Law::Joint, ..Default::default() });
        let mut fb = Controller::new(arm.clone(), ControllerConfig { law: Law::PlannedGains, ..Default::default() });
        let h = gains_plan(now, HAS_TORQUE);
        assert_eq!(pd.offer(&h, &q, &qd, now), Ok(()));
        assert_eq!(fb.offer(&h, &q, &qd, now), Ok(()));
        let (a, b) = (pd.tick(&q, &qd, now + 50_000_000), fb.tick(&q, &qd, now + 50_000_000));
        assert_eq!(a, b);
        assert_eq!(b.mode & mode::GAINS, 0);

        // Non-finite gains are rejected (only when flagged).
        let mut h = gains_plan(now, HAS_GAINS | HAS_TORQUE);
        h.gains[2][7] = f64::NAN;
        assert_eq!(fb.offer(&h, &q, &qd, now), Err(Reject::NonFinite));
        h.flags = HAS_TORQUE;
        assert_eq!(fb.offer(&h, &q, &qd, now), Ok(()));
    }

    #[test]
    fn brakes_to_rest_within_limits_then_holds() {
        let arm = two_link();
        let mut c = Controller::new(arm.clone(), ControllerConfig::default());
        let q = Joints::from_column_slice(&[0.0, 1.0, 0., 0., 0., 0., 0., 0.]);
        let qd = Joints::from_column_slice(&[3.0, -4.0, 0., 0., 0., 0., 0., 0.]);
        let mut s = ArmState::new(q, qd);
        let (ratio, modes) = simulate(&mut c, &mut s, S, 3000, |_, _, _| {});
        assert!(ratio <= 1.0 + 1e-12, "within limits");
        assert_ne!(modes & mode::BRAKING, 0);
        assert_ne!(modes & mode::HOLDING, 0);
        assert!(s.qd.amax() < 1e-3, "at rest: {:?}", s.qd);
        assert!(c.counters.holding_ticks > 1000);
    }

    #[test]
    fn expired_plan_falls_back_to_braking() {
        let arm = two_link();
        let mut c = Controller::new(arm.clone(), ControllerConfig::default());
        let from = Joints::from_column_slice(&[0.0, 1.0, 0., 0., 0., 0., 0., 0.]);
        let to = Joints::from_column_slice(&[1.0, 0.5, 0., 0., 0., 0., 0., 0.]);
        let t0 = 5 * S;
        let h = valid_plan(&arm, 1, t0, &from, &to);
        let mut s = ArmState::new(from, Joints::zeros());
        assert!(c.offer(&h, &s.q, &s.qd, t0).is_ok());
        let (ratio, modes) = simulate(&mut c, &mut s, t0, 2000, |_, _, _| {});
        assert!(ratio <= 1.0 + 1e-12);
        assert_eq!(c.counters.expired, 1);
        assert_ne!(modes & mode::TRACKING, 0);
        assert_ne!(modes & mode::HOLDING, 0);
        assert!(s.qd.amax() < 1e-2);
        // The arm stopped somewhere between start and goal, not beyond.
        assert!(s.q[0] > 0.0 && s.q[0] < 1.0);
    }

    #[test]
    fn output_never_exceeds_limits_whatever_arrives() {
        let arm = two_link();
        let mut c = Controller::new(arm.clone(), ControllerConfig { kp: 1e6, kd: 1e4, ..Default::default() });
        let q = Joints::from_column_slice(&[0.0, 1.0, 0., 0., 0., 0., 0., 0.]);
        let mut h = valid_plan(&arm, 1, S, &q, &q);
        for k in 0..32 {
            h.qd[k][0] = 1.0; // inconsistent but finite
            h.tau[k][1] = 1e9;
        }
        h.qd[0][0] = 0.0;
        assert!(c.offer(&h, &q, &Joints::zeros(), S).is_ok());
        let out = c.tick(&(q * 1.01), &Joints::from_element(0.5), S + 100_000_000);
        for i in 0..2 {
            assert!(out.tau[i].abs() <= arm.link(i).tau.hi);
        }
        assert_ne!(out.mode & mode::SATURATED, 0);
        let out = c.tick(&Joints::from_element(f64::NAN), &Joints::zeros(), S + 2);
        assert_eq!(out.tau, Joints::zeros());
    }
}
