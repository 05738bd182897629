//! The controller under a stand-in for systemd: started with `NOTIFY_SOCKET`
//! (a unix datagram socket this test binds) and `WATCHDOG_USEC`, as a
//! `Type=notify` unit with `WatchdogSec=` starts it, and with its epoch from
//! an `--epoch-file` as the units of `horizon deploy systemd` give it. It
//! must send `READY=1` (once its deadline loop runs), `WATCHDOG=1` kicks
//! while the loop runs, `STOPPING=1` at the end and nothing after, finish
//! its run and leave no iceoryx2 resources behind.
//!
//! One process, no plant: the controller brakes without a state, its loop
//! runs all the same. Judged by the order and kinds of the messages, never
//! by their times.

mod common;

use std::os::unix::net::UnixDatagram;
use std::process::Command;

use horizon_messages::{self as msg, ServiceNames};

#[test]
fn controller_notifies_ready_then_kicks_its_watchdog_while_its_loop_runs() {
    let bin = common::target_dir().join("horizon-controller");
    assert!(bin.is_file(), "{} not built (cargo test --workspace builds it)", bin.display());
    let dir = std::env::temp_dir().join(format!("horizon-notify-ctl-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let sock_path = dir.join("notify.sock");
    let sock = UnixDatagram::bind(&sock_path).unwrap();
    // Read as systemd does, while the controller runs: a full queue (10
    // datagrams by default) would block its notifier's sends.
    sock.set_read_timeout(Some(std::time::Duration::from_millis(100))).unwrap();
    let done = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let reader = {
        let done = done.clone();
        std::thread::spawn(move || {
            let mut got = Vec::new();
            let mut buf = [0u8; 512];
            loop {
                match sock.recv(&mut buf) {
                    Ok(n) => got.push(String::from_utf8_lossy(&buf[..n]).trim().to_string()),
                    Err(_) if done.load(std::sync::atomic::Ordering::Acquire) => return got,
                    Err(_) => {}
                }
            }
        })
    };
    // Run time 0 half a second ahead, as the epoch unit writes it.
    let epoch_file = dir.join("epoch");
    std::fs::write(&epoch_file, format!("{}\n", msg::monotonic_ns() + 500_000_000)).unwrap();

    let run = ServiceNames::new(&ServiceNames::unique_run_id("notify")).unwrap();
    let out = Command::new(&bin)
        .args(["--experiment", "builtin:safe", "--run-id", run.run_id(), "--duration", "3"])
        .arg("--epoch-file")
        .arg(&epoch_file)
        .args(["--floor-ticks", "0", "--no-floor-companion"])
        .env("NOTIFY_SOCKET", &sock_path)
        // A 200 ms watchdog: a look every 100 ms over a 3 s loop.
        .env("WATCHDOG_USEC", "200000")
        .env_remove("WATCHDOG_PID")
        .current_dir(common::repo())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "controller failed: {stderr}");
    let summary: serde_json::Value = String::from_utf8_lossy(&out.stdout)
        .lines()
        .rev()
        .find_map(|l| serde_json::from_str(l.trim()).ok())
        .unwrap_or_else(|| panic!("no summary line; stderr: {stderr}"));
    assert_eq!(summary["exit"], "duration", "{summary}");

    // The child is gone: whatever it sent is queued; the reader drains it
    // and stops at the first empty read.
    done.store(true, std::sync::atomic::Ordering::Release);
    let got = reader.join().unwrap();
    assert_eq!(got.first().map(String::as_str), Some("READY=1"), "{got:?}");
    assert_eq!(got.last().map(String::as_str), Some("STOPPING=1"), "nothing after STOPPING=1: {got:?}");
    let middle = &got[1..got.len() - 1];
    assert!(!middle.is_empty() && middle.iter().all(|m| m == "WATCHDOG=1"), "kicks while the loop ran: {got:?}");

    assert!(msg::leftover_services(&run).is_empty(), "services left behind");
    assert!(msg::leftover_nodes(&run).is_empty(), "nodes left behind");
    let _ = std::fs::remove_dir_all(&dir);
}
