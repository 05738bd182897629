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
use horizon_rt::{cli, first_deadline_on_grid, monotonic_ns, shutdown, DeadlineLoop, US};
use horizon_world::{experiment, ObstacleScript};
use serde_json::json;

#[derive(Parser, Debug)]
#[command(name = "horizon-obstacles", about = "horizon's obstacle source: publish the scripted obstacles")]
struct Args {
    #[command(flatten)]
    common: cli::CommonArgs,
    /// Publish rate (Hz, in (0, 10000]).
    #[arg(long, default_value_t = 100.0, allow_hyphen_values = true, value_parser = cli::real(0.0, true, 10_000.0, "a publish rate in Hz"))]
    rate: f64,
    #[arg(
        long = "obstacle",
        help = "Extra scripted obstacles (circle:CX,CY,ORBIT,PERIOD[,R[,PHASE]] | walk:SEED,X,Y,STEP[,R[,KNOT_DT[,DURATION]]] | point:X,Y[,R])"
    )]
    obstacles: Vec<String>,
}

fn fail(m: String) -> ! {
    cli::fail("obstacles", m)
}

fn main() {
    let start_ns = cli::begin();
    let args = Args::parse();
    let c = &args.common;
    let setup = cli::setup("obstacles", c, start_ns, experiment::load);
    let (policy, scenario) = (setup.policy, &setup.experiment);
    let mut script = ObstacleScript::from_scenario(scenario);
    for spec in &args.obstacles {
        script.add_spec(spec).unwrap_or_else(|e| fail(e.to_string()));
    }
    let duration = c.run_duration(scenario.run.map(|r| r.duration), scenario.task.duration + 1.0);
    let period_ns = (1e9 / args.rate) as u64;

    let ports = setup.connect();
    let (svc, publ) = ports.publisher::<ObstacleSet>();
    let report = horizon_rt::apply(&c.rt_config());
    let epoch = c.epoch(start_ns);
    let end_ns = epoch + (duration * 1e9) as u64;

    let mut seq = 0u64;
    let mut send_failures = 0u64;
    // Publish the set at run time 0 at once, then on the deadline grid.
    let first = first_deadline_on_grid(epoch, period_ns, monotonic_ns());
    let mut lp = DeadlineLoop::new(period_ns, c.spin_us.min(period_ns / 2000) * US, policy, first);
    let mut exit = "duration";
    loop {
        let tick = lp.wait();
        if shutdown::requested() {
            exit = "signal";
            break;
        }
        if tick.deadline_ns > end_ns {
            break;
        }
        let t = tick.deadline_ns.saturating_sub(epoch) as f64 * 1e-9;
        seq += 1;
        if !msg::publish(&publ, script.set_at(t, Header::source(seq))) {
            send_failures += 1;
        }
        lp.finish(&tick);
    }
    let summary = json!({
        "service": "obstacles",
        "run_id": c.run_id,
        "exit": exit,
        "obstacles": script.len(),
        "published": seq,
        "send_failures": send_failures,
        "loop": lp.stats.to_json(),
        "rt": report.to_json(),
    });
    if let Some(dir) = &c.out {
        let _ = std::fs::create_dir_all(dir);
        let run_s = monotonic_ns().saturating_sub(epoch) as f64 * 1e-9;
        let _ = horizon_rt::write_hlog(&dir.join("obstacles.hlog"), run_s, &[&lp.stats.lateness, &lp.stats.compute]);
    }
    drop(publ);
    drop(svc);
    drop(ports);
    cli::emit_summary("obstacles", c.out.as_deref(), &summary);
}
