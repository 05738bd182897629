//! # horizon-plant-model — the simulated arm
//!
//! [`Plant`] integrates M(q)q̈ + C(q,q̇)q̇ + g(q) = τ with classic RK4
//! (`horizon_arm::Integrator`, one RK4 step per substep), applying the newest
//! torque command as a zero-order hold. The service (`services/plant`) calls
//! [`Plant::step`] once per 1 kHz tick with the command if it is fresh, or
//! `None` if the newest command is older than the timeout (5 ms in the
//! service), comes from a controller without a fresh state (marked
//! `mode::NO_STATE`: it cannot be a control law's answer), or there is none yet.
//!
//! Without a fresh command the plant does what a drive with a command
//! watchdog and a holding brake does, never replaying an old command: it
//! brakes with its motors (a computed-torque brake q̈ = −rate·q̇ at
//! [`PlantConfig::brake_rate`], within the limits in the kinetic-energy
//! metric; where that would put energy in, gravity held and each joint
//! damped at rate·Mᵢᵢ instead: dissipative whatever saturates), and its
//! holding brake locks the joints (q̇ = 0, q held) once every |q̇| is below
//! [`PlantConfig::brake_rest_speed`], or at the latest
//! [`PlantConfig::brake_max_s`] after braking began: an arm whose controller
//! is lost is at rest within that time. The lock holds against gravity until
//! a fresh command releases it (a drive starts locked, so an arm under
//! gravity does not sag before its controller's first command). A command
//! with a non-finite torque or for another joint count is not applied
//! (counted in `rejected_commands`; the plant brakes instead).
//!
//! Every torque is saturated to the arm's limits here as well (the plant is
//! the last line of defence); a command that arrived outside the limits is
//! counted (`over_limit_commands`), which the tests use to check the
//! controller.
//!
//! After every substep the plant computes the *true* clearance of the
//! executed motion against the *true* obstacles — the experiment's
//! [`ObstacleScript`] evaluated at the same run time, or with an external
//! world the newest set observed on `world/obstacles` ([`world`],
//! [`Plant::observe_world`]) — and counts collision
//! samples (clearance < 0), collision events (entries into collision) and the
//! minimum clearance. The executed trajectory is recorded into a buffer
//! preallocated for the whole run and written as CSV at exit.
//!
//! Nothing in [`Plant::step`] allocates.
//!
//! [`PlantLoop`] (module `tick`) is the service's tick without the
//! transport: freshness of the held command, the `poll` and `legacy`
//! schedules' steps, and the joint state to publish.
#![warn(missing_docs)]

pub mod recording;
mod tick;
pub mod world;

pub use recording::TrajectoryWriter;
pub use tick::PlantLoop;
pub use world::{Observed, TrueWorld};

use std::io::Write;
use std::path::Path;

use horizon_arm::{Arm, ArmState, Integrator, Joints, Obstacle};
use horizon_messages::{ObstacleSet, MAX_OBSTACLES};
use horizon_world::ObstacleScript;

/// Plant settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantConfig {
    /// Step (s): the tick period.
    pub dt: f64,
    /// RK4 substeps per step (clearance is checked after each).
    pub substeps: usize,
    /// Rows of trajectory to preallocate when it is kept in memory (further
    /// rows are counted, not kept); a streamed trajectory ([`Plant::stream_to`])
    /// needs none.
    pub record_capacity: usize,
    /// Record every k-th step.
    pub record_every: usize,
    /// Motor braking without a fresh command: joint i damped at rate·Mᵢᵢ (1/s).
    pub brake_rate: f64,
    /// Joint speed below which the holding brake locks (rad/s).
    pub brake_rest_speed: f64,
    /// Longest motor braking before the holding brake locks anyway (s).
    pub brake_max_s: f64,
}

/// Default [`PlantConfig::brake_rate`] (1/s): from 3 rad/s to rest in about 0.4 s.
pub const BRAKE_RATE: f64 = 10.0;
/// Default [`PlantConfig::brake_rest_speed`] (rad/s).
pub const BRAKE_REST_SPEED: f64 = 0.05;
/// Default [`PlantConfig::brake_max_s`] (s): the promised bound from the
/// loss of commands to an arm at rest.
pub const BRAKE_MAX_S: f64 = 1.0;

impl Default for PlantConfig {
    fn default() -> Self {
        PlantConfig {
            dt: 1e-3,
            substeps: 4,
            record_capacity: 60_000,
            record_every: 1,
            brake_rate: BRAKE_RATE,
            brake_rest_speed: BRAKE_REST_SPEED,
            brake_max_s: BRAKE_MAX_S,
        }
    }
}

/// One recorded row of the executed trajectory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Row {
    /// Run time (s).
    pub t: f64,
    /// Joint angles (rad).
    pub q: Joints,
    /// Joint speeds (rad/s).
    pub qd: Joints,
    /// The torque applied over the step that ended at `t` (N·m).
    pub tau: Joints,
    /// True clearance to the obstacles at `t` (m).
    pub clearance: f64,
}

/// The plant's counters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantStats {
    /// Steps integrated.
    pub steps: u64,
    /// Steps run with a fresh command.
    pub commanded_steps: u64,
    /// Steps run without a fresh command (braking or locked).
    pub zero_torque_steps: u64,
    /// Of those, steps of motor braking.
    pub brake_steps: u64,
    /// Of those, steps with the holding brake locked after the first
    /// command (the lock before it is the drive's power-up state).
    pub locked_steps: u64,
    /// Times the holding brake locked.
    pub brake_locks: u64,
    /// Commands not applied: a non-finite torque.
    pub rejected_commands: u64,
    /// Commands that arrived with a torque outside the limits.
    pub over_limit_commands: u64,
    /// Substeps with clearance < 0.
    pub collision_samples: u64,
    /// Entries into collision.
    pub collisions: u64,
    /// Of those, entries with the holding brake locked: the arm could not
    /// move (no controller, or no state to control on) and an obstacle
    /// moved into it.
    pub collisions_at_rest: u64,
    /// Smallest true clearance seen (m).
    pub min_clearance: f64,
    /// When it was seen (s).
    pub min_clearance_t: f64,
    /// Largest |τ_i| / limit_i applied.
    pub max_torque_ratio: f64,
    /// Substeps with a joint outside its position or velocity limits.
    pub limit_violations: u64,
    /// Rows that did not fit the preallocated record.
    pub dropped_rows: u64,
    /// Non-finite state (the integration blew up): the plant stops moving.
    pub diverged: bool,
}

impl Default for PlantStats {
    fn default() -> Self {
        PlantStats {
            steps: 0,
            commanded_steps: 0,
            zero_torque_steps: 0,
            brake_steps: 0,
            locked_steps: 0,
            brake_locks: 0,
            rejected_commands: 0,
            over_limit_commands: 0,
            collision_samples: 0,
            collisions: 0,
            collisions_at_rest: 0,
            min_clearance: f64::INFINITY,
            min_clearance_t: 0.0,
            max_torque_ratio: 0.0,
            limit_violations: 0,
            dropped_rows: 0,
            diverged: false,
        }
    }
}

/// The simulated arm among scripted obstacles.
pub struct Plant {
    arm: Arm,
    world: TrueWorld,
    cfg: PlantConfig,
    rk4: Integrator,
    state: ArmState,
    t: f64,
    in_collision: bool,
    last_tau: Joints,
    last_clearance: f64,
    obstacles: [Obstacle; MAX_OBSTACLES],
    record: Vec<Row>,
    /// Where rows go instead of `record` when streaming ([`Plant::stream_to`]).
    stream: Option<rtrb::Producer<Row>>,
    /// The holding brake is locked (starts locked: a drive powers up braked).
    locked: bool,
    /// Run time motor braking began (`None`: not braking).
    braking_since: Option<f64>,
    /// The counters so far.
    pub stats: PlantStats,
}

impl Plant {
    /// A plant at run time 0 in `start`. Allocates the trajectory record.
    pub fn new(arm: Arm, script: ObstacleScript, start: ArmState, cfg: PlantConfig) -> Plant {
        let mut p = Plant {
            rk4: Integrator::new(1),
            record: Vec::with_capacity(cfg.record_capacity),
            arm,
            world: TrueWorld::Script(script),
            cfg,
            state: start,
            t: 0.0,
            in_collision: false,
            last_tau: Joints::zeros(),
            last_clearance: f64::INFINITY,
            obstacles: [Obstacle::point(0.0, 0.0); MAX_OBSTACLES],
            stream: None,
            locked: true,
            braking_since: None,
            stats: PlantStats::default(),
        };
        p.check_clearance();
        p.push_row();
        p
    }
    /// The simulated arm.
    pub fn arm(&self) -> &Arm {
        &self.arm
    }
    /// The state now (after the last step).
    pub fn state(&self) -> &ArmState {
        &self.state
    }
    /// Run time (s).
    pub fn time(&self) -> f64 {
        self.t
    }
    /// The torque applied over the last step.
    pub fn applied_torque(&self) -> &Joints {
        &self.last_tau
    }
    /// The settings it was built with.
    pub fn config(&self) -> &PlantConfig {
        &self.cfg
    }
    /// The recorded trajectory.
    pub fn record(&self) -> &[Row] {
        &self.record
    }
    /// Judges collisions against the obstacles observed on `world/obstacles`
    /// ([`Plant::observe`]) from now on, instead of the script: the set's
    /// world is an outside publisher. No obstacles until the first set.
    pub fn observe_world(&mut self) {
        self.world = TrueWorld::Observed(Box::default());
    }
    /// Takes an observed obstacle set (with [`Plant::observe_world`]; the
    /// newest sound one is the truth); returns whether it was taken (false:
    /// a lie, or a scripted world). No allocation.
    pub fn observe(&mut self, set: &ObstacleSet) -> bool {
        match &mut self.world {
            TrueWorld::Observed(w) => w.take(set),
            TrueWorld::Script(_) => false,
        }
    }
    /// Where the true obstacles come from.
    pub fn world(&self) -> &TrueWorld {
        &self.world
    }
    /// Clearance after the last substep.
    pub fn clearance(&self) -> f64 {
        self.last_clearance
    }

    fn check_clearance(&mut self) {
        let m = self.world.obstacles_at(self.t, &mut self.obstacles);
        let h = self.arm.clearance(&self.state.q, &self.obstacles[..m]).value;
        self.last_clearance = h;
        if h < self.stats.min_clearance {
            self.stats.min_clearance = h;
            self.stats.min_clearance_t = self.t;
        }
        if h < 0.0 {
            self.stats.collision_samples += 1;
            if !self.in_collision {
                self.stats.collisions += 1;
                if self.locked {
                    self.stats.collisions_at_rest += 1;
                }
            }
            self.in_collision = true;
        } else {
            self.in_collision = false;
        }
        let n = self.arm.n();
        if (0..n).any(|i| {
            let l = self.arm.link(i);
            !l.q.contains(self.state.q[i], 1e-9) || !l.qd.contains(self.state.qd[i], 1e-9)
        }) {
            self.stats.limit_violations += 1;
        }
    }

    fn push_row(&mut self) {
        if !self.stats.steps.is_multiple_of(self.cfg.record_every.max(1) as u64) {
            return;
        }
        let row =
            Row { t: self.t, q: self.state.q, qd: self.state.qd, tau: self.last_tau, clearance: self.last_clearance };
        let kept = match &mut self.stream {
            // Wait-free; a full queue (the writer far behind) drops the row, counted.
            Some(p) => p.push(row).is_ok(),
            None if self.record.len() < self.record.capacity() => {
                self.record.push(row);
                true
            }
            None => false,
        };
        if !kept {
            self.stats.dropped_rows += 1;
        }
    }

    /// Streams the trajectory into `producer` from now on (a
    /// [`TrajectoryWriter`]'s) instead of keeping it in memory; the rows
    /// recorded so far go first.
    pub fn stream_to(&mut self, mut producer: rtrb::Producer<Row>) {
        for r in self.record.drain(..) {
            if producer.push(r).is_err() {
                self.stats.dropped_rows += 1;
            }
        }
        self.stream = Some(producer);
    }

    /// Whether the trajectory is streamed ([`Plant::stream_to`]).
    pub fn is_streaming(&self) -> bool {
        self.stream.is_some()
    }

    /// Whether the holding brake is locked.
    pub fn brake_locked(&self) -> bool {
        self.locked
    }

    /// The drive's own braking torque. First choice: the computed-torque
    /// brake q̈ = −rate·q̇ (τ* = −rate·M q̇ + C q̇ + g), within the limits by
    /// the nearest acceleration in the kinetic-energy metric
    /// (`Arm::feasible_torque`, the controller's brake): every direction of
    /// motion decays at `rate`. It is taken only if it takes kinetic energy
    /// out (whose rate is q̇ᵀ(τ − g)); otherwise, and that is only when the
    /// limits bind, the damping brake τᵢ = sat(gᵢ(q) − rate·Mᵢᵢ(q)·q̇ᵢ),
    /// dissipative by construction: while gravity alone is within the
    /// limits, each saturated τᵢ − gᵢ keeps the sign of −q̇ᵢ. The damping
    /// brake alone is weak on a long chain: its slowest mode decays at
    /// rate·λ_min(M⁻¹ diag M), and a 6-link arm in a vertical plane whose
    /// controller went silent still crept at 0.2-0.3 rad/s for the whole
    /// second before the holding brake locked, into a static obstacle.
    fn brake_torque(&self) -> Joints {
        let (q, qd) = (&self.state.q, &self.state.qd);
        let m = self.arm.mass_matrix(q);
        let g = self.arm.gravity_torque(q);
        let b = self.arm.bias(q, qd);
        let (computed, _) = self.arm.feasible_torque(&m, &b, &(qd * -self.cfg.brake_rate));
        if qd.dot(&(computed - g)) <= 0.0 {
            return computed;
        }
        let n = self.arm.n();
        let mut tau = Joints::zeros();
        for i in 0..n {
            tau[i] = g[i] - self.cfg.brake_rate * m[(i, i)] * qd[i];
        }
        self.arm.saturate(&tau)
    }

    /// Advances by `dt` (normally `config().dt`; a multiple of it after
    /// skipped ticks) with `tau` held, or, for `None` (no fresh command),
    /// braking and then locked (see the crate docs).
    pub fn step(&mut self, tau: Option<&Joints>, dt: f64) -> &ArmState {
        let n = self.arm.n();
        let tau = match tau {
            Some(cmd) if (0..n).any(|i| !cmd[i].is_finite()) => {
                self.stats.rejected_commands += 1;
                None
            }
            t => t,
        };
        let applied = match tau {
            Some(cmd) => {
                self.stats.commanded_steps += 1;
                self.locked = false;
                self.braking_since = None;
                if (0..n).any(|i| !self.arm.link(i).tau.contains(cmd[i], 1e-9)) {
                    self.stats.over_limit_commands += 1;
                }
                self.arm.saturate(cmd)
            }
            None => {
                self.stats.zero_torque_steps += 1;
                if !self.locked {
                    let since = *self.braking_since.get_or_insert(self.t);
                    let at_rest = (0..n).all(|i| self.state.qd[i].abs() < self.cfg.brake_rest_speed);
                    if at_rest || self.t - since >= self.cfg.brake_max_s {
                        self.locked = true;
                        self.braking_since = None;
                        self.stats.brake_locks += 1;
                    }
                }
                if self.locked {
                    // The holding brake carries the load; the motors are off.
                    if self.stats.commanded_steps > 0 {
                        self.stats.locked_steps += 1;
                    }
                    self.state.qd = Joints::zeros();
                    self.last_tau = Joints::zeros();
                    let h = dt / self.cfg.substeps.max(1) as f64;
                    for _ in 0..self.cfg.substeps.max(1) {
                        self.t += h;
                        self.check_clearance();
                    }
                    self.stats.steps += 1;
                    self.push_row();
                    return &self.state;
                }
                self.stats.brake_steps += 1;
                self.brake_torque()
            }
        };
        for i in 0..n {
            let lim = self.arm.link(i).tau.lo.abs().max(self.arm.link(i).tau.hi.abs());
            if lim > 0.0 {
                self.stats.max_torque_ratio = self.stats.max_torque_ratio.max(applied[i].abs() / lim);
            }
        }
        self.last_tau = applied;
        let h = dt / self.cfg.substeps.max(1) as f64;
        for _ in 0..self.cfg.substeps.max(1) {
            if self.stats.diverged {
                break;
            }
            let next = self.rk4.step(&self.arm, &self.state, &applied, h);
            if next.is_finite() {
                self.state = next;
            } else {
                self.stats.diverged = true;
                self.state.qd = Joints::zeros();
            }
            self.t += h;
            self.check_clearance();
        }
        self.stats.steps += 1;
        self.push_row();
        &self.state
    }

    /// Writes the trajectory kept in memory: `t,q1..qn,qd1..qdn,tau1..taun,clearance`.
    pub fn write_csv(&self, path: &Path) -> std::io::Result<()> {
        let n = self.arm.n();
        let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
        writeln!(w, "{}", recording::header(n))?;
        for r in &self.record {
            recording::write_row(&mut w, n, r)?;
        }
        w.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use horizon_scenario::experiment;

    #[test]
    fn coasts_under_zero_torque_conserving_energy_and_records() {
        let s = experiment::load("builtin:safe").unwrap();
        let arm = s.arm.clone();
        let start = ArmState::new(s.task.start.q, Joints::from_column_slice(&[1.0, -1.0, 0., 0., 0., 0., 0., 0.]));
        let e0 = arm.kinetic_energy(&start.q, &start.qd);
        let mut p = Plant::new(arm.clone(), ObstacleScript::from_scenario(&s), start, PlantConfig::default());
        for _ in 0..1000 {
            p.step(Some(&Joints::zeros()), 1e-3);
        }
        let e1 = arm.kinetic_energy(&p.state().q, &p.state().qd);
        assert!((e1 - e0).abs() < 1e-6 * e0.max(1.0), "energy {e0} → {e1}");
        assert!((p.time() - 1.0).abs() < 1e-9);
        assert_eq!(p.record().len(), 1001);
        assert_eq!(p.stats.commanded_steps, 1000);
        assert_eq!(p.stats.collisions, 0);
        assert!(p.stats.min_clearance > 0.0);
        let dir = std::env::temp_dir().join(format!("horizon-plant-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        p.write_csv(&dir.join("t.csv")).unwrap();
        let text = std::fs::read_to_string(dir.join("t.csv")).unwrap();
        assert!(text.starts_with("t,q1,q2,qd1,qd2,tau1,tau2,clearance\n"));
        assert_eq!(text.lines().count(), 1002);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn saturates_counts_over_limit_and_detects_collisions() {
        let s = experiment::load("builtin:safe").unwrap();
        let arm = s.arm.clone();
        let mut script = ObstacleScript::default();
        // An obstacle right on link 1 at the start pose (0, π/3): collision.
        script.add_spec("point:0.16,0.0").unwrap();
        let mut p = Plant::new(arm, script, ArmState::new(s.task.start.q, Joints::zeros()), PlantConfig::default());
        assert_eq!(p.stats.collisions, 1);
        let big = Joints::from_column_slice(&[100.0, -100.0, 0., 0., 0., 0., 0., 0.]);
        p.step(Some(&big), 1e-3);
        assert_eq!(p.stats.over_limit_commands, 1);
        assert_eq!(p.applied_torque()[0], 30.0);
        assert_eq!(p.applied_torque()[1], -6.0);
        assert!((p.stats.max_torque_ratio - 1.0).abs() < 1e-12);
        assert!(p.stats.min_clearance < 0.0);
        assert_eq!(p.stats.collisions, 1, "still the same collision");
    }

    fn vertical() -> horizon_scenario::Scenario {
        let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/experiments/vertical.toml");
        horizon_scenario::load(&p).unwrap()
    }

    /// A drive that loses its commands brakes to rest within the promised
    /// time and its holding brake then holds the arm against gravity.
    #[test]
    fn without_commands_it_brakes_to_rest_and_holds_against_gravity() {
        let s = vertical();
        let arm = s.arm.clone();
        assert!(arm.gravity() != 0.0, "the test needs gravity");
        let qd0 = Joints::from_column_slice(&[2.0, -2.5, 0., 0., 0., 0., 0., 0.]);
        let mut p =
            Plant::new(arm, ObstacleScript::default(), ArmState::new(s.task.start.q, qd0), PlantConfig::default());
        assert!(p.brake_locked(), "a drive powers up locked");
        p.step(Some(&Joints::zeros()), 1e-3);
        assert!(!p.brake_locked(), "a fresh command releases the brake");
        let lost_at = p.time();
        for _ in 0..3000 {
            p.step(None, 1e-3);
        }
        assert_eq!(p.stats.brake_locks, 1);
        let rest = p.record().iter().find(|r| r.t > lost_at && r.qd.iter().all(|&v| v == 0.0)).expect("came to rest");
        assert!(rest.t - lost_at <= BRAKE_MAX_S + 2e-3, "at rest {} s after the loss", rest.t - lost_at);
        let held = p.record().iter().filter(|r| r.t >= rest.t);
        assert!(held.clone().all(|r| r.q == rest.q), "the brake holds the pose against gravity");
        assert!(p.stats.brake_steps > 0 && p.stats.locked_steps > 0);
        assert!(p.stats.max_torque_ratio <= 1.0 + 1e-12);
        // A fresh command releases it again.
        p.step(Some(&Joints::zeros()), 1e-3);
        assert!(!p.brake_locked());
    }

    /// A command with a NaN or an infinity is never applied: the drive
    /// brakes instead, and the command is counted.
    #[test]
    fn a_non_finite_command_is_not_applied() {
        let s = experiment::load("builtin:safe").unwrap();
        let mut p = Plant::new(
            s.arm.clone(),
            ObstacleScript::default(),
            ArmState::new(s.task.start.q, Joints::zeros()),
            PlantConfig::default(),
        );
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let cmd = Joints::from_column_slice(&[bad, 1.0, 0., 0., 0., 0., 0., 0.]);
            p.step(Some(&cmd), 1e-3);
            assert!(p.state().q.iter().all(|v| v.is_finite()) && !p.stats.diverged);
            assert!(p.applied_torque().iter().all(|t| t.is_finite()));
        }
        assert_eq!(p.stats.rejected_commands, 3);
        assert_eq!(p.stats.commanded_steps, 0);
    }

    /// Braking a fast arm whose torques saturate must not whip it: the
    /// arm's kinetic energy never grows while the drive brakes (its rate is
    /// q̇ᵀ(τ − g)), from many seeded states and speeds, with and without
    /// gravity, and it is at rest within the promised time.
    #[test]
    fn the_brake_never_puts_energy_into_the_arm() {
        let mut seed: u64 = 0x5EED;
        let mut rnd = move || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        for s in [experiment::load("builtin:safe").unwrap(), vertical()] {
            let arm = s.arm.clone();
            let energy = |p: &Plant| arm.kinetic_energy(&p.state().q, &p.state().qd);
            for case in 0..40 {
                let q = Joints::from_fn(|i, _| if i < 2 { 3.0 * rnd() } else { 0.0 });
                let qd = Joints::from_fn(|i, _| if i < 2 { 8.0 * rnd() } else { 0.0 });
                let mut p =
                    Plant::new(arm.clone(), ObstacleScript::default(), ArmState::new(q, qd), PlantConfig::default());
                p.step(Some(&Joints::zeros()), 1e-3);
                let mut e = energy(&p);
                let mut rest = None;
                for k in 0..1500 {
                    p.step(None, 1e-3);
                    let e1 = energy(&p);
                    // RK4's own error is far below this tolerance.
                    assert!(e1 <= e * (1.0 + 1e-6) + 1e-12, "case {case}: kinetic energy {e} → {e1} at step {k}");
                    e = e1;
                    if rest.is_none() && p.brake_locked() {
                        rest = Some(k);
                    }
                }
                let k = rest.expect("locked");
                assert!(k as f64 * 1e-3 <= BRAKE_MAX_S + 2e-3, "case {case}: at rest after {k} ms");
            }
        }
    }

    /// The brake stops every direction of motion at its rate, not only the
    /// well-damped ones: a 6-link arm in a vertical plane, from seeded
    /// states at up to 1.5 rad/s per joint, comes to rest (and the holding
    /// brake locks because it is at rest, not because the time ran out)
    /// within 0.6 s, moving less than 0.35 rad. The damping brake alone
    /// crept at 0.2-0.3 rad/s for the whole second on this arm.
    #[test]
    fn a_long_chain_brakes_to_rest_in_every_direction() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/experiments/six-link-vertical.toml");
        let s = experiment::load(path).unwrap();
        let arm = s.arm.clone();
        let n = arm.n();
        let mut seed: u64 = 0x51C;
        let mut rnd = move || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        for case in 0..20 {
            let q = Joints::from_fn(|i, _| if i < n { s.task.start.q[i] + 0.5 * rnd() } else { 0.0 });
            let qd = Joints::from_fn(|i, _| if i < n { 1.5 * rnd() } else { 0.0 });
            let mut p =
                Plant::new(arm.clone(), ObstacleScript::default(), ArmState::new(q, qd), PlantConfig::default());
            p.step(Some(&arm.gravity_torque(&q)), 1e-3);
            let q_start = p.state().q;
            let mut locked_at = None;
            for k in 0..1200 {
                p.step(None, 1e-3);
                if p.brake_locked() {
                    locked_at = Some(k);
                    break;
                }
            }
            let k = locked_at.expect("locked");
            let moved = (0..n).map(|i| (p.state().q[i] - q_start[i]).abs()).fold(0.0, f64::max);
            assert!(k <= 600, "case {case}: at rest after {k} ms");
            assert!(moved < 0.35, "case {case}: moved {moved} rad while braking");
        }
    }
}
