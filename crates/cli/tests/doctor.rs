//! `horizon doctor` on this machine: one JSON object with every check named,
//! each ok / warn / fail with a value (and a fix where it is not ok), the
//! jitter loop's percentiles, and an exit status that agrees with the checks.

use std::process::Command;

fn horizon() -> Command {
    Command::new(env!("CARGO_BIN_EXE_horizon"))
}

#[test]
fn doctor_reports_every_check_and_the_jitter_floor() {
    let out = horizon().args(["doctor", "--json", "--ticks", "200"]).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = stdout.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "exactly one JSON object: {stdout}");
    let r: serde_json::Value = serde_json::from_str(lines[0]).unwrap();
    let checks = r["checks"].as_array().unwrap();
    let names: Vec<&str> = checks.iter().map(|c| c["name"].as_str().unwrap()).collect();
    for want in [
        "kernel_preemption",
        "isolcpus",
        "nohz_full",
        "rcu_nocbs",
        "cpufreq_governor",
        "smt",
        "sched_rt_runtime_us",
        "rlimit_rtprio",
        "rlimit_memlock",
        "sched_fifo",
        "pinning",
        "mlockall",
        "clocksource",
        "dev_shm_free",
        "iceoryx2_leftovers",
    ] {
        assert!(names.contains(&want), "{want} missing: {names:?}");
    }
    for c in checks {
        let status = c["status"].as_str().unwrap();
        assert!(["ok", "warn", "fail"].contains(&status), "{c}");
        assert!(!c["value"].as_str().unwrap().is_empty(), "{c}");
        if status != "ok" {
            assert!(!c["fix"].as_str().unwrap().is_empty(), "a {status} says how to fix it: {c}");
        }
    }
    let j = &r["jitter"];
    assert_eq!(j["ticks"], 200, "{j}");
    let (p50, p99, max) = (j["p50_us"].as_f64().unwrap(), j["p99_us"].as_f64().unwrap(), j["max_us"].as_f64().unwrap());
    assert!(0.0 <= p50 && p50 <= p99 && p99 <= max, "{j}");
    let failed = checks.iter().any(|c| c["status"] == "fail");
    assert_eq!(out.status.code(), Some(if failed { 1 } else { 0 }), "{r:#}");
}

#[test]
fn doctor_refuses_a_tick_count_out_of_range() {
    let out = horizon().args(["doctor", "--ticks", "5"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("--ticks") && e.contains("100"), "{e}");
}
