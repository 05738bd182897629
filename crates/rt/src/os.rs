//! What a service asks of the OS for its real-time thread (core pinning,
//! `SCHED_FIFO`, `mlockall`, stack prefaulting, timer slack) and the report
//! of what the kernel granted, read back from the kernel.

use serde::{Deserialize, Serialize};
use serde_json::{json, Value};

/// What a service asks of the OS for its real-time thread.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct RtConfig {
    /// Pin the calling thread to this CPU.
    pub core: Option<usize>,
    /// SCHED_FIFO with this priority (1-99).
    pub priority: Option<i32>,
    /// mlockall(MCL_CURRENT | MCL_FUTURE).
    pub lock_memory: bool,
    /// Bytes of stack to touch so that they are resident (0: none).
    pub prefault_stack: usize,
}

/// One requested item and what the kernel granted.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Grant {
    /// What was asked for (a core, a priority, `true`…), null if nothing.
    pub requested: Value,
    /// Whether the kernel granted it (read back, not assumed).
    pub granted: bool,
    /// What the kernel reports now (e.g. the affinity mask) or the error.
    pub detail: String,
}

impl Grant {
    fn not_requested() -> Grant {
        Grant { requested: Value::Null, granted: false, detail: "not requested".into() }
    }
    /// `{requested, granted, detail}`.
    pub fn to_json(&self) -> Value {
        json!({ "requested": self.requested, "granted": self.granted, "detail": self.detail })
    }
}

/// What was requested and what was granted. Never a reason to abort.
/// Serialised as the `rt` object of every service's summary.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RtReport {
    /// The effective user id (0: root, who may be granted everything).
    pub euid: u32,
    /// Online CPUs of this machine.
    pub cpus_online: usize,
    /// Pinning to one core (`sched_setaffinity`).
    pub affinity: Grant,
    /// `SCHED_FIFO` with a priority.
    pub sched_fifo: Grant,
    /// `mlockall(MCL_CURRENT|MCL_FUTURE)`.
    pub mlockall: Grant,
    /// A 1 ns timer slack (`PR_SET_TIMERSLACK`).
    pub timer_slack: Grant,
    /// Bytes of stack touched so that they are resident.
    pub prefault_stack: Grant,
}

impl RtReport {
    /// The report as JSON (`{euid, cpus_online, affinity, …}`).
    pub fn to_json(&self) -> Value {
        json!({
            "euid": self.euid,
            "cpus_online": self.cpus_online,
            "affinity": self.affinity.to_json(),
            "sched_fifo": self.sched_fifo.to_json(),
            "mlockall": self.mlockall.to_json(),
            "timer_slack": self.timer_slack.to_json(),
            "prefault_stack": self.prefault_stack.to_json(),
        })
    }
    /// Whether everything requested was granted.
    pub fn all_granted(&self) -> bool {
        [&self.affinity, &self.sched_fifo, &self.mlockall, &self.timer_slack, &self.prefault_stack]
            .iter()
            .all(|g| g.requested.is_null() || g.granted)
    }
}

pub(crate) fn errno_string() -> String {
    std::io::Error::last_os_error().to_string()
}

/// The CPUs the calling thread may run on.
pub fn current_affinity() -> Vec<usize> {
    // SAFETY: cpu_set_t is plain data; sched_getaffinity fills it.
    unsafe {
        let mut set: libc::cpu_set_t = core::mem::zeroed();
        if libc::sched_getaffinity(0, core::mem::size_of::<libc::cpu_set_t>(), &mut set) != 0 {
            return Vec::new();
        }
        (0..libc::CPU_SETSIZE as usize).filter(|&c| libc::CPU_ISSET(c, &set)).collect()
    }
}

/// The calling thread's scheduling policy name and priority.
pub fn current_scheduler() -> (String, i32) {
    // SAFETY: plain syscalls on the calling thread.
    unsafe {
        let policy = libc::sched_getscheduler(0);
        let mut p: libc::sched_param = core::mem::zeroed();
        libc::sched_getparam(0, &mut p);
        let name = match policy {
            libc::SCHED_OTHER => "SCHED_OTHER",
            libc::SCHED_FIFO => "SCHED_FIFO",
            libc::SCHED_RR => "SCHED_RR",
            libc::SCHED_BATCH => "SCHED_BATCH",
            libc::SCHED_IDLE => "SCHED_IDLE",
            _ => "other",
        };
        (name.to_string(), p.sched_priority)
    }
}

/// Makes the calling thread a best-effort helper of a real-time one: back
/// to SCHED_OTHER (a thread inherits its creator's SCHED_FIFO priority and
/// would else compete with the loop for its core) and allowed on every
/// online CPU but `avoid` (the loop's own core), when another exists.
/// Returns whether both were granted.
pub fn best_effort_thread(avoid: Option<usize>) -> bool {
    // SAFETY: plain syscalls on the calling thread; pointers are to valid locals.
    unsafe {
        let param: libc::sched_param = core::mem::zeroed();
        let sched = libc::sched_setscheduler(0, libc::SCHED_OTHER, &param) == 0;
        let mut set: libc::cpu_set_t = core::mem::zeroed();
        let cpus = online_cpus();
        for c in (0..cpus).filter(|&c| Some(c) != avoid || cpus == 1) {
            libc::CPU_SET(c, &mut set);
        }
        let affinity = libc::sched_setaffinity(0, core::mem::size_of::<libc::cpu_set_t>(), &set) == 0;
        sched && affinity
    }
}

#[inline(never)]
fn touch_stack(bytes: usize) {
    const CHUNK: usize = 16 * 1024;
    fn rec(left: usize) {
        let mut buf = [0u8; CHUNK];
        // SAFETY: volatile write to a local buffer so it is not optimised out.
        unsafe { core::ptr::write_volatile(buf.as_mut_ptr(), 1) };
        if left > CHUNK {
            rec(left - CHUNK);
        }
        core::hint::black_box(&buf);
    }
    rec(bytes)
}

/// Applies `cfg` to the calling thread and reports what was granted.
pub fn apply(cfg: &RtConfig) -> RtReport {
    // SAFETY: plain syscalls; every pointer passed is to a valid local.
    let euid = unsafe { libc::geteuid() };
    let cpus_online = unsafe { libc::sysconf(libc::_SC_NPROCESSORS_ONLN) }.max(1) as usize;

    let affinity = match cfg.core {
        None => Grant { detail: format!("not requested; allowed {:?}", current_affinity()), ..Grant::not_requested() },
        Some(core) => {
            // Pin with core_affinity, then read the mask back from the kernel.
            let ok = core_affinity::set_for_current(core_affinity::CoreId { id: core });
            let now = current_affinity();
            let granted = ok && now == vec![core];
            let detail =
                if ok { format!("allowed cpus {now:?}") } else { format!("{} (allowed {now:?})", errno_string()) };
            Grant { requested: json!(core), granted, detail }
        }
    };

    // A normal thread's sleeps may be deferred by up to its timer slack
    // (50 µs by default): ask for 1 ns (a SCHED_FIFO thread then has 0).
    let timer_slack = {
        let rc = unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, 1 as libc::c_ulong, 0, 0, 0) };
        let now = unsafe { libc::prctl(libc::PR_GET_TIMERSLACK, 0, 0, 0, 0) };
        Grant { requested: json!(1), granted: rc == 0 && now <= 1, detail: format!("timer slack {now} ns") }
    };

    let sched_fifo = match cfg.priority {
        None => {
            let (p, prio) = current_scheduler();
            Grant { detail: format!("not requested; running {p} {prio}"), ..Grant::not_requested() }
        }
        Some(prio) => {
            // SCHED_FIFO through thread-priority (a realtime policy takes the
            // cross-platform value 1..=99 as the POSIX priority as is).
            use thread_priority::{
                set_thread_priority_and_policy, thread_native_id, RealtimeThreadSchedulePolicy, ThreadPriority,
                ThreadPriorityValue, ThreadSchedulePolicy,
            };
            let err = match u8::try_from(prio).ok().and_then(|p| ThreadPriorityValue::try_from(p).ok()) {
                None => Some(format!("priority {prio} outside 1..=99")),
                Some(v) => set_thread_priority_and_policy(
                    thread_native_id(),
                    ThreadPriority::Crossplatform(v),
                    ThreadSchedulePolicy::Realtime(RealtimeThreadSchedulePolicy::Fifo),
                )
                .err()
                .map(|e| format!("{e:?}")),
            };
            let (p, got) = current_scheduler();
            let granted = p == "SCHED_FIFO" && got == prio;
            let detail = match err {
                Some(e) => format!("{e} (running {p} {got})"),
                None => format!("running {p} {got}"),
            };
            Grant { requested: json!(prio), granted, detail }
        }
    };

    let mlockall = if cfg.lock_memory {
        let rc = unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) };
        if rc == 0 {
            Grant { requested: json!(true), granted: true, detail: "MCL_CURRENT|MCL_FUTURE".into() }
        } else {
            Grant { requested: json!(true), granted: false, detail: errno_string() }
        }
    } else {
        Grant::not_requested()
    };

    let prefault_stack = if cfg.prefault_stack > 0 {
        touch_stack(cfg.prefault_stack);
        Grant { requested: json!(cfg.prefault_stack), granted: true, detail: "touched".into() }
    } else {
        Grant::not_requested()
    };

    RtReport { euid, cpus_online, affinity, sched_fifo, mlockall, timer_slack, prefault_stack }
}

/// The number of online CPUs (`sysconf(_SC_NPROCESSORS_ONLN)`, at least 1).
pub fn online_cpus() -> usize {
    // SAFETY: sysconf has no preconditions.
    let n = unsafe { libc::sysconf(libc::_SC_NPROCESSORS_ONLN) };
    if n >= 1 {
        n as usize
    } else {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    }
}

/// The SCHED_FIFO priority range of this machine
/// (`sched_get_priority_min/max`; 1..=99 on Linux, the POSIX range if
/// the calls fail).
pub fn fifo_priorities() -> (i32, i32) {
    // SAFETY: plain queries with no preconditions.
    let (lo, hi) =
        unsafe { (libc::sched_get_priority_min(libc::SCHED_FIFO), libc::sched_get_priority_max(libc::SCHED_FIFO)) };
    if lo >= 1 && hi >= lo {
        (lo, hi)
    } else {
        (1, 99)
    }
}
