//! `horizon-obstacles`: publishes the experiment's obstacles.
//!
//! At 100 Hz by default (absolute deadlines from the run's epoch) it evaluates
//! the [`ObstacleScript`] — the experiment file's static and waypoint
//! obstacles plus any `--obstacle circle:…/walk:…/point:…` — at the run time
//! of the deadline and publishes an [`ObstacleSet`] with positions and
//! velocities (for the planner's constant-velocity prediction). At the end of
//! the run or on SIGINT/SIGTERM it prints one JSON line of counters.

use clap::Parser;
use horizon_messages::{self as msg, Header, ObstacleSet};
use horizon_rt::{first_deadline_on_grid, monotonic_ns, DeadlineLoop, Latency, LoopStats, US};
use horizon_scenario::experiment;
use horizon_service::summary::ObstaclesSummary;
use horizon_service::{real, CommonArgs, End, Factory, Pacing, StatusWindow, Step, Task};
use horizon_world::ObstacleScript;

#[derive(Parser, Debug)]
#[command(name = "horizon-obstacles", about = "horizon's obstacle source: publish the scripted obstacles")]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
    /// Publish rate (Hz, in (0, 10000]).
    #[arg(long, default_value_t = 100.0, allow_hyphen_values = true, value_parser = real(0.0, true, 10_000.0, "a publish rate in Hz"))]
    rate: f64,
    #[arg(
        long = "obstacle",
        help = "Extra scripted obstacles (circle:CX,CY,ORBIT,PERIOD[,R[,PHASE]] | walk:SEED,X,Y,STEP[,R[,KNOT_DT[,DURATION]]] | point:X,Y[,R] | cross:AX,AY,BX,BY,PERIOD[,R[,PHASE]] | roam:SEED,CX,CY,EXTENT,KNOT_DT[,R])"
    )]
    obstacles: Vec<String>,
}

/// The obstacle source's task: the script and its publisher.
struct ObstaclesTask {
    script: ObstacleScript,
    epoch_ns: u64,
    seq: u64,
    send_failures: u64,
    // The port before its service: dropped in this order.
    publ: msg::iceoryx2::port::publisher::Publisher<msg::Ipc, ObstacleSet, ()>,
    _svc: Factory<ObstacleSet>,
}

impl Task for ObstaclesTask {
    type Summary = ObstaclesSummary;

    fn tick(&mut self, step: &Step) {
        let t = step.tick.deadline_ns.saturating_sub(self.epoch_ns) as f64 * 1e-9;
        self.seq += 1;
        if !horizon_rt::silence::withhold()
            && !msg::publish(&self.publ, self.script.set_at(t, Header::source(self.seq)))
        {
            self.send_failures += 1;
        }
    }

    fn summary(&self, end: &End<'_>) -> ObstaclesSummary {
        ObstaclesSummary {
            service: "obstacles".into(),
            run_id: end.run_id.into(),
            exit: end.exit,
            obstacles: self.script.len() as u64,
            published: self.seq - self.send_failures - horizon_rt::silence::withheld(),
            send_failures: self.send_failures,
            silenced_publishes: horizon_rt::silence::withheld(),
            loop_stats: end.stats.map(LoopStats::summary).unwrap_or_default(),
            rt: end.rt.clone(),
        }
    }

    fn histograms<'a>(&'a self, stats: Option<&'a LoopStats>) -> Vec<&'a Latency> {
        stats.map(|s| vec![&s.lateness, &s.compute]).unwrap_or_default()
    }

    fn status(&mut self, w: &mut StatusWindow<'_>) {
        w.counters.published = self.seq - self.send_failures - horizon_rt::silence::withheld();
    }
}

fn main() {
    let start_ns = horizon_service::begin();
    let args = Args::parse();
    let c = &args.common;
    let setup = horizon_service::setup("obstacles", c, start_ns, experiment::load);
    let scenario = &setup.experiment;
    let mut script = ObstacleScript::from_scenario(scenario);
    for spec in &args.obstacles {
        script.add_spec(spec).unwrap_or_else(|e| setup.fail(e));
    }
    let duration = setup.duration(c);
    let period_ns = (1e9 / args.rate) as u64;

    let ports = setup.connect();
    let (svc, publ) = ports.publisher::<ObstacleSet>();
    let report = horizon_rt::apply(&c.rt_config());
    let runtime = setup.runtime(c, duration);
    // Publish the set at run time 0 at once, then on the deadline grid.
    let first = first_deadline_on_grid(runtime.epoch_ns, period_ns, monotonic_ns());
    let lp = DeadlineLoop::new(period_ns, c.spin_us.min(period_ns / 2000) * US, setup.policy, first);
    let task = ObstaclesTask { script, epoch_ns: runtime.epoch_ns, seq: 0, send_failures: 0, publ, _svc: svc };
    runtime.run(ports, task, Pacing::Deadlines(lp), report);
}
