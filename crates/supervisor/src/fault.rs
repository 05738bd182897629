//! Fault injection specs: one grammar for every fault `horizon run` injects.
//!
//! `kill:SERVICE@T`, `stall:SERVICE@T:MS`, `silence:SERVICE@T:MS`,
//! `corrupt:TOPIC@T`, with T in seconds of run time and MS in milliseconds.
//! `SERVICE@T:MS` alone (the older `--stall` flag's form) is a stall.

use std::fmt;

/// The services a fault may target.
pub const SERVICES: [&str; 4] = ["plant", "obstacles", "planner", "controller"];
/// The topics a `corrupt` fault may target: `state` (arm/state), `torque`
/// (arm/torque), `horizon` (plan/horizon), `obstacles` (world/obstacles).
pub const TOPICS: [&str; 4] = ["state", "torque", "horizon", "obstacles"];
/// Longest stall or silence (ms).
pub const MAX_FAULT_MS: f64 = 10_000.0;
/// Most faults in one run.
pub const MAX_FAULTS: usize = 64;

/// What a fault does.
#[derive(Clone, Debug, PartialEq)]
pub enum FaultKind {
    /// SIGKILL: the process dies without a word.
    Kill,
    /// SIGSTOP for `ms`, then SIGCONT: a frozen process (a host that stops a
    /// vCPU).
    Stall {
        /// How long (ms).
        ms: f64,
    },
    /// The process keeps running but publishes nothing for `ms`.
    Silence {
        /// How long (ms).
        ms: f64,
    },
    /// One malformed message on a topic.
    Corrupt,
}

/// One fault: what, on which service or topic, when.
#[derive(Clone, Debug, PartialEq)]
pub struct Fault {
    /// What it does.
    pub kind: FaultKind,
    /// The service (kill, stall, silence) or the topic (corrupt).
    pub target: String,
    /// Run time (s).
    pub at: f64,
}

impl Fault {
    /// Parses one spec for a run of `duration` seconds. The error says what
    /// was wrong and the whole grammar.
    pub fn parse(spec: &str, duration: f64) -> Result<Fault, String> {
        let grammar = || {
            format!(
                "expected kill:SERVICE@T, stall:SERVICE@T:MS, silence:SERVICE@T:MS or corrupt:TOPIC@T \
                 with SERVICE one of {SERVICES:?}, TOPIC one of {TOPICS:?}, T in [0, {duration}) s (within the run), \
                 MS in (0, {MAX_FAULT_MS}]"
            )
        };
        let bad = |why: String| format!("--fault {spec:?}: {why}; {}", grammar());
        let (kind, rest) = match spec.split_once(':') {
            Some((k @ ("kill" | "stall" | "silence" | "corrupt"), rest)) => (k, rest),
            // `SERVICE@T:MS` (no kind before the `@`): the `--stall` alias.
            _ if spec.find('@').is_some_and(|a| !spec[..a].contains(':')) => ("stall", spec),
            _ => return Err(bad("unknown fault kind".into())),
        };
        let (target, when) = rest.split_once('@').ok_or_else(|| bad("no @T".into()))?;
        let (at, ms) = match when.split_once(':') {
            Some((at, ms)) => (at, Some(ms)),
            None => (when, None),
        };
        let at: f64 = at.trim().parse().map_err(|_| bad(format!("T = {at:?} is not a number")))?;
        if !(at >= 0.0 && at < duration) {
            return Err(bad(format!("T = {at} is outside the run")));
        }
        let known = if kind == "corrupt" { &TOPICS } else { &SERVICES };
        if !known.contains(&target) {
            let what = if kind == "corrupt" { "topic" } else { "service" };
            return Err(bad(format!("unknown {what} {target:?}")));
        }
        let ms = match (kind, ms) {
            ("kill" | "corrupt", None) => None,
            ("kill" | "corrupt", Some(_)) => return Err(bad(format!("{kind} takes no :MS"))),
            (_, None) => return Err(bad(format!("{kind} needs :MS"))),
            (_, Some(ms)) => {
                let v: f64 = ms.trim().parse().map_err(|_| bad(format!("MS = {ms:?} is not a number")))?;
                if !(v > 0.0 && v <= MAX_FAULT_MS) {
                    return Err(bad(format!("MS = {v} is out of range")));
                }
                Some(v)
            }
        };
        let kind = match (kind, ms) {
            ("kill", _) => FaultKind::Kill,
            ("corrupt", _) => FaultKind::Corrupt,
            ("stall", Some(ms)) => FaultKind::Stall { ms },
            (_, Some(ms)) => FaultKind::Silence { ms },
            _ => unreachable!("every kind was matched above"),
        };
        Ok(Fault { kind, target: target.to_string(), at })
    }
}

impl fmt::Display for Fault {
    /// The canonical spec (`stall:planner@1.5:300`).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.kind {
            FaultKind::Kill => write!(f, "kill:{}@{}", self.target, self.at),
            FaultKind::Stall { ms } => write!(f, "stall:{}@{}:{}", self.target, self.at, ms),
            FaultKind::Silence { ms } => write!(f, "silence:{}@{}:{}", self.target, self.at, ms),
            FaultKind::Corrupt => write!(f, "corrupt:{}@{}", self.target, self.at),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kind_parses_and_prints_back() {
        for spec in ["kill:planner@0.5", "stall:plant@1:30", "silence:obstacles@0.3:2500", "corrupt:horizon@2"] {
            let f = Fault::parse(spec, 4.0).unwrap();
            assert_eq!(f.to_string(), spec);
        }
        assert_eq!(
            Fault::parse("controller@1.0:30", 4.0).unwrap(),
            Fault { kind: FaultKind::Stall { ms: 30.0 }, target: "controller".into(), at: 1.0 },
            "the --stall alias"
        );
    }

    #[test]
    fn bad_specs_say_what_is_wrong_and_the_grammar() {
        for (spec, why) in [
            ("kill:planer@1", "unknown service \"planer\""),
            ("corrupt:planner@1", "unknown topic \"planner\""),
            ("kill:planner@4", "outside the run"),
            ("kill:planner@-0", ""),
            ("kill:planner@1:30", "takes no :MS"),
            ("stall:planner@1", "needs :MS"),
            ("silence:planner@1:0", "out of range"),
            ("silence:planner@1:10001", "out of range"),
            ("stall:planner@NaN:30", "outside the run"),
            ("crash:planner@1", "unknown fault kind"),
            ("kill:planner", "no @T"),
        ] {
            match Fault::parse(spec, 4.0) {
                Err(e) => {
                    assert!(e.contains(why) && e.contains("expected kill:SERVICE@T"), "{spec}: {e}");
                    assert!(e.starts_with(&format!("--fault {spec:?}")), "{e}");
                }
                // -0 is a valid start time.
                Ok(f) => assert_eq!(spec, "kill:planner@-0", "{spec} parsed as {f}"),
            }
        }
    }
}
