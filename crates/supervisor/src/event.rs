//! What the supervisor did and saw, for the caller's report.

use std::fmt;
use std::process::ExitStatus;
use std::time::Duration;

/// One supervision event, in the order [`crate::Supervisor::poll`] saw them.
#[derive(Clone, Debug, PartialEq)]
pub enum Event {
    /// A service's process ended while the set was running.
    Exited {
        /// The service.
        service: String,
        /// How it ended.
        status: ExitStatus,
        /// Which start of the service it was (1: the first process).
        incarnation: u32,
    },
    /// A restart is due after `delay`.
    RestartScheduled {
        /// The service.
        service: String,
        /// Restarts in a row, this one included.
        attempt: u32,
        /// The backoff before it.
        delay: Duration,
    },
    /// A service was started again.
    Restarted {
        /// The service.
        service: String,
        /// The new process.
        pid: u32,
        /// Which start of the service this is (2: the first restart).
        incarnation: u32,
    },
    /// A (re)start could not spawn the process; it counts as a failure.
    SpawnFailed {
        /// The service.
        service: String,
        /// The operating system's error.
        error: String,
    },
    /// The restart budget is spent (or the policy is `never` after a
    /// failure): the service stays down.
    GaveUp {
        /// The service.
        service: String,
        /// Why, in words.
        reason: String,
    },
    /// A critical service failed or was given up on: the caller must make it
    /// a protective stop of the set.
    CriticalFailure {
        /// The service.
        service: String,
        /// Why, in words.
        reason: String,
    },
}

impl Event {
    /// The service the event is about.
    pub fn service(&self) -> &str {
        match self {
            Event::Exited { service, .. }
            | Event::RestartScheduled { service, .. }
            | Event::Restarted { service, .. }
            | Event::SpawnFailed { service, .. }
            | Event::GaveUp { service, .. }
            | Event::CriticalFailure { service, .. } => service,
        }
    }
}

/// "exit status 3", "signal 9 (SIGKILL)".
pub fn describe_status(status: &ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    match (status.code(), status.signal()) {
        (Some(c), _) => format!("exit status {c}"),
        (None, Some(s)) => format!("signal {s} ({})", signal_name(s)),
        _ => status.to_string(),
    }
}

fn signal_name(sig: i32) -> &'static str {
    match sig {
        libc::SIGKILL => "SIGKILL",
        libc::SIGTERM => "SIGTERM",
        libc::SIGINT => "SIGINT",
        libc::SIGSEGV => "SIGSEGV",
        libc::SIGABRT => "SIGABRT",
        libc::SIGBUS => "SIGBUS",
        libc::SIGFPE => "SIGFPE",
        libc::SIGILL => "SIGILL",
        libc::SIGHUP => "SIGHUP",
        libc::SIGPIPE => "SIGPIPE",
        _ => "signal",
    }
}

impl fmt::Display for Event {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Event::Exited { service, status, incarnation } => {
                let how = if status.success() {
                    "exited".to_string()
                } else {
                    format!("failed ({})", describe_status(status))
                };
                write!(f, "{service} {how}")?;
                if *incarnation > 1 {
                    write!(f, " (start {incarnation})")?;
                }
                Ok(())
            }
            Event::RestartScheduled { service, attempt, delay } => {
                write!(f, "{service}: restart {attempt} in a row in {} ms", delay.as_millis())
            }
            Event::Restarted { service, pid, incarnation } => {
                write!(f, "{service} restarted (pid {pid}, start {incarnation})")
            }
            Event::SpawnFailed { service, error } => write!(f, "{service}: cannot start: {error}"),
            Event::GaveUp { service, reason } => write!(f, "{service} stays down: {reason}"),
            Event::CriticalFailure { service, reason } => {
                write!(f, "critical service {service} lost ({reason}): protective stop")
            }
        }
    }
}
