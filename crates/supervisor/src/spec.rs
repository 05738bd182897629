//! How to start one service's process.

use std::ffi::OsString;
use std::path::PathBuf;

use crate::Policy;

/// Environment variable set on every start of a service: `1` for the first
/// process, `2` for the first restart, and so on, so that a restarted
/// service can tell that it rejoins a running set.
pub const INCARNATION_ENV: &str = "HORIZON_INCARNATION";

/// One supervised service: its name, how to start it, where its output goes
/// and its policy.
#[derive(Clone, Debug)]
pub struct ServiceSpec {
    /// The service's name in the set (`planner`, `controller`, ...).
    pub name: String,
    /// The executable.
    pub program: PathBuf,
    /// Its arguments, the same on every start.
    pub args: Vec<OsString>,
    /// File that receives the process's stdout, appended to on every start
    /// (so the last line of the file is the last process's).
    pub stdout: PathBuf,
    /// File that receives the process's stderr, appended to on every start.
    pub stderr: PathBuf,
    /// What to do when the process ends.
    pub policy: Policy,
}

impl ServiceSpec {
    /// A service with `name`'s default policy ([`Policy::default_for`]).
    pub fn new(
        name: &str,
        program: impl Into<PathBuf>,
        stdout: impl Into<PathBuf>,
        stderr: impl Into<PathBuf>,
    ) -> Self {
        ServiceSpec {
            name: name.to_string(),
            program: program.into(),
            args: Vec::new(),
            stdout: stdout.into(),
            stderr: stderr.into(),
            policy: Policy::default_for(name),
        }
    }

    /// Adds arguments.
    pub fn args<I, S>(mut self, args: I) -> Self
    where
        I: IntoIterator<Item = S>,
        S: Into<OsString>,
    {
        self.args.extend(args.into_iter().map(Into::into));
        self
    }

    /// Replaces the policy.
    pub fn policy(mut self, policy: Policy) -> Self {
        self.policy = policy;
        self
    }
}
