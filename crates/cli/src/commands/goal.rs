//! `horizon goal`: send a goal to a running set (`horizon run --set NAME`)
//! over `plan/goal` and wait for the planner's outcome on
//! `plan/goal_status`.

use std::time::{Duration, Instant};

use horizon_messages::iceoryx2::port::update_connections::UpdateConnections;
use horizon_messages::{self as msg, goal_flags, goal_state, Goal, GoalStatus, Header, JointState, Qos, ServiceNames};
use serde_json::json;

use crate::exit;
use crate::limits::real;

/// The longest --deadline and --timeout (s): one day, like a run.
const MAX_WAIT_S: f64 = crate::limits::MAX_RUN_S;
/// How long to wait for the set's newest arm state (the arm's joint count).
const STATE_WAIT: Duration = Duration::from_secs(3);

/// `horizon goal`'s command line.
#[derive(clap::Args, Debug)]
#[command(
    about = "Send a goal to a running set and wait for its outcome",
    long_about = "Send a goal (target joint angles Q..., rad) to the planner of a running set \
(`horizon run --set NAME`, services horizon/NAME/...) on its plan/goal topic, and wait for \
the planner's outcome on plan/goal_status: accepted, then reached, or refused \
(refused_invalid: wrong joint count, non-finite, outside the joint limits; refused_collision: \
the target is in an obstacle where it comes to rest; refused_unreachable: the deadline cannot \
be met), superseded by a newer goal, or failed (its deadline passed unreached). The accepted \
goal becomes the planner's task; the arm goes there and holds it.\n\n\
The set's arm must have as many joints as Q has angles (learnt from its newest arm/state).\n\n\
Examples:\n  \
horizon run data/experiments/default.toml --set lab --no-early-stop --duration 600 &\n  \
horizon goal --set lab 0.8 0.4\n  \
horizon goal --set lab --deadline 3 --json -- -0.5 0.9\n\n\
Exit status: 0 reached; 1 refused, superseded, failed, no outcome within --timeout, the set \
stopped first (outcome set_stopped), or no \
such set running; 2 bad input (a flag's value, a non-finite angle, the wrong number of angles \
for the set's arm)."
)]
pub struct Args {
    /// Target joint angles (rad), one per joint of the set's arm. Put `--`
    /// before a list that starts with a negative angle.
    #[arg(value_name = "Q", required = true, allow_hyphen_values = true)]
    pub q: Vec<f64>,
    /// The set to send to: its services are horizon/NAME/... (`horizon run --set NAME`).
    #[arg(long, value_name = "NAME", default_value = "default")]
    pub set: String,
    /// Target joint velocities (rad/s), one per joint, comma-separated;
    /// default: at rest.
    #[arg(long, value_name = "QD,...", value_delimiter = ',', allow_hyphen_values = true)]
    pub qd: Vec<f64>,
    /// Reach the goal within S seconds from now, in (0, 86400]; past it,
    /// unreached, the goal fails. Default: no deadline.
    #[arg(long, value_name = "S", value_parser = real(0.0, true, MAX_WAIT_S, "a deadline in seconds"))]
    pub deadline: Option<f64>,
    /// Give up waiting for the outcome after S seconds, in (0, 86400] (exit 1).
    #[arg(long, value_name = "S", default_value_t = 30.0,
          value_parser = real(0.0, true, MAX_WAIT_S, "a timeout in seconds"))]
    pub timeout: f64,
    /// Print exactly one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

fn fail(code: u8, m: impl std::fmt::Display) -> u8 {
    eprintln!("horizon goal: {m}");
    code
}

/// Runs the command; returns the exit status.
pub fn run(args: &Args) -> u8 {
    let names = match ServiceNames::new(&args.set) {
        Ok(n) => n,
        Err(e) => return fail(exit::BAD_INPUT, format!("--set: {e}")),
    };
    if let Some(i) = args.q.iter().position(|v| !v.is_finite()) {
        return fail(exit::BAD_INPUT, format!("Q: angle {} is {}: expected a finite angle in rad", i + 1, args.q[i]));
    }
    if let Some(i) = args.qd.iter().position(|v| !v.is_finite()) {
        return fail(exit::BAD_INPUT, format!("--qd: velocity {} is {}: expected a finite rad/s", i + 1, args.qd[i]));
    }
    if args.q.len() > msg::MAX_JOINTS {
        return fail(exit::BAD_INPUT, format!("Q: {} angles, at most {} joints", args.q.len(), msg::MAX_JOINTS));
    }
    msg::iceoryx2::prelude::set_log_level_from_env_or(msg::iceoryx2::prelude::LogLevel::Error);
    // Only a running set: never create its services here.
    if !msg::leftover_services(&names).contains(&names.arm_state()) {
        return fail(
            exit::FAILED,
            format!(
                "no set named {:?} is running (no service {}); start one with `horizon run --set {}`",
                args.set,
                names.arm_state(),
                args.set
            ),
        );
    }
    match send(args, &names) {
        Ok(code) => code,
        Err((code, m)) => fail(code, m),
    }
}

fn send(args: &Args, names: &ServiceNames) -> Result<u8, (u8, String)> {
    let ipc = |e: msg::IpcError| (exit::FAILED, format!("set {:?}: {e}", args.set));
    let node = msg::node("goal", names).map_err(ipc)?;
    // The arm's joint count, from the newest state (history 1).
    let state_svc = msg::open_service::<JointState>(&node, names, Qos::LATEST_VALUE).map_err(ipc)?;
    let state_sub = msg::subscriber(&state_svc, Qos::LATEST_VALUE).map_err(ipc)?;
    let until = Instant::now() + STATE_WAIT;
    let state = loop {
        if let (Some(s), _) = msg::drain_latest(&state_sub) {
            break *s;
        }
        if Instant::now() > until {
            return Err((
                exit::FAILED,
                format!(
                    "set {:?}: no arm state on {} within {:?}: is its plant running?",
                    args.set,
                    names.arm_state(),
                    STATE_WAIT
                ),
            ));
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let n = state.n as usize;
    // Only the set keeps arm/state from now on: its disappearance below
    // means the set has stopped.
    drop(state_sub);
    drop(state_svc);
    if args.q.len() != n {
        return Err((
            exit::BAD_INPUT,
            format!("Q: {} angles given, the arm of set {:?} has {n} joints", args.q.len(), args.set),
        ));
    }
    if !args.qd.is_empty() && args.qd.len() != n {
        return Err((
            exit::BAD_INPUT,
            format!("--qd: {} velocities given, the arm of set {:?} has {n} joints", args.qd.len(), args.set),
        ));
    }
    // The status subscriber first, so that no outcome can be missed.
    let status_svc = msg::open_service::<GoalStatus>(&node, names, Qos::GOAL_STATUS).map_err(ipc)?;
    let status_sub = msg::subscriber(&status_svc, Qos::GOAL_STATUS).map_err(ipc)?;
    let goal_svc = msg::open_service::<Goal>(&node, names, Qos::GOAL).map_err(ipc)?;
    let goal_pub = msg::publisher(&goal_svc).map_err(ipc)?;

    // Goal ids: the send time, unique on the machine and always > 1 (the
    // id of `horizon run`'s file goal).
    let header = Header::source(1);
    let mut g = Goal { header, goal_id: header.publish_ns.max(2), n: n as u32, ..Default::default() };
    g.q[..n].copy_from_slice(&args.q);
    if !args.qd.is_empty() {
        g.flags |= goal_flags::HAS_QD;
        g.qd[..n].copy_from_slice(&args.qd);
    }
    if let Some(d) = args.deadline {
        g.deadline_ns = header.publish_ns + (d * 1e9) as u64;
    }
    if !msg::publish(&goal_pub, g) {
        return Err((exit::FAILED, format!("set {:?}: could not publish on {}", args.set, names.plan_goal())));
    }
    if !args.json {
        eprintln!("horizon goal: sent goal {} to set {:?}: q = {:?}", g.goal_id, args.set, args.q);
    }
    let until = Instant::now() + Duration::from_secs_f64(args.timeout);
    let mut accepted: Option<f64> = None;
    let mut next_check = Instant::now();
    let mut stopped = false;
    let outcome = 'wait: loop {
        // Connects a planner that starts late (it then gets the goal from
        // this publisher's history).
        let _ = goal_pub.update_connections();
        while let Ok(Some(sample)) = status_sub.receive() {
            let s = *sample;
            if s.goal_id != g.goal_id {
                continue;
            }
            if s.state == goal_state::ACCEPTED {
                accepted = Some(s.elapsed_s);
                if !args.json {
                    eprintln!("horizon goal: accepted after {:.3} s ({:.3} rad to go)", s.elapsed_s, s.distance);
                }
            } else if goal_state::is_final(s.state) {
                break 'wait Some(s);
            }
        }
        if Instant::now() > until {
            break None;
        }
        // A set that stops decides nothing more: leave at once, so that
        // this node does not outlive it (`horizon run` checks that nothing
        // of its set is left).
        if Instant::now() >= next_check {
            next_check = Instant::now() + Duration::from_millis(100);
            if !msg::leftover_services(names).contains(&names.arm_state()) {
                stopped = true;
                break None;
            }
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let (state_name, code) = match &outcome {
        Some(s) if s.state == goal_state::REACHED => ("reached", exit::OK),
        Some(s) => (goal_state::name(s.state), exit::FAILED),
        None if stopped => ("set_stopped", exit::FAILED),
        None => ("timeout", exit::FAILED),
    };
    let reason = match outcome.map(|s| s.state) {
        Some(goal_state::REACHED) => None,
        Some(goal_state::REFUSED_INVALID) => Some(
            "refused: wrong joint count, non-finite or outside the joint limits (see the planner's log)".to_string(),
        ),
        Some(goal_state::REFUSED_COLLISION) => {
            Some("refused: the target is in collision with an obstacle where it comes to rest".into())
        }
        Some(goal_state::REFUSED_UNREACHABLE) => Some("refused: the deadline cannot be met".into()),
        Some(goal_state::SUPERSEDED) => Some("superseded by a newer goal before it was reached".into()),
        Some(goal_state::FAILED) => Some("failed: its deadline passed before it was reached".into()),
        Some(other) => Some(format!("unexpected state code {other}")),
        None if stopped => Some(format!("set {:?} stopped before the goal's outcome", args.set)),
        None => Some(format!(
            "no outcome within --timeout {} s ({})",
            args.timeout,
            if accepted.is_some() { "accepted, not reached yet" } else { "not even accepted: is the planner running?" }
        )),
    };
    if args.json {
        println!(
            "{}",
            json!({
                "set": args.set,
                "goal_id": g.goal_id,
                "q": args.q,
                "qd": if args.qd.is_empty() { None } else { Some(&args.qd) },
                "deadline_s": args.deadline,
                "outcome": state_name,
                "accepted": accepted.is_some() || outcome.is_some_and(|s| s.state == goal_state::REACHED),
                "time_to_reach_s": outcome.filter(|s| s.state == goal_state::REACHED).map(|s| s.elapsed_s),
                "elapsed_s": outcome.map(|s| s.elapsed_s),
                "distance": outcome.map(|s| s.distance).filter(|d| d.is_finite()),
                "reason": reason,
            })
        );
    } else {
        match (&outcome, &reason) {
            (Some(s), None) => println!("goal {} reached in {:.3} s", g.goal_id, s.elapsed_s),
            (_, Some(r)) => println!("goal {} {state_name}: {r}", g.goal_id),
            (None, None) => {}
        }
    }
    Ok(code)
}
