//! The faults `horizon run` injects on schedule: `--fault SPEC` (the grammar
//! of `horizon_supervisor::fault`) and `--stall SERVICE@AT:MS`, its older
//! alias. Injection never blocks the run's watch loop: a stall is a SIGSTOP
//! now and a SIGCONT when it is due, so supervision goes on meanwhile.

use std::time::{Duration, Instant};

use horizon_supervisor::{Fault, FaultKind, Supervisor};
use serde_json::{json, Value};

/// One scheduled fault and what became of it.
pub(super) struct Injection {
    /// The fault.
    pub fault: Fault,
    /// The flag it came from (`--fault` or `--stall`).
    pub flag: &'static str,
    /// Run time it was injected at (s); `None`: not yet (or the run ended first).
    pub injected_at: Option<f64>,
    /// What the injection did, in words.
    pub effect: String,
    /// A stall's pending SIGCONT: when, and to which process.
    resume: Option<(Instant, u32)>,
}

/// The kinds `horizon run` can inject so far; `silence` and `corrupt` parse
/// (the grammar is the contract) but are refused until they are built.
fn supported(f: &Fault) -> bool {
    matches!(f.kind, FaultKind::Kill | FaultKind::Stall { .. })
}

/// Every `--fault` and `--stall` of a run of `duration` seconds, checked.
pub(super) fn parse(faults: &[String], stalls: &[String], duration: f64) -> Result<Vec<Injection>, String> {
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
        if !supported(&fault) {
            return Err(format!(
                "--fault {spec:?}: {} faults are not supported by this build yet; \
                 expected kill:SERVICE@T or stall:SERVICE@T:MS",
                if fault.kind == FaultKind::Corrupt { "corrupt" } else { "silence" }
            ));
        }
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

/// Injects the faults due at run time `t_run` and resumes the stalls due at
/// `now`; returns a line per action for the progress output.
pub(super) fn step(injections: &mut [Injection], t_run: f64, now: Instant, sup: &Supervisor) -> Vec<String> {
    let mut said = Vec::new();
    for inj in injections.iter_mut() {
        if let Some((at, pid)) = inj.resume {
            if now >= at {
                inj.resume = None;
                // The process may have been replaced meanwhile (a kill): only
                // the stopped one is continued.
                if sup.pid(&inj.fault.target) == Some(pid) {
                    signal_pid(pid, libc::SIGCONT);
                }
                said.push(format!("resumed {} at t = {t_run:.2} s", inj.fault.target));
            }
        }
        if inj.injected_at.is_some() || t_run < inj.fault.at {
            continue;
        }
        inj.injected_at = Some(t_run);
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
                inj.resume = Some((now + Duration::from_secs_f64(ms * 1e-3), pid));
                inj.effect = format!("stopped {} (pid {pid}) for {ms} ms", inj.fault.target);
            }
            // Refused by `parse`.
            FaultKind::Silence { .. } | FaultKind::Corrupt => {}
        }
        said.push(format!("{} at t = {t_run:.2} s: {}", inj.fault, inj.effect));
    }
    said
}

/// Continues every process still stopped by a stall (before the set is
/// stopped, so that each can handle its SIGTERM).
pub(super) fn resume_all(injections: &mut [Injection], sup: &Supervisor) {
    for inj in injections.iter_mut() {
        if let Some((_, pid)) = inj.resume.take() {
            if sup.pid(&inj.fault.target) == Some(pid) {
                signal_pid(pid, libc::SIGCONT);
            }
        }
    }
}

/// The report's `faults` list.
pub(super) fn report(injections: &[Injection]) -> Value {
    Value::Array(
        injections
            .iter()
            .map(|i| {
                json!({
                    "spec": i.fault.to_string(),
                    "flag": i.flag,
                    "at_s": i.fault.at,
                    "injected_at_s": i.injected_at,
                    "effect": i.effect,
                })
            })
            .collect(),
    )
}

/// The report's `stalls` list (the `--stall` flag's own key, kept).
pub(super) fn stalls_report(injections: &[Injection]) -> Value {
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
