//! The supervisor: one process per service, each kept to its policy.

use std::collections::VecDeque;
use std::fs::{File, OpenOptions};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use crate::event::describe_status;
use crate::spec::INCARNATION_ENV;
use crate::{Event, Restart, ServiceSpec};

/// Where a supervised service stands.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ServiceState {
    /// Its process runs.
    Running {
        /// The process id.
        pid: u32,
    },
    /// It ended and is started again at `at`.
    Restarting {
        /// When the restart is due.
        at: Instant,
    },
    /// It ended and stays down: a clean exit its policy does not restart, a
    /// failure with `restart = "never"`, or a spent budget.
    Down {
        /// How its last process ended (`None`: it could not be started).
        status: Option<ExitStatus>,
    },
    /// It was stopped by [`Supervisor::stop_all`].
    Stopped {
        /// How its last process ended.
        status: Option<ExitStatus>,
    },
}

/// The first start of the set failed: nothing is left running.
#[derive(Debug)]
pub struct StartError {
    /// The service that could not be started.
    pub service: String,
    /// Why.
    pub error: String,
}

impl std::fmt::Display for StartError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "cannot start {}: {}", self.service, self.error)
    }
}

impl std::error::Error for StartError {}

struct Entry {
    spec: ServiceSpec,
    child: Option<Child>,
    state: ServiceState,
    /// Processes started (1 after the first start).
    incarnation: u32,
    /// Restart times within the budget's window.
    recent: VecDeque<Instant>,
    /// Restarts in a row (reset when a process stays up for the window).
    in_a_row: u32,
    started_at: Instant,
}

/// Starts the services and keeps them to their policies (see the crate docs).
pub struct Supervisor {
    entries: Vec<Entry>,
    stopping: bool,
}

fn open_append(path: &std::path::Path) -> std::io::Result<File> {
    OpenOptions::new().create(true).append(true).open(path)
}

fn spawn(spec: &ServiceSpec, incarnation: u32) -> Result<Child, String> {
    let out = open_append(&spec.stdout).map_err(|e| format!("{}: {e}", spec.stdout.display()))?;
    let err = open_append(&spec.stderr).map_err(|e| format!("{}: {e}", spec.stderr.display()))?;
    Command::new(&spec.program)
        .args(&spec.args)
        .env(INCARNATION_ENV, incarnation.to_string())
        // A supervisor that is itself a systemd notify unit: its children's
        // readiness and watchdog kicks are not its own.
        .env_remove("NOTIFY_SOCKET")
        .env_remove("WATCHDOG_USEC")
        .env_remove("WATCHDOG_PID")
        .stdin(Stdio::null())
        .stdout(Stdio::from(out))
        .stderr(Stdio::from(err))
        .spawn()
        .map_err(|e| format!("{}: {e}", spec.program.display()))
}

fn kill(child: &Child, sig: i32) {
    // SAFETY: kill(2) on a child this supervisor started and has not reaped,
    // so the pid cannot have been reused.
    unsafe {
        libc::kill(child.id() as i32, sig);
    }
}

impl Supervisor {
    /// Starts every service in the order given. If one cannot be started,
    /// the ones already started are stopped again and the error names it.
    pub fn start(specs: Vec<ServiceSpec>) -> Result<Supervisor, StartError> {
        let mut sup = Supervisor { entries: Vec::with_capacity(specs.len()), stopping: false };
        for spec in specs {
            match spawn(&spec, 1) {
                Ok(child) => {
                    let pid = child.id();
                    sup.entries.push(Entry {
                        spec,
                        child: Some(child),
                        state: ServiceState::Running { pid },
                        incarnation: 1,
                        recent: VecDeque::new(),
                        in_a_row: 0,
                        started_at: Instant::now(),
                    });
                }
                Err(error) => {
                    sup.stop_all(Duration::from_secs(3));
                    return Err(StartError { service: spec.name, error });
                }
            }
        }
        Ok(sup)
    }

    /// Reaps the processes that ended, applies their policies and starts the
    /// restarts that are due at `now`. Never blocks.
    pub fn poll(&mut self, now: Instant) -> Vec<Event> {
        let mut events = Vec::new();
        let stopping = self.stopping;
        for e in &mut self.entries {
            if let Some(child) = &mut e.child {
                let status = match child.try_wait() {
                    Ok(Some(s)) => s,
                    _ => continue,
                };
                e.child = None;
                if stopping {
                    e.state = ServiceState::Stopped { status: Some(status) };
                    continue;
                }
                events.push(Event::Exited { service: e.spec.name.clone(), status, incarnation: e.incarnation });
                Self::after_exit(e, Some(status), now, &mut events);
            }
            if let ServiceState::Restarting { at } = e.state {
                if stopping || now < at {
                    continue;
                }
                let incarnation = e.incarnation + 1;
                match spawn(&e.spec, incarnation) {
                    Ok(child) => {
                        let pid = child.id();
                        e.child = Some(child);
                        e.incarnation = incarnation;
                        e.started_at = now;
                        e.state = ServiceState::Running { pid };
                        events.push(Event::Restarted { service: e.spec.name.clone(), pid, incarnation });
                    }
                    Err(error) => {
                        events.push(Event::SpawnFailed { service: e.spec.name.clone(), error });
                        Self::after_exit(e, None, now, &mut events);
                    }
                }
            }
        }
        events
    }

    /// The policy's decision after a process ended (`None`: it could not be
    /// started).
    fn after_exit(e: &mut Entry, status: Option<ExitStatus>, now: Instant, events: &mut Vec<Event>) {
        let p = e.spec.policy;
        let failed = status.map(|s| !s.success()).unwrap_or(true);
        let how = status.map(|s| describe_status(&s)).unwrap_or_else(|| "could not be started".into());
        let wanted = match p.restart {
            Restart::Always => true,
            Restart::OnFailure => failed,
            Restart::Never => false,
        };
        let name = e.spec.name.clone();
        if !wanted {
            e.state = ServiceState::Down { status };
            if failed {
                if p.critical {
                    events.push(Event::CriticalFailure { service: name, reason: how });
                } else {
                    events.push(Event::GaveUp { service: name, reason: format!("{how}; restart = \"never\"") });
                }
            }
            return;
        }
        while e.recent.front().is_some_and(|&t| now.duration_since(t) > p.budget.window) {
            e.recent.pop_front();
        }
        if e.recent.len() as u32 >= p.budget.restarts {
            e.state = ServiceState::Down { status };
            let reason = format!(
                "{how}; {} restarts within {} s already (max_restarts = {})",
                e.recent.len(),
                p.budget.window.as_secs_f64(),
                p.budget.restarts
            );
            if p.critical {
                events.push(Event::CriticalFailure { service: name, reason });
            } else {
                events.push(Event::GaveUp { service: name, reason });
            }
            return;
        }
        if now.duration_since(e.started_at) >= p.budget.window {
            e.in_a_row = 0;
        }
        e.in_a_row += 1;
        e.recent.push_back(now);
        let delay = p.backoff.delay(e.in_a_row);
        e.state = ServiceState::Restarting { at: now + delay };
        events.push(Event::RestartScheduled { service: name, attempt: e.in_a_row, delay });
    }

    /// Sends `sig` to the running process of `service`; false if it has none.
    pub fn signal(&self, service: &str, sig: i32) -> bool {
        match self.entries.iter().find(|e| e.spec.name == service).and_then(|e| e.child.as_ref()) {
            Some(child) => {
                kill(child, sig);
                true
            }
            None => false,
        }
    }

    /// The running process id of `service`.
    pub fn pid(&self, service: &str) -> Option<u32> {
        self.entries.iter().find(|e| e.spec.name == service).and_then(|e| e.child.as_ref()).map(|c| c.id())
    }

    /// Where `service` stands.
    pub fn state(&self, service: &str) -> Option<ServiceState> {
        self.entries.iter().find(|e| e.spec.name == service).map(|e| e.state)
    }

    /// Restarts of each service so far, in start order.
    pub fn restarts(&self) -> Vec<(&str, u32)> {
        self.entries.iter().map(|e| (e.spec.name.as_str(), e.incarnation - 1)).collect()
    }

    /// Whether no service has a process or a restart pending.
    pub fn all_down(&self) -> bool {
        self.entries.iter().all(|e| e.child.is_none() && !matches!(e.state, ServiceState::Restarting { .. }))
    }

    /// Stops the set: no more restarts, SIGTERM to every process, SIGKILL to
    /// those still running after `grace`; returns once every process is
    /// reaped.
    pub fn stop_all(&mut self, grace: Duration) {
        self.stopping = true;
        for e in &mut self.entries {
            if let ServiceState::Restarting { .. } = e.state {
                e.state = ServiceState::Stopped { status: None };
            }
            if let Some(c) = &e.child {
                kill(c, libc::SIGTERM);
            }
        }
        let until = Instant::now() + grace;
        while Instant::now() < until && self.entries.iter().any(|e| e.child.is_some()) {
            self.poll(Instant::now());
            std::thread::sleep(Duration::from_millis(10));
        }
        for e in &mut self.entries {
            if let Some(mut c) = e.child.take() {
                kill(&c, libc::SIGKILL);
                e.state = ServiceState::Stopped { status: c.wait().ok() };
            }
        }
    }
}

impl Drop for Supervisor {
    /// No process outlives its supervisor.
    fn drop(&mut self) {
        if self.entries.iter().any(|e| e.child.is_some()) {
            self.stop_all(Duration::from_secs(2));
        }
    }
}
