//! What to do when a service's process ends: restart, backoff, budget,
//! criticality, and how the graph file spells them.

use std::time::Duration;

use serde::Deserialize;

/// When a service that ended is started again.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Restart {
    /// After a failure (a non-zero exit or a signal); a clean exit (the
    /// service finished its run) is left alone.
    OnFailure,
    /// After any exit while the set runs.
    Always,
    /// Never: the service stays down.
    Never,
}

impl Restart {
    /// The graph file's spellings, in the order `--help` and errors list them.
    pub const NAMES: [&'static str; 3] = ["on-failure", "always", "never"];

    /// Parses a graph file's `restart` value.
    pub fn from_name(name: &str) -> Option<Restart> {
        match name {
            "on-failure" => Some(Restart::OnFailure),
            "always" => Some(Restart::Always),
            "never" => Some(Restart::Never),
            _ => None,
        }
    }

    /// The graph file's spelling.
    pub fn name(self) -> &'static str {
        match self {
            Restart::OnFailure => "on-failure",
            Restart::Always => "always",
            Restart::Never => "never",
        }
    }
}

/// Delay before a restart: `initial` for the first restart in a row, doubled
/// for each further one, at most `max`. A service that stays up for the
/// budget's window starts again from `initial`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Backoff {
    /// Delay before the first restart.
    pub initial: Duration,
    /// Largest delay.
    pub max: Duration,
}

impl Backoff {
    /// The delay before restart number `attempt` (1 for the first in a row).
    pub fn delay(&self, attempt: u32) -> Duration {
        let doublings = attempt.saturating_sub(1).min(30);
        self.initial.saturating_mul(1 << doublings).min(self.max)
    }
}

/// At most `restarts` restarts within any `window`; one more and the
/// supervisor gives up on the service.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Budget {
    /// Restarts allowed within the window.
    pub restarts: u32,
    /// The sliding window.
    pub window: Duration,
}

/// A service's supervision policy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Policy {
    /// When it is restarted.
    pub restart: Restart,
    /// Whether its failure (or giving up on it) stops the whole set: a
    /// protective stop.
    pub critical: bool,
    /// Delay before a restart.
    pub backoff: Backoff,
    /// Restarts allowed per window.
    pub budget: Budget,
}

/// First restart delay by default (ms): short, because the controller brakes
/// and holds while the planner is away and the set should resume soon.
pub const DEFAULT_BACKOFF_MS: u64 = 20;
/// Largest restart delay by default (ms).
pub const DEFAULT_BACKOFF_MAX_MS: u64 = 2_000;
/// Restarts allowed per window by default.
pub const DEFAULT_MAX_RESTARTS: u32 = 5;
/// The budget's window by default (s).
pub const DEFAULT_RESTART_WINDOW_S: f64 = 60.0;
/// Largest `restart_backoff_ms` / `restart_backoff_max_ms` a graph file may
/// give (ms): one minute.
pub const MAX_BACKOFF_MS: u64 = 60_000;
/// Largest `max_restarts` a graph file may give.
pub const MAX_RESTARTS: u32 = 1_000;
/// Largest `restart_window_s` a graph file may give (s): one day.
pub const MAX_RESTART_WINDOW_S: f64 = 86_400.0;

impl Policy {
    /// The default policy of one of horizon's services: the controller and
    /// the plant (the drive) are critical and never restarted (a drive that
    /// lost its controller brakes; the set stops); the planner, the obstacle
    /// source and anything else restart on failure.
    pub fn default_for(service: &str) -> Policy {
        let critical = matches!(service, "controller" | "plant");
        Policy {
            restart: if critical { Restart::Never } else { Restart::OnFailure },
            critical,
            backoff: Backoff {
                initial: Duration::from_millis(DEFAULT_BACKOFF_MS),
                max: Duration::from_millis(DEFAULT_BACKOFF_MAX_MS),
            },
            budget: Budget {
                restarts: DEFAULT_MAX_RESTARTS,
                window: Duration::from_secs_f64(DEFAULT_RESTART_WINDOW_S),
            },
        }
    }

    /// The policy of `service` from its graph-file keys over its default:
    /// every key absent keeps the default. An out-of-range value is an error
    /// that names the table, the key and what was expected.
    pub fn resolve(service: &str, keys: &PolicyKeys) -> Result<Policy, Vec<String>> {
        let mut p = Policy::default_for(service);
        let mut errors = Vec::new();
        if let Some(name) = &keys.restart {
            match Restart::from_name(name) {
                Some(r) => p.restart = r,
                None => errors.push(format!("[{service}] restart = {name:?}: expected one of {:?}", Restart::NAMES)),
            }
        }
        if let Some(c) = keys.critical {
            p.critical = c;
        }
        let ms = |key: &str, v: i64, errors: &mut Vec<String>| {
            if (0..=MAX_BACKOFF_MS as i64).contains(&v) {
                Some(Duration::from_millis(v as u64))
            } else {
                errors.push(format!("[{service}] {key} = {v}: expected milliseconds from 0 to {MAX_BACKOFF_MS}"));
                None
            }
        };
        if let Some(v) = keys.restart_backoff_ms {
            if let Some(d) = ms("restart_backoff_ms", v, &mut errors) {
                p.backoff.initial = d;
            }
        }
        if let Some(v) = keys.restart_backoff_max_ms {
            if let Some(d) = ms("restart_backoff_max_ms", v, &mut errors) {
                p.backoff.max = d;
            }
        }
        if p.backoff.max < p.backoff.initial && errors.is_empty() {
            errors.push(format!(
                "[{service}] restart_backoff_max_ms = {}: expected at least restart_backoff_ms ({})",
                p.backoff.max.as_millis(),
                p.backoff.initial.as_millis()
            ));
        }
        if let Some(v) = keys.max_restarts {
            if (0..=MAX_RESTARTS as i64).contains(&v) {
                p.budget.restarts = v as u32;
            } else {
                errors.push(format!("[{service}] max_restarts = {v}: expected a count from 0 to {MAX_RESTARTS}"));
            }
        }
        if let Some(v) = keys.restart_window_s {
            if v > 0.0 && v <= MAX_RESTART_WINDOW_S {
                p.budget.window = Duration::from_secs_f64(v);
            } else {
                errors.push(format!(
                    "[{service}] restart_window_s = {v}: expected seconds in (0, {MAX_RESTART_WINDOW_S}]"
                ));
            }
        }
        if errors.is_empty() {
            Ok(p)
        } else {
            Err(errors)
        }
    }
}

/// A service's policy keys as the graph file spells them (every key
/// optional; [`Policy::resolve`] checks the values). Integers are signed so
/// that a negative value gets [`Policy::resolve`]'s message, not serde's.
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PolicyKeys {
    /// `"on-failure"`, `"always"` or `"never"`.
    pub restart: Option<String>,
    /// Whether the service's failure is a protective stop of the set.
    pub critical: Option<bool>,
    /// Delay before the first restart in a row (ms).
    pub restart_backoff_ms: Option<i64>,
    /// Largest delay between restarts (ms).
    pub restart_backoff_max_ms: Option<i64>,
    /// Restarts allowed within `restart_window_s`.
    pub max_restarts: Option<i64>,
    /// The restart budget's sliding window (s).
    pub restart_window_s: Option<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_split_the_critical_pair_from_the_rest() {
        for s in ["controller", "plant"] {
            let p = Policy::default_for(s);
            assert!(p.critical, "{s}");
            assert_eq!(p.restart, Restart::Never, "{s}");
        }
        for s in ["planner", "obstacles", "bridge"] {
            let p = Policy::default_for(s);
            assert!(!p.critical, "{s}");
            assert_eq!(p.restart, Restart::OnFailure, "{s}");
        }
    }

    #[test]
    fn backoff_doubles_up_to_its_maximum() {
        let b = Backoff { initial: Duration::from_millis(20), max: Duration::from_millis(100) };
        let d: Vec<u128> = (1..=5).map(|a| b.delay(a).as_millis()).collect();
        assert_eq!(d, [20, 40, 80, 100, 100]);
        assert_eq!(b.delay(u32::MAX), Duration::from_millis(100));
    }

    #[test]
    fn keys_override_the_default_and_bad_values_name_the_key() {
        let keys: PolicyKeys =
            toml::from_str("restart = \"always\"\ncritical = true\nrestart_backoff_ms = 5\nmax_restarts = 2").unwrap();
        let p = Policy::resolve("planner", &keys).unwrap();
        assert_eq!(p.restart, Restart::Always);
        assert!(p.critical);
        assert_eq!(p.backoff.initial, Duration::from_millis(5));
        assert_eq!(p.budget.restarts, 2);

        let bad: PolicyKeys =
            toml::from_str("restart = \"sometimes\"\nrestart_backoff_ms = -1\nrestart_window_s = 0.0").unwrap();
        let e = Policy::resolve("planner", &bad).unwrap_err();
        assert_eq!(e.len(), 3, "{e:?}");
        assert!(e[0].contains("[planner] restart = \"sometimes\"") && e[0].contains("on-failure"), "{e:?}");
        assert!(e[1].contains("restart_backoff_ms = -1"), "{e:?}");
        assert!(e[2].contains("restart_window_s = 0"), "{e:?}");
        assert!(toml::from_str::<PolicyKeys>("restarts = 3").is_err(), "unknown keys are refused");
    }
}
