//! The systemd notifier against a real unix datagram socket standing in for
//! the service manager: `READY=1`, then `WATCHDOG=1` while a fake loop's
//! counter advances, no kick once it stops, `STOPPING=1` at the end, and
//! nothing at all without `NOTIFY_SOCKET`.
//!
//! One test per binary would not be needed for the socket, but the
//! environment is process-wide: this file holds the only test that sets it.
//! Progress is judged by the notifier's own count of looks, never by times.

use std::os::unix::net::UnixDatagram;
use std::time::{Duration, Instant};

use horizon_rt::{Heartbeat, Notifier};

/// Give up on a step after this long (a broken notifier; never hit on a
/// loaded machine: the loops below wait for looks, not for times).
const PATIENCE: Duration = Duration::from_secs(60);

fn messages(sock: &UnixDatagram) -> Vec<String> {
    let mut out = Vec::new();
    let mut buf = [0u8; 512];
    while let Ok(n) = sock.recv(&mut buf) {
        out.push(String::from_utf8_lossy(&buf[..n]).trim().to_string());
    }
    out
}

/// Waits until the notifier has made `more` looks beyond those seen now.
fn wait_looks(n: &Notifier, more: u64, beat: Option<&Heartbeat>) {
    let target = n.looks() + more;
    let start = Instant::now();
    while n.looks() < target {
        assert!(start.elapsed() < PATIENCE, "the notifier made no looks for {PATIENCE:?}");
        if let Some(h) = beat {
            h.beat();
        }
        std::thread::sleep(Duration::from_millis(1));
    }
}

#[test]
fn kicks_only_while_the_loop_advances() {
    // Without NOTIFY_SOCKET: no thread, nothing sent.
    std::env::remove_var("NOTIFY_SOCKET");
    let quiet = Notifier::from_env(Heartbeat::new());
    assert!(!quiet.is_active(), "a notifier without NOTIFY_SOCKET must do nothing");
    quiet.stop();

    let dir = std::env::temp_dir().join(format!("horizon-notify-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("notify.sock");
    let sock = UnixDatagram::bind(&path).unwrap();
    sock.set_nonblocking(true).unwrap();
    std::env::set_var("NOTIFY_SOCKET", &path);
    // 100 ms watchdog: a look every 50 ms.
    std::env::set_var("WATCHDOG_USEC", "100000");
    std::env::set_var("WATCHDOG_PID", std::process::id().to_string());

    let hb = Heartbeat::new();
    let n = Notifier::from_env(hb.clone());
    assert!(n.is_active());
    // The loop has not started: looks send nothing.
    wait_looks(&n, 3, None);
    assert_eq!(messages(&sock), Vec::<String>::new(), "nothing before the first tick");

    // The loop runs: READY=1 first, then watchdog kicks.
    wait_looks(&n, 4, Some(&hb));
    let got = messages(&sock);
    assert_eq!(got.first().map(String::as_str), Some("READY=1"), "{got:?}");
    assert_eq!(got.iter().filter(|m| *m == "READY=1").count(), 1, "{got:?}");
    assert!(got.iter().skip(1).all(|m| m == "WATCHDOG=1"), "{got:?}");
    assert!(got.iter().filter(|m| *m == "WATCHDOG=1").count() >= 2, "kicks while the loop advances: {got:?}");

    // The loop stops: after one more look (which may still see the last
    // beats) the kicks stop.
    wait_looks(&n, 2, None);
    let _ = messages(&sock);
    wait_looks(&n, 4, None);
    assert_eq!(messages(&sock), Vec::<String>::new(), "a stalled loop must not be kicked");

    // It resumes: kicks again.
    wait_looks(&n, 3, Some(&hb));
    assert!(messages(&sock).iter().any(|m| m == "WATCHDOG=1"), "a resumed loop is kicked again");

    n.stop();
    let last = messages(&sock);
    assert_eq!(last.last().map(String::as_str), Some("STOPPING=1"), "{last:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
