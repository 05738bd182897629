//! The faults `horizon run` injects on schedule: `--fault SPEC` (the grammar
//! of `horizon_supervisor::fault`) and `--stall SERVICE@AT:MS`, its older
//! alias. Injection never blocks the run's watch loop: a stall is a SIGSTOP
//! now and a SIGCONT when it is due, a silence a SIGUSR1 now and a SIGUSR2
//! when it is due (`horizon_rt::silence`), so supervision goes on meanwhile.
//! A corruption is one malformed message that `horizon run` itself publishes
//! on the run's topic (NaN where the receiver must look), which every
//! receiver must refuse and count.

use std::time::{Duration, Instant};

use horizon_messages::{self as msg, status, Header, JointState, ObstacleSet, Qos, ServiceNames, TorqueCommand};
use horizon_service::summary::ControllerSummary;
use horizon_supervisor::{Fault, FaultKind, Supervisor};
use serde_json::{json, Value};

/// One scheduled fault and what became of it.
pub(crate) struct Injection {
    /// The fault.
    pub fault: Fault,
    /// The flag it came from (`--fault` or `--stall`).
    pub flag: &'static str,
    /// Run time it was injected at (s); `None`: not yet (or the run ended first).
    pub injected_at: Option<f64>,
    /// What the injection did, in words.
    pub effect: String,
    /// A stall's pending SIGCONT or a silence's SIGUSR2: when, to which
    /// process, which signal.
    resume: Option<(Instant, u32, i32)>,
}

/// Every `--fault` and `--stall` of a run of `duration` seconds, checked.
pub(crate) fn parse(faults: &[String], stalls: &[String], duration: f64) -> Result<Vec<Injection>, String> {
    let total = faults.len() + stalls.len();
    if total > horizon_supervisor::fault::MAX_FAULTS {
        return Err(format!(
            "--fault/--stall: expected at most {} faults, got {total}",
            horizon_supervisor::fault::MAX_FAULTS
        ));
    }
    let mut out = Vec::with_capacity(total);
    for spec in faults {
        let fault = Fault::parse(spec, duration)?;
        out.push(Injection { fault, flag: "--fault", injected_at: None, effect: "not injected".into(), resume: None });
    }
    for spec in stalls {
        let fault = super::parse_stall(spec, duration)?;
        out.push(Injection { fault, flag: "--stall", injected_at: None, effect: "not injected".into(), resume: None });
    }
    Ok(out)
}

fn signal_pid(pid: u32, sig: i32) {
    // SAFETY: kill(2) on a process the supervisor started and has not reaped
    // (checked by the caller against `Supervisor::pid`).
    unsafe {
        libc::kill(pid as i32, sig);
    }
}

/// What a corruption publishes through: `horizon run`'s own node on the
/// run's services (opened at the first corruption).
pub(crate) struct Corrupter<'a> {
    names: &'a ServiceNames,
    node: Option<msg::iceoryx2::prelude::Node<msg::Ipc>>,
    /// The publisher and service of each topic corrupted so far, kept open
    /// to the end of the run (a publisher dropped at once might take its
    /// sample with it) and reused by the next corruption of the topic (a
    /// new one each time would exceed the service's publisher slots).
    keep: Vec<Kept>,
    n: usize,
    seq: u64,
}

impl<'a> Corrupter<'a> {
    /// A corrupter for an arm of `n` joints on the run's `names`.
    pub fn new(names: &'a ServiceNames, n: usize) -> Self {
        Corrupter { names, node: None, keep: Vec::new(), n, seq: 1 << 40 }
    }

    /// Publishes one malformed message on `topic`; says what it sent.
    fn publish(&mut self, topic: &str) -> Result<String, String> {
        if self.node.is_none() {
            self.node = Some(msg::node("run-corrupt", self.names).map_err(|e| e.to_string())?);
        }
        let node = self.node.as_ref().expect("opened above");
        let keep = &mut self.keep;
        let (n, now) = (self.n as u32, msg::monotonic_ns());
        self.seq += 1;
        let mut header = Header::source(self.seq);
        header.publish_ns = now;
        let sent = match topic {
            "state" => {
                let mut m = JointState { header, n, ..Default::default() };
                m.q[0] = f64::NAN;
                msg::publish(publisher_for::<JointState>(node, self.names, "state", keep)?, m)
            }
            "torque" => {
                let mut m = TorqueCommand { header, n, ..Default::default() };
                m.tau[0] = f64::NAN;
                msg::publish(publisher_for::<TorqueCommand>(node, self.names, "torque", keep)?, m)
            }
            "obstacles" => {
                let mut m = ObstacleSet { header, count: 1, ..Default::default() };
                m.obstacles[0].x = f64::NAN;
                m.obstacles[0].radius = 0.05;
                msg::publish(publisher_for::<ObstacleSet>(node, self.names, "obstacles", keep)?, m)
            }
            _ => {
                let publ = publisher_for::<horizon_messages::Horizon>(node, self.names, "horizon", keep)?;
                let mut sample = msg::loan_horizon(publ).map_err(|e| e.to_string())?;
                let h = sample.payload_mut();
                h.header = header;
                h.n = n;
                h.nodes = 2;
                h.status = status::SOLVED;
                h.t0_ns = now;
                h.t[1] = 0.1;
                h.q[1][0] = f64::NAN;
                sample.send().is_ok()
            }
        };
        Ok(if sent {
            format!("published a {topic} message with a NaN (seq {})", self.seq)
        } else {
            format!("could not publish the {topic} message")
        })
    }
}

type Publisher<M> = msg::iceoryx2::port::publisher::Publisher<msg::Ipc, M, ()>;
/// A topic's corrupting publisher and its service (dropped in that order).
type Kept = (&'static str, Box<dyn std::any::Any>, Box<dyn std::any::Any>);

/// The corrupter's publisher on `topic` (of message type `M`): the one kept
/// from an earlier corruption of it, or a new one, kept.
fn publisher_for<'k, M: horizon_messages::Message + 'static>(
    node: &msg::iceoryx2::prelude::Node<msg::Ipc>,
    names: &ServiceNames,
    topic: &'static str,
    keep: &'k mut Vec<Kept>,
) -> Result<&'k Publisher<M>, String> {
    let at = match keep.iter().position(|(t, _, _)| *t == topic) {
        Some(i) => i,
        None => {
            let svc = msg::open_service::<M>(node, names, Qos::LATEST_VALUE).map_err(|e| e.to_string())?;
            let publ = msg::publisher(&svc).map_err(|e| e.to_string())?;
            // The publisher is dropped before its service (fields in order).
            keep.push((topic, Box::new(publ), Box::new(svc)));
            keep.len() - 1
        }
    };
    keep[at].1.downcast_ref::<Publisher<M>>().ok_or_else(|| format!("the {topic} publisher has another type"))
}

/// Injects the faults due at run time `t_run` and ends the stalls and
/// silences due at `now`; returns a line per action for the progress output.
pub(crate) fn step(
    injections: &mut [Injection],
    t_run: f64,
    now: Instant,
    sup: &Supervisor,
    corrupter: &mut Corrupter<'_>,
) -> Vec<String> {
    let mut said = Vec::new();
    for inj in injections.iter_mut() {
        if let Some((at, pid, sig)) = inj.resume {
            if now >= at {
                inj.resume = None;
                // The process may have been replaced meanwhile (a kill): only
                // the one the fault reached gets the signal.
                if sup.pid(&inj.fault.target) == Some(pid) {
                    signal_pid(pid, sig);
                }
                let what = if sig == libc::SIGCONT { "resumed" } else { "speaking again:" };
                said.push(format!("{what} {} at t = {t_run:.2} s", inj.fault.target));
            }
        }
        if inj.injected_at.is_some() || t_run < inj.fault.at {
            continue;
        }
        inj.injected_at = Some(t_run);
        if inj.fault.kind == FaultKind::Corrupt {
            inj.effect = corrupter.publish(&inj.fault.target).unwrap_or_else(|e| format!("not published: {e}"));
            said.push(format!("{} at t = {t_run:.2} s: {}", inj.fault, inj.effect));
            continue;
        }
        let Some(pid) = sup.pid(&inj.fault.target) else {
            inj.effect = format!("{} was not running", inj.fault.target);
            said.push(format!("{}: {}", inj.fault, inj.effect));
            continue;
        };
        match inj.fault.kind {
            FaultKind::Kill => {
                signal_pid(pid, libc::SIGKILL);
                inj.effect = format!("killed {} (pid {pid})", inj.fault.target);
            }
            FaultKind::Stall { ms } => {
                signal_pid(pid, libc::SIGSTOP);
                inj.resume = Some((now + Duration::from_secs_f64(ms * 1e-3), pid, libc::SIGCONT));
                inj.effect = format!("stopped {} (pid {pid}) for {ms} ms", inj.fault.target);
            }
            FaultKind::Silence { ms } => {
                signal_pid(pid, libc::SIGUSR1);
                inj.resume = Some((now + Duration::from_secs_f64(ms * 1e-3), pid, libc::SIGUSR2));
                inj.effect = format!("silenced {} (pid {pid}) for {ms} ms", inj.fault.target);
            }
            // Handled above.
            FaultKind::Corrupt => {}
        }
        said.push(format!("{} at t = {t_run:.2} s: {}", inj.fault, inj.effect));
    }
    said
}

/// Continues every process still stopped by a stall and lets every silenced
/// one speak (before the set is stopped, so that each can handle its
/// SIGTERM and print its summary).
pub(crate) fn resume_all(injections: &mut [Injection], sup: &Supervisor) {
    for inj in injections.iter_mut() {
        if let Some((_, pid, sig)) = inj.resume.take() {
            if sup.pid(&inj.fault.target) == Some(pid) {
                signal_pid(pid, sig);
            }
        }
    }
}

/// The report's `faults` list.
pub(crate) fn report(injections: &[Injection], ctl: Option<&ControllerSummary>, supervision: &[Value]) -> Value {
    let first_at_or_after = |times: &[f64], t: f64| times.iter().copied().find(|&x| x >= t);
    Value::Array(
        injections
            .iter()
            .map(|i| {
                let mut entry = json!({
                    "spec": i.fault.to_string(),
                    "flag": i.flag,
                    "at_s": i.fault.at,
                    "injected_at_s": i.injected_at,
                    "effect": i.effect,
                });
                if let (Some(t), Some(c)) = (i.injected_at, ctl) {
                    // The first time the controller went back to tracking
                    // after the fault began: null if tracking never stopped
                    // (the fault was absorbed) or did not come back before
                    // the next fault.
                    // Before the next fault: a resume after that is its own.
                    let next = injections
                        .iter()
                        .filter_map(|j| j.injected_at)
                        .filter(|&u| u > t)
                        .fold(f64::INFINITY, f64::min);
                    let resumed = first_at_or_after(&c.tracking_resumed_s, t).filter(|&r| r < next);
                    entry["tracking_resumed_at_s"] = json!(resumed);
                    entry["tracking_resumed_after_s"] = json!(resumed.map(|r| r - t));
                    if matches!(i.fault.kind, FaultKind::Kill) && i.fault.target == "planner" {
                        let restarted = supervision
                            .iter()
                            .filter(|e| e["service"] == "planner")
                            .filter(|e| e["event"].as_str().is_some_and(|s| s.contains("restarted")))
                            .filter_map(|e| e["t_s"].as_f64())
                            .find(|&x| x >= t);
                        let executed = restarted.and_then(|r| first_at_or_after(&c.new_planner_executed_s, r));
                        entry["restarted_at_s"] = json!(restarted);
                        entry["new_planner_executed_at_s"] = json!(executed);
                        entry["restart_to_executed_ms"] =
                            json!(restarted.zip(executed).map(|(r, x)| ((x - r) * 1e3 * 1e3).round() / 1e3));
                    }
                }
                entry
            })
            .collect(),
    )
}

/// The report's `stalls` list (the `--stall` flag's own key, kept).
pub(crate) fn stalls_report(injections: &[Injection]) -> Value {
    Value::Array(
        injections
            .iter()
            .filter_map(|i| match i.fault.kind {
                FaultKind::Stall { ms } if i.flag == "--stall" => Some(json!({
                    "service": i.fault.target, "at": i.fault.at, "ms": ms, "injected": i.injected_at.is_some(),
                })),
                _ => None,
            })
            .collect(),
    )
}
