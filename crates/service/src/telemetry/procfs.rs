//! What the kernel says about a process: resident memory, its high-water
//! mark and CPU time (`/proc/PID/status`, `/proc/PID/stat`).

use serde::Serialize;

/// A process's memory and CPU time.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct ProcStats {
    /// Resident set size (KiB, VmRSS).
    pub rss_kib: u64,
    /// Its high-water mark (KiB, VmHWM).
    pub hwm_kib: u64,
    /// User + system CPU time (s).
    pub cpu_s: f64,
}

/// `pid`'s figures, or `None` when it is gone (or /proc is not there).
pub fn proc_stats(pid: u32) -> Option<ProcStats> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let kib = |key: &str| {
        status
            .lines()
            .find_map(|l| l.strip_prefix(key))
            .and_then(|v| v.split_whitespace().next())
            .and_then(|v| v.parse::<u64>().ok())
    };
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The command name (field 2) is in parentheses and may hold spaces:
    // count the fields after its closing one (field 3, the state, first).
    let rest = &stat[stat.rfind(')')? + 1..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| fields.get(i).and_then(|v| v.parse::<u64>().ok());
    // SAFETY: sysconf has no preconditions.
    let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) }.max(1) as f64;
    // utime and stime are fields 14 and 15.
    let cpu = (ticks(11)? + ticks(12)?) as f64 / hz;
    Some(ProcStats { rss_kib: kib("VmRSS:")?, hwm_kib: kib("VmHWM:").unwrap_or(0), cpu_s: cpu })
}
