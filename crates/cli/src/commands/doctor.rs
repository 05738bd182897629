//! `horizon doctor`: is this machine ready for horizon's real-time loop?
//! Each check says ok, warn or fail, the value found and the fix; the
//! granted items (SCHED_FIFO, pinning, mlockall) are tried, not inferred;
//! and a 1 kHz bare `clock_nanosleep` loop measures the wake-up lateness
//! floor, beside `cyclictest` when it is installed.

use std::process::Command;

use horizon_rt::{apply, floor_loop, RtConfig};
use serde_json::{json, Value};

use crate::exit;
use crate::limits::whole;

/// `horizon doctor`'s command line.
#[derive(clap::Args, Debug)]
#[command(
    about = "Check this machine's real-time readiness (kernel, CPUs, limits, grants, jitter)",
    long_about = "Check this machine's real-time readiness for horizon's 1 kHz loop: the kernel's \
preemption model, isolcpus / nohz_full / rcu_nocbs on the kernel command line, the cpufreq \
governor, SMT, RT throttling (sched_rt_runtime_us), RLIMIT_RTPRIO and RLIMIT_MEMLOCK, whether \
SCHED_FIFO, pinning and mlockall are actually granted (tried on a thread), the clock source, \
free space in /dev/shm and leftover iceoryx2 resources of dead processes. Then a bare 1 kHz \
clock_nanosleep loop (SCHED_FIFO 80 on the last CPU where granted) measures the wake-up \
lateness floor, with cyclictest (Debian rt-tests) beside it when it is installed.\n\n\
Each check prints ok, warn or fail, the value found and the fix.\n\n\
Examples:\n  \
horizon doctor\n  \
horizon doctor --json --ticks 5000\n\n\
Exit status: 0 no check failed (warnings allowed); 1 a check failed; 2 a bad command line."
)]
pub struct Args {
    /// Print exactly one JSON object on stdout (`checks`, `jitter`).
    #[arg(long)]
    pub json: bool,
    /// Ticks of the 1 kHz jitter loop (and of cyclictest), 100-600000.
    #[arg(long, default_value_t = 2000, allow_hyphen_values = true,
          value_parser = whole::<u64>(100, 600_000, "a tick count"))]
    pub ticks: u64,
}

/// One check's verdict.
struct Check {
    name: &'static str,
    status: &'static str,
    value: String,
    fix: String,
}

fn check(name: &'static str, status: &'static str, value: impl Into<String>, fix: impl Into<String>) -> Check {
    Check { name, status, value: value.into(), fix: fix.into() }
}

fn read(path: &str) -> Option<String> {
    std::fs::read_to_string(path).ok().map(|s| s.trim().to_string())
}

fn kernel() -> Check {
    let version = read("/proc/sys/kernel/version").unwrap_or_default();
    let rt = read("/sys/kernel/realtime").as_deref() == Some("1") || version.contains("PREEMPT_RT");
    if rt {
        check("kernel_preemption", "ok", format!("PREEMPT_RT ({version})"), "")
    } else {
        let model = if version.contains("PREEMPT_DYNAMIC") {
            "PREEMPT_DYNAMIC"
        } else if version.contains("PREEMPT") {
            "PREEMPT"
        } else {
            "not preemptible"
        };
        check(
            "kernel_preemption",
            "warn",
            format!("{model} ({version})"),
            "a PREEMPT_RT kernel bounds wake-up latency (Debian: apt install linux-image-rt-amd64)",
        )
    }
}

fn cmdline() -> Vec<Check> {
    let line = read("/proc/cmdline").unwrap_or_default();
    ["isolcpus", "nohz_full", "rcu_nocbs"]
        .into_iter()
        .map(|key| {
            let found = line.split_whitespace().find(|w| w.starts_with(&format!("{key}=")));
            match found {
                Some(w) => check(key, "ok", w, ""),
                None => check(
                    key,
                    "warn",
                    "not on the kernel command line",
                    format!("add {key}=N (the controller's core, 1 in ops/graph.toml) to GRUB_CMDLINE_LINUX"),
                ),
            }
        })
        .collect()
}

fn governor() -> Check {
    let mut govs: Vec<String> = Vec::new();
    if let Ok(dir) = std::fs::read_dir("/sys/devices/system/cpu") {
        for e in dir.flatten() {
            let name = e.file_name().to_string_lossy().to_string();
            if name.starts_with("cpu") && name[3..].chars().all(|c| c.is_ascii_digit()) && name.len() > 3 {
                if let Some(g) = read(&format!("/sys/devices/system/cpu/{name}/cpufreq/scaling_governor")) {
                    govs.push(g);
                }
            }
        }
    }
    govs.sort();
    govs.dedup();
    match govs.as_slice() {
        [] => check(
            "cpufreq_governor",
            "warn",
            "not exposed (a VM, or no cpufreq driver)",
            "on bare metal: set the performance governor (cpupower frequency-set -g performance)",
        ),
        [g] if g == "performance" => check("cpufreq_governor", "ok", "performance", ""),
        g => check("cpufreq_governor", "warn", g.join(","), "cpupower frequency-set -g performance"),
    }
}

fn smt() -> Check {
    match read("/sys/devices/system/cpu/smt/active").as_deref() {
        Some("0") => check("smt", "ok", "off", ""),
        Some("1") => check("smt", "warn", "on", "a sibling hyperthread shares the controller's core: echo off > /sys/devices/system/cpu/smt/control, or isolate both siblings"),
        _ => check("smt", "ok", "not reported (no SMT)", ""),
    }
}

fn rt_throttling() -> Check {
    match read("/proc/sys/kernel/sched_rt_runtime_us") {
        Some(v) if v == "-1" => check("sched_rt_runtime_us", "ok", "-1 (no RT throttling)", ""),
        Some(v) => check("sched_rt_runtime_us", "warn", format!("{v} µs of every sched_rt_period_us"), "RT throttling stops a SCHED_FIFO thread that never sleeps; horizon's loops sleep, so this is only a safety net: sysctl kernel.sched_rt_runtime_us=-1 to disable it"),
        None => check("sched_rt_runtime_us", "warn", "not readable", "check /proc/sys/kernel/sched_rt_runtime_us"),
    }
}

fn rlimit(resource: libc::__rlimit_resource_t) -> (u64, u64) {
    let mut r = libc::rlimit { rlim_cur: 0, rlim_max: 0 };
    // SAFETY: getrlimit writes one rlimit into the pointed-to local.
    unsafe { libc::getrlimit(resource, &mut r) };
    (r.rlim_cur, r.rlim_max)
}

fn show_limit(v: u64) -> String {
    if v == libc::RLIM_INFINITY {
        "unlimited".into()
    } else {
        v.to_string()
    }
}

fn limits(euid: u32) -> Vec<Check> {
    let (rtprio, _) = rlimit(libc::RLIMIT_RTPRIO);
    let (memlock, _) = rlimit(libc::RLIMIT_MEMLOCK);
    let root = euid == 0;
    vec![
        if root || rtprio >= 80 {
            check(
                "rlimit_rtprio",
                "ok",
                format!("{}{}", show_limit(rtprio), if root { " (root: not needed)" } else { "" }),
                "",
            )
        } else {
            check("rlimit_rtprio", "warn", show_limit(rtprio), "allow priority 80: `@realtime - rtprio 99` in /etc/security/limits.d/ and add the user to the group, or run as root / with CAP_SYS_NICE")
        },
        if root || memlock == libc::RLIM_INFINITY {
            check(
                "rlimit_memlock",
                "ok",
                format!("{}{}", show_limit(memlock), if root { " (root: not needed)" } else { "" }),
                "",
            )
        } else {
            check("rlimit_memlock", "warn", format!("{} bytes", show_limit(memlock)), "allow mlockall: `@realtime - memlock unlimited` in /etc/security/limits.d/, or run as root / with CAP_IPC_LOCK")
        },
    ]
}

fn clocksource() -> Check {
    let cs = read("/sys/devices/system/clocksource/clocksource0/current_clocksource").unwrap_or_default();
    match cs.as_str() {
        "tsc" | "kvm-clock" | "arch_sys_counter" => check("clocksource", "ok", cs, ""),
        "" => check("clocksource", "warn", "not readable", "check /sys/devices/system/clocksource/clocksource0"),
        other => check("clocksource", "warn", other, "a slow clock source (hpet, acpi_pm) makes every clock read costly; prefer tsc (tsc=reliable on the kernel command line)"),
    }
}

fn shm() -> Check {
    let mut st: libc::statvfs = unsafe { std::mem::zeroed() };
    let path = c"/dev/shm";
    // SAFETY: statvfs writes one statvfs into the pointed-to local.
    let ok = unsafe { libc::statvfs(path.as_ptr(), &mut st) } == 0;
    if !ok {
        return check("dev_shm_free", "fail", "/dev/shm missing", "iceoryx2 needs a tmpfs at /dev/shm");
    }
    let free = st.f_bavail as u64 * st.f_frsize as u64;
    let mib = free / (1 << 20);
    // One run's services are a few MiB (the horizon topic's segment is the largest).
    if mib >= 256 {
        check("dev_shm_free", "ok", format!("{mib} MiB"), "")
    } else {
        check(
            "dev_shm_free",
            "warn",
            format!("{mib} MiB"),
            "iceoryx2's shared memory lives in /dev/shm: free it or mount a larger tmpfs",
        )
    }
}

fn leftovers() -> Check {
    let dead = horizon_messages::dead_nodes();
    if dead == 0 {
        check("iceoryx2_leftovers", "ok", "no dead nodes", "")
    } else {
        check(
            "iceoryx2_leftovers",
            "warn",
            format!("{dead} dead nodes"),
            "their resources are cleaned at the next `horizon run` (iceoryx2's dead-node cleanup)",
        )
    }
}

/// Tries the real-time grants on a thread of their own and measures the
/// bare 1 kHz sleep floor there.
fn grants_and_jitter(ticks: u64) -> (Vec<Check>, Value, horizon_rt::RtReport) {
    let cpus = horizon_rt::online_cpus();
    let cfg = RtConfig { core: Some(cpus.saturating_sub(1)), priority: Some(80), lock_memory: true, prefault_stack: 0 };
    let (report, stats) = std::thread::spawn(move || {
        let report = apply(&cfg);
        let stats = floor_loop(1_000_000, 0, ticks);
        (report, stats)
    })
    .join()
    .expect("the jitter thread does not panic");
    let grant = |name: &'static str, g: &horizon_rt::Grant, fix: &str| {
        if g.granted {
            check(name, "ok", g.detail.clone(), "")
        } else {
            check(name, "fail", g.detail.clone(), fix)
        }
    };
    let checks = vec![
        grant(
            "sched_fifo",
            &report.sched_fifo,
            "run as root, with CAP_SYS_NICE, or raise RLIMIT_RTPRIO (see rlimit_rtprio)",
        ),
        grant("pinning", &report.affinity, "sched_setaffinity was refused: check the cgroup's cpuset"),
        grant(
            "mlockall",
            &report.mlockall,
            "run as root, with CAP_IPC_LOCK, or raise RLIMIT_MEMLOCK (see rlimit_memlock)",
        ),
    ];
    let s = stats.lateness.summary();
    let jitter = json!({
        "p50_us": s.p50, "p99_us": s.p99, "p999_us": s.p999, "max_us": s.max, "ticks": s.count,
        "loop": format!("clock_nanosleep(TIMER_ABSTIME) at 1 kHz on CPU {}{}", cpus.saturating_sub(1),
            if report.sched_fifo.granted { ", SCHED_FIFO 80" } else { ", SCHED_OTHER" }),
    });
    (checks, jitter, report)
}

/// `cyclictest` beside our loop, when installed: its min/avg/max (µs).
fn cyclictest(ticks: u64) -> Value {
    let Ok(out) = Command::new("cyclictest")
        .args(["-q", "-m", "-n", "-p", "80", "-i", "1000", "-l", &ticks.to_string(), "-t", "1"])
        .output()
    else {
        return Value::Null;
    };
    let text = String::from_utf8_lossy(&out.stdout);
    let field = |key: &str| -> Option<f64> {
        let i = text.find(key)? + key.len();
        text[i..].split_whitespace().next()?.parse().ok()
    };
    json!({ "min_us": field("Min:"), "avg_us": field("Avg:"), "max_us": field("Max:"), "command": format!("cyclictest -q -m -n -p 80 -i 1000 -l {ticks} -t 1") })
}

/// Runs `horizon doctor`; returns the exit status.
pub fn run(args: &Args) -> u8 {
    // iceoryx2 logs to the console; keep it to errors unless IOX2_LOG_LEVEL says otherwise.
    horizon_messages::iceoryx2::prelude::set_log_level_from_env_or(
        horizon_messages::iceoryx2::prelude::LogLevel::Error,
    );
    // SAFETY: geteuid has no failure mode.
    let euid = unsafe { libc::geteuid() };
    let mut checks = vec![kernel()];
    checks.extend(cmdline());
    checks.push(governor());
    checks.push(smt());
    checks.push(rt_throttling());
    checks.extend(limits(euid));
    if !args.json {
        eprintln!(
            "horizon doctor: measuring the 1 kHz sleep floor ({} ticks, {:.1} s)…",
            args.ticks,
            args.ticks as f64 * 1e-3
        );
    }
    let (grants, mut jitter, _) = grants_and_jitter(args.ticks);
    checks.extend(grants);
    checks.push(clocksource());
    checks.push(shm());
    checks.push(leftovers());
    // Null when it cannot be started (not installed).
    jitter["cyclictest"] = cyclictest(args.ticks);
    let failed = checks.iter().any(|c| c.status == "fail");
    if args.json {
        let list: Vec<Value> = checks
            .iter()
            .map(|c| json!({ "name": c.name, "status": c.status, "value": c.value, "fix": c.fix }))
            .collect();
        println!("{}", json!({ "checks": list, "jitter": jitter }));
    } else {
        for c in &checks {
            println!("{:<5} {:<20} {}", c.status, c.name, c.value);
            if !c.fix.is_empty() {
                println!("      {:<20} fix: {}", "", c.fix);
            }
        }
        let f = |v: &Value| v.as_f64().map(|x| format!("{x:.1}")).unwrap_or_else(|| "-".into());
        println!(
            "jitter ({}): p50 {} µs, p99 {} µs, p99.9 {} µs, max {} µs over {} ticks",
            jitter["loop"].as_str().unwrap_or(""),
            f(&jitter["p50_us"]),
            f(&jitter["p99_us"]),
            f(&jitter["p999_us"]),
            f(&jitter["max_us"]),
            jitter["ticks"]
        );
        match &jitter["cyclictest"] {
            Value::Null => {
                println!("cyclictest: not installed (Debian: apt install rt-tests) — our loop's figures stand alone")
            }
            c => println!(
                "cyclictest beside it: min {} µs, avg {} µs, max {} µs",
                f(&c["min_us"]),
                f(&c["avg_us"]),
                f(&c["max_us"])
            ),
        }
    }
    if failed {
        exit::FAILED
    } else {
        0
    }
}
