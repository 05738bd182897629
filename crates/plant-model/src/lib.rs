//! # horizon-plant-model — the simulated arm
//!
//! [`Plant`] integrates M(q)q̈ + C(q,q̇)q̇ + g(q) = τ with classic RK4
//! (`horizon_arm::Integrator`, one RK4 step per substep), applying the newest
//! torque command as a zero-order hold. The service (`services/plant`) calls
//! [`Plant::step`] once per 1 kHz tick with the command if it is fresh, or
//! `None` (zero torque) if the newest command is older than the timeout — a
//! drive that loses its controller coasts, it does not replay an old command.
//! Every torque is saturated to the arm's limits here as well (the plant is
//! the last line of defence); a command that arrived outside the limits is
//! counted (`over_limit_commands`), which the tests use to check the
//! controller.
//!
//! After every substep the plant computes the *true* clearance of the
//! executed motion against the *true* obstacles — the experiment's
//! [`ObstacleScript`] evaluated at the same run time — and counts collision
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

mod tick;

pub use tick::PlantLoop;

use std::io::Write;
use std::path::Path;

use horizon_arm::{Arm, ArmState, Integrator, Joints, Obstacle};
use horizon_messages::MAX_OBSTACLES;
use horizon_world::ObstacleScript;

/// Plant settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantConfig {
    /// Step (s): the tick period.
    pub dt: f64,
    /// RK4 substeps per step (clearance is checked after each).
    pub substeps: usize,
    /// Rows of trajectory to preallocate (further rows are counted, not kept).
    pub record_capacity: usize,
    /// Record every k-th step.
    pub record_every: usize,
}

impl Default for PlantConfig {
    fn default() -> Self {
        PlantConfig { dt: 1e-3, substeps: 4, record_capacity: 60_000, record_every: 1 }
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
    /// Steps run with zero torque (the command stale or none).
    pub zero_torque_steps: u64,
    /// Commands that arrived with a torque outside the limits.
    pub over_limit_commands: u64,
    /// Substeps with clearance < 0.
    pub collision_samples: u64,
    /// Entries into collision.
    pub collisions: u64,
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
            over_limit_commands: 0,
            collision_samples: 0,
            collisions: 0,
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
    script: ObstacleScript,
    cfg: PlantConfig,
    rk4: Integrator,
    state: ArmState,
    t: f64,
    in_collision: bool,
    last_tau: Joints,
    last_clearance: f64,
    obstacles: [Obstacle; MAX_OBSTACLES],
    record: Vec<Row>,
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
            script,
            cfg,
            state: start,
            t: 0.0,
            in_collision: false,
            last_tau: Joints::zeros(),
            last_clearance: f64::INFINITY,
            obstacles: [Obstacle::point(0.0, 0.0); MAX_OBSTACLES],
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
    /// Clearance after the last substep.
    pub fn clearance(&self) -> f64 {
        self.last_clearance
    }

    fn check_clearance(&mut self) {
        let m = self.script.obstacles_at(self.t, &mut self.obstacles);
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
        if self.record.len() < self.record.capacity() {
            self.record.push(Row {
                t: self.t,
                q: self.state.q,
                qd: self.state.qd,
                tau: self.last_tau,
                clearance: self.last_clearance,
            });
        } else {
            self.stats.dropped_rows += 1;
        }
    }

    /// Advances by `dt` (normally `config().dt`; a multiple of it after
    /// skipped ticks) with `tau` held, or zero torque for `None`.
    pub fn step(&mut self, tau: Option<&Joints>, dt: f64) -> &ArmState {
        let n = self.arm.n();
        let applied = match tau {
            Some(cmd) => {
                self.stats.commanded_steps += 1;
                if (0..n).any(|i| !self.arm.link(i).tau.contains(cmd[i], 1e-9) || !cmd[i].is_finite()) {
                    self.stats.over_limit_commands += 1;
                }
                self.arm.saturate(cmd)
            }
            None => {
                self.stats.zero_torque_steps += 1;
                Joints::zeros()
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

    /// Writes the recorded trajectory: `t,q1..qn,qd1..qdn,tau1..taun,clearance`.
    pub fn write_csv(&self, path: &Path) -> std::io::Result<()> {
        let n = self.arm.n();
        let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
        let mut head = vec!["t".to_string()];
        for p in ["q", "qd", "tau"] {
            head.extend((1..=n).map(|i| format!("{p}{i}")));
        }
        head.push("clearance".into());
        writeln!(w, "{}", head.join(","))?;
        for r in &self.record {
            write!(w, "{:.6}", r.t)?;
            for v in [&r.q, &r.qd, &r.tau] {
                for i in 0..n {
                    write!(w, ",{:.9}", v[i])?;
                }
            }
            if r.clearance.is_finite() {
                writeln!(w, ",{:.9}", r.clearance)?;
            } else {
                writeln!(w, ",")?;
            }
        }
        w.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use horizon_scenario::experiment;

    #[test]
    fn coasts_conserving_energy_and_records() {
        let s = experiment::load("builtin:safe").unwrap();
        let arm = s.arm.clone();
        let start = ArmState::new(s.task.start.q, Joints::from_column_slice(&[1.0, -1.0, 0., 0., 0., 0., 0., 0.]));
        let e0 = arm.kinetic_energy(&start.q, &start.qd);
        let mut p = Plant::new(arm.clone(), ObstacleScript::from_scenario(&s), start, PlantConfig::default());
        for _ in 0..1000 {
            p.step(None, 1e-3);
        }
        let e1 = arm.kinetic_energy(&p.state().q, &p.state().qd);
        assert!((e1 - e0).abs() < 1e-6 * e0.max(1.0), "energy {e0} → {e1}");
        assert!((p.time() - 1.0).abs() < 1e-9);
        assert_eq!(p.record().len(), 1001);
        assert_eq!(p.stats.zero_torque_steps, 1000);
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
}
