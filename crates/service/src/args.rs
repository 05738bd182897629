//! The command line every service shares: the [`CommonArgs`] a service
//! flattens into its parser, the value parsers that bound every number
//! (`expected WHAT in RANGE`, exit 2), and [`Choice`], the parser of a
//! named option (`--schedule`, `--overrun`, `--law`) that lists its values
//! in `--help` and refuses another with `--FLAG: expected A, B or C, got "X"`.

use std::ffi::OsStr;
use std::marker::PhantomData;

use clap::builder::{PossibleValue, TypedValueParser};
use clap::ValueEnum;
use horizon_rt::{fifo_priorities, online_cpus, OverrunPolicy, RtConfig, MS};

/// A named choice parsed by its [`ValueEnum`] spellings (aliases too). On
/// any other value the error names the flag and every choice, as
/// `--FLAG: expected A, B or C, got "X"` (exit 2, before anything is set up).
pub struct Choice<T>(PhantomData<fn() -> T>);

impl<T> Choice<T> {
    /// The parser (for `value_parser = Choice::<T>::new()`).
    pub fn new() -> Choice<T> {
        Choice(PhantomData)
    }
}

impl<T> Default for Choice<T> {
    fn default() -> Self {
        Choice::new()
    }
}

impl<T> Clone for Choice<T> {
    fn clone(&self) -> Self {
        Choice::new()
    }
}

/// The choices' names as prose: `a`, `a or b`, `a, b or c`.
pub fn choices<T: ValueEnum>() -> String {
    let names: Vec<String> =
        T::value_variants().iter().filter_map(|v| v.to_possible_value()).map(|p| p.get_name().to_string()).collect();
    match names.split_last() {
        None => String::new(),
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
    }
}

impl<T: ValueEnum + Clone + Send + Sync + 'static> TypedValueParser for Choice<T> {
    type Value = T;

    fn parse_ref(&self, cmd: &clap::Command, arg: Option<&clap::Arg>, value: &OsStr) -> Result<T, clap::Error> {
        let s = value.to_string_lossy();
        T::from_str(&s, false).map_err(|_| {
            let flag = arg.and_then(|a| a.get_long()).map(|l| format!("--{l}: ")).unwrap_or_default();
            clap::Error::raw(
                clap::error::ErrorKind::InvalidValue,
                format!("{flag}expected {}, got {s:?}\n", choices::<T>()),
            )
            .with_cmd(cmd)
        })
    }

    fn possible_values(&self) -> Option<Box<dyn Iterator<Item = PossibleValue> + '_>> {
        Some(Box::new(T::value_variants().iter().filter_map(|v| v.to_possible_value())))
    }
}

/// The tick schedule of the plant and the controller.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Schedule {
    /// Publish, then busy-poll (bounded) for the answer to it within the tick.
    Poll,
    /// Take whatever the peer published last, at a fixed phase (a tick old).
    Legacy,
}

impl Schedule {
    /// The spelling the summaries write (`poll`, `legacy`).
    pub fn name(&self) -> &'static str {
        match self {
            Schedule::Poll => "poll",
            Schedule::Legacy => "legacy",
        }
    }
}

/// The longest timed run a service (and `horizon run --duration`) accepts:
/// 24 h (s); past a day a run is a deployment: `--duration 0` runs until
/// SIGINT/SIGTERM. Nothing a service keeps grows with the run's length
/// (fixed-size histograms and counters; the plant keeps one trajectory row
/// in memory and streams the rest to `--out`, or not at all with
/// `--no-trajectory`).
pub const MAX_DURATION_S: f64 = 86_400.0;
/// `--epoch-ns` may lie at most this far in the future (ns): `horizon
/// run` sets it 2 s ahead; an epoch an hour away would only hang.
pub const MAX_EPOCH_AHEAD_NS: u64 = 60 * 1_000 * MS;
/// The largest spin margin (µs): one period at 1 kHz.
pub const MAX_SPIN_US: u64 = 1_000;
/// The largest CPU number accepted by the parser; the machine's own count
/// ([`horizon_rt::online_cpus`]) is checked at setup.
pub const MAX_CORE: u64 = 4_095;

/// A number in the flag's messages and `--help`: 86400, 0.5, 1e-12.
pub fn show_number(x: f64) -> String {
    if x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e7) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// A clap `value_parser` for a real-valued flag: a finite number in
/// `[min, max]` (`(min, max]` with `min_open`); anything else is refused
/// with `expected WHAT in RANGE`, which clap prints after the flag's name
/// (exit 2). Pair it with `allow_hyphen_values = true` so that a negative
/// value reaches this message instead of clap's "unexpected argument".
pub fn real(
    min: f64,
    min_open: bool,
    max: f64,
    what: &'static str,
) -> impl Fn(&str) -> Result<f64, String> + Clone + Send + Sync + 'static {
    move |s: &str| {
        let range = format!("{}{}, {}]", if min_open { "(" } else { "[" }, show_number(min), show_number(max));
        let bad = || format!("expected {what} in {range}");
        let x: f64 = s.trim().parse().map_err(|_| bad())?;
        if !x.is_finite() || x < min || (min_open && x <= min) || x > max {
            return Err(bad());
        }
        Ok(x)
    }
}

/// A clap `value_parser` for a whole-number flag in `min..=max`; anything
/// else (a sign, a fraction, too large) is refused with `expected WHAT
/// from MIN to MAX` (exit 2). Pair it with `allow_hyphen_values = true`.
pub fn whole<T>(
    min: u64,
    max: u64,
    what: &'static str,
) -> impl Fn(&str) -> Result<T, String> + Clone + Send + Sync + 'static
where
    T: TryFrom<u64> + Clone + Send + Sync + 'static,
{
    move |s: &str| {
        let bad = || format!("expected {what} from {min} to {max}");
        let x: i128 = s.trim().parse().map_err(|_| bad())?;
        if x < min as i128 || x > max as i128 {
            return Err(bad());
        }
        T::try_from(x as u64).map_err(|_| bad())
    }
}

/// Whether `core` names an online CPU of this machine.
pub fn check_core(core: usize) -> Result<(), String> {
    let n = online_cpus();
    if core >= n {
        return Err(format!("expected a CPU from 0 to {} (this machine has {n} online CPUs), got {core}", n - 1));
    }
    Ok(())
}

/// Whether `priority` is a SCHED_FIFO priority of this machine.
pub fn check_priority(priority: i32) -> Result<(), String> {
    let (lo, hi) = fifo_priorities();
    if !(lo..=hi).contains(&priority) {
        return Err(format!("expected a SCHED_FIFO priority from {lo} to {hi}, got {priority}"));
    }
    Ok(())
}

/// The options every service takes (flatten them into its parser).
#[derive(clap::Args, Debug, Clone)]
pub struct CommonArgs {
    /// Experiment: a TOML file, or `builtin:safe`.
    #[arg(long, default_value = "builtin:safe")]
    pub experiment: String,
    /// Run id: the namespace of this run's services (`horizon/<id>/…`).
    #[arg(long, default_value = "default")]
    pub run_id: String,
    /// Run length (s) after the epoch, in [0, 86400] (24 h); 0: run until
    /// SIGINT or SIGTERM (a long-running set: `horizon up`, systemd units;
    /// memory stays bounded, see docs/realtime.md). Default: the
    /// experiment's `[run] duration`.
    #[arg(long, value_name = "S", allow_hyphen_values = true, value_parser = real(0.0, false, MAX_DURATION_S, "a run length in seconds (0: until SIGINT/SIGTERM)"))]
    pub duration: Option<f64>,
    /// CLOCK_MONOTONIC ns of run time 0, shared by every service of a run,
    /// at most 60 s ahead; default: 200 ms after this process starts.
    #[arg(long, value_name = "NS", allow_hyphen_values = true, value_parser = whole::<u64>(0, u64::MAX, "a CLOCK_MONOTONIC time in ns"))]
    pub epoch_ns: Option<u64>,
    /// Read run time 0 from this file at start instead (one decimal
    /// CLOCK_MONOTONIC ns and a newline, at most 60 s ahead; an epoch in
    /// the past is a restart joining its set): what the systemd units of
    /// `horizon deploy systemd` pass, so that services started or restarted
    /// one by one share the epoch that the set's epoch unit wrote.
    #[arg(long, value_name = "PATH", conflicts_with = "epoch_ns")]
    pub epoch_file: Option<std::path::PathBuf>,
    /// Pin the loop thread to this CPU (0 to the number of online CPUs − 1).
    #[arg(long, value_name = "CPU", allow_hyphen_values = true, value_parser = whole::<usize>(0, MAX_CORE, "a CPU number"))]
    pub core: Option<usize>,
    /// SCHED_FIFO priority of the loop thread (1-99: sched_get_priority_min/max).
    #[arg(long, value_name = "P", allow_hyphen_values = true, value_parser = whole::<i32>(1, 99, "a SCHED_FIFO priority"))]
    pub priority: Option<i32>,
    /// mlockall(MCL_CURRENT|MCL_FUTURE).
    #[arg(long)]
    pub lock_memory: bool,
    /// Spin margin before each deadline (µs, 0-1000).
    #[arg(long, default_value_t = 80, allow_hyphen_values = true, value_parser = whole::<u64>(0, MAX_SPIN_US, "a spin margin in µs"))]
    pub spin_us: u64,
    /// What the loop does when a tick ends after the next deadline.
    #[arg(long, default_value = "skip-missed", value_parser = Choice::<OverrunPolicy>::new())]
    pub overrun: OverrunPolicy,
    /// Directory for histograms (HdrHistogram log), CSV and the JSON summary.
    #[arg(long)]
    pub out: Option<std::path::PathBuf>,
    /// Also append every live-status window's histograms (about one a
    /// second per series) to an HdrHistogram interval log in this directory,
    /// `SERVICE.PID.hlog`, for exact percentiles over any span of windows
    /// (`horizon soak` does). It grows by a few MiB an hour: off by default.
    #[arg(long, value_name = "DIR")]
    pub status_log: Option<std::path::PathBuf>,
}

impl CommonArgs {
    /// What `--core`, `--priority` and `--lock-memory` ask of the OS
    /// (and 256 KiB of stack prefaulted).
    pub fn rt_config(&self) -> RtConfig {
        RtConfig { core: self.core, priority: self.priority, lock_memory: self.lock_memory, prefault_stack: 256 * 1024 }
    }
    /// Run time 0: `--epoch-ns`, else `--epoch-file`'s, else 200 ms after
    /// `start_ns`; an unreadable epoch file is an error naming it.
    pub fn epoch(&self, start_ns: u64) -> Result<u64, String> {
        match (self.epoch_ns, &self.epoch_file) {
            (Some(e), _) => Ok(e),
            (None, Some(f)) => crate::epoch_file::read_epoch_file(f),
            (None, None) => Ok(start_ns + 200 * MS),
        }
    }
    /// The checks that need the machine or the clock: `--core` is an
    /// online CPU, `--priority` a SCHED_FIFO priority of this kernel,
    /// `--epoch-ns` (or the time in `--epoch-file`) at most 60 s ahead of
    /// `start_ns`. (The ranges that need neither are checked by the parser.)
    pub fn check(&self, start_ns: u64) -> Result<(), String> {
        if let Some(core) = self.core {
            check_core(core).map_err(|e| format!("--core: {e}"))?;
        }
        if let Some(p) = self.priority {
            check_priority(p).map_err(|e| format!("--priority: {e}"))?;
        }
        let e = self.epoch(start_ns)?;
        if e > start_ns.saturating_add(MAX_EPOCH_AHEAD_NS) {
            let flag = match &self.epoch_file {
                Some(f) if self.epoch_ns.is_none() => format!("--epoch-file {}", f.display()),
                _ => "--epoch-ns".to_string(),
            };
            return Err(format!(
                "{flag}: expected a CLOCK_MONOTONIC time at most {} s ahead (now {start_ns}), got {e}",
                MAX_EPOCH_AHEAD_NS / (1_000 * MS)
            ));
        }
        Ok(())
    }
    /// The overrun policy (checked by the parser).
    pub fn policy(&self) -> OverrunPolicy {
        self.overrun
    }
    /// The run length: `--duration`, else the experiment's, else `fallback`
    /// (0: until SIGINT/SIGTERM).
    pub fn run_duration(&self, experiment: Option<f64>, fallback: f64) -> f64 {
        self.duration.or(experiment).unwrap_or(fallback)
    }
}
