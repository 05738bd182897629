//! The one-way hop across two iceoryx2 domains joined by zenoh on localhost
//! TCP (issue 18), for each carrier, interleaved on the same runs:
//!
//! * `bridge`: two `horizon-bridge` processes (`--side robot` in domain A,
//!   `--side planner` in domain B);
//! * `tunnel`: two `iox2-link-tunnel-zenoh` processes (iceoryx2's own link
//!   tunnel 0.10.0, `cargo install iceoryx2-integrations-zenoh-link-tunnel-cli
//!   --version 0.10.0`), each with its domain's `config/iceoryx2.toml` in its
//!   working directory, `--poll 1` (its finest) and `--reactive`.
//!
//! In each round and carrier this process publishes a 1 kHz `JointState`
//! stream on `arm/state` in domain A and a 100 Hz `Horizon` (157 kB) on
//! `plan/horizon` in domain B, and receives each in the other domain on a
//! yield-spinning thread; the hop is receive − `header.publish_ns`, both
//! CLOCK_MONOTONIC of this one machine. The first second of each run
//! (discovery, connection) is not recorded. Prints one JSON object per
//! (round, carrier, topic) on stderr and the merged table on stdout.
//!
//! Usage: cargo run -p horizon-bench --example bridge_hop -- [ROUNDS] [SECONDS] [CARRIERS]
//! (defaults 3, 10, `bridge,tunnel`; e.g. `bridge,bridge@20,tunnel`); `BRIDGE_BIN` (default
//! target/debug/horizon-bridge) and `TUNNEL_BIN` (default
//! /tmp/iox2tunnel/bin/iox2-link-tunnel-zenoh) name the carriers;
//! `bridge@US` is the bridge with `--poll-us US`; `BRIDGE_ZENOH` passes one `--zenoh KEY=JSON5`.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use horizon_messages::domain::{config_text, load};
use horizon_messages::iceoryx2::config::Config;
use horizon_messages::{self as msg, monotonic_ns, Header, Horizon, JointState, Message, Qos, ServiceNames};
use horizon_rt::hdrhistogram::Histogram;
use horizon_rt::Latency;

const WARMUP_NS: u64 = 1_000_000_000;

struct Domain {
    dir: PathBuf,
    file: PathBuf,
    config: Config,
}

fn domain(root: &Path, tag: &str) -> Domain {
    let dir = root.join(tag);
    std::fs::create_dir_all(dir.join("config")).unwrap();
    // The same file twice: HORIZON_IOX2_CONFIG for the bridge, the working
    // directory's config/iceoryx2.toml for the tunnel (iceoryx2's lookup).
    let file = dir.join("config").join("iceoryx2.toml");
    std::fs::write(&file, config_text(&format!("hz{tag}_"), &dir.join("iox2"))).unwrap();
    let config = load(&file).unwrap();
    Domain { dir, file, config }
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

fn spawn_bridge(
    bin: &str,
    d: &Domain,
    side: &str,
    run: &str,
    link: (&str, String),
    secs: u64,
    poll: Option<&str>,
) -> Child {
    let summary = std::fs::File::create(d.dir.join("bridge.json")).unwrap();
    Command::new(bin)
        .env(msg::domain::CONFIG_ENV, &d.file)
        .args(["--side", side, "--run-id", run, "--duration", &(secs + 5).to_string(), link.0, &link.1])
        .args(poll.map(|p| vec!["--poll-us".to_string(), p.to_string()]).unwrap_or_default())
        .args(std::env::var("BRIDGE_ZENOH").map(|z| vec!["--zenoh".to_string(), z]).unwrap_or_default())
        .stdout(summary)
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap_or_else(|e| panic!("{bin}: {e}"))
}

fn spawn_tunnel(bin: &str, d: &Domain, run: &str, link: (&str, String)) -> Child {
    let zc = d.dir.join("zenoh.json5");
    std::fs::write(
        &zc,
        format!(
            "{{ mode: \"peer\", {}: {{ endpoints: [\"{}\"] }}, scouting: {{ multicast: {{ enabled: false }}, gossip: {{ enabled: false }} }} }}",
            link.0.trim_start_matches("--"),
            link.1
        ),
    )
    .unwrap();
    Command::new(bin)
        .current_dir(&d.dir)
        .args([
            "--zenoh-config",
            zc.to_str().unwrap(),
            "--poll",
            "1",
            "--reactive",
            "--allow",
            &format!("horizon/{run}/*"),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap_or_else(|e| panic!("{bin}: {e}"))
}

/// CPU seconds (user + system) the process has used so far.
fn cpu_s(c: &Child) -> f64 {
    let stat = std::fs::read_to_string(format!("/proc/{}/stat", c.id())).unwrap_or_default();
    // Fields after the command's closing parenthesis; utime and stime are the 14th and 15th of the line.
    let rest = stat.rsplit_once(')').map(|(_, r)| r).unwrap_or("");
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) } as f64;
    (ticks(11) + ticks(12)) / hz
}

fn stop(mut c: Child) {
    unsafe { libc::kill(c.id() as i32, libc::SIGTERM) };
    for _ in 0..100 {
        if let Ok(Some(_)) = c.try_wait() {
            return;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = c.kill();
    let _ = c.wait();
}

/// (state hops, horizon hops, states sent, horizons sent) of one run.
fn measure(a: &Domain, b: &Domain, run: &str, secs: u64) -> (Histogram<u64>, Histogram<u64>, u64, u64) {
    let names = ServiceNames::new(run).unwrap();
    let done = Arc::new(AtomicBool::new(false));
    let t0 = monotonic_ns();
    let end = t0 + WARMUP_NS + secs * 1_000_000_000;
    // The receivers: state in B, horizon in A.
    let rx = {
        let (ca, cb, names, done) = (a.config.clone(), b.config.clone(), names.clone(), done.clone());
        std::thread::spawn(move || {
            let na = msg::node_in::<msg::Ipc>(&ca, "bench-rx", &names).unwrap();
            let nb = msg::node_in::<msg::Ipc>(&cb, "bench-rx", &names).unwrap();
            let ss = msg::open_service::<JointState>(&nb, &names, JointState::QOS).unwrap();
            let hs = msg::open_service::<Horizon>(&na, &names, Qos::LATEST_VALUE).unwrap();
            let sub_s = msg::subscriber(&ss, JointState::QOS).unwrap();
            let sub_h = msg::subscriber(&hs, Qos::LATEST_VALUE).unwrap();
            let (mut ls, mut lh) = (Latency::new("state"), Latency::new("horizon"));
            while !done.load(Ordering::Relaxed) {
                while let Ok(Some(s)) = sub_s.receive() {
                    let now = monotonic_ns();
                    if s.header.publish_ns > t0 + WARMUP_NS {
                        ls.record_since(s.header.publish_ns, now);
                    }
                }
                while let Ok(Some(h)) = sub_h.receive() {
                    let now = monotonic_ns();
                    if h.header.publish_ns > t0 + WARMUP_NS {
                        lh.record_since(h.header.publish_ns, now);
                    }
                }
                std::thread::yield_now();
            }
            (ls.hist, lh.hist)
        })
    };
    // The publishers: state in A at 1 kHz, a horizon in B every 10th tick.
    let na = msg::node_in::<msg::Ipc>(&a.config, "bench-tx", &names).unwrap();
    let nb = msg::node_in::<msg::Ipc>(&b.config, "bench-tx", &names).unwrap();
    let ss = msg::open_service::<JointState>(&na, &names, JointState::QOS).unwrap();
    let hs = msg::open_service::<Horizon>(&nb, &names, Qos::LATEST_VALUE).unwrap();
    let pub_s = msg::publisher(&ss).unwrap();
    let pub_h = msg::publisher(&hs).unwrap();
    let (mut sent_s, mut sent_h) = (0u64, 0u64);
    let mut k = 0u64;
    loop {
        let deadline = t0 + k * 1_000_000;
        if deadline > end {
            break;
        }
        horizon_rt::sleep_until(deadline);
        let st = JointState { header: Header::source(k + 1), t: k as f64 * 1e-3, ..Default::default() };
        // Counted as the receiver counts: by the publish stamp.
        let counted = st.header.publish_ns > t0 + WARMUP_NS;
        if msg::publish(&pub_s, st) && counted {
            sent_s += 1;
        }
        if k.is_multiple_of(10) {
            if let Ok(mut s) = msg::loan_horizon(&pub_h) {
                let h = s.payload_mut();
                h.nodes = 2;
                h.header = Header::source(k / 10 + 1);
                let counted = h.header.publish_ns > t0 + WARMUP_NS;
                if s.send().is_ok() && counted {
                    sent_h += 1;
                }
            }
        }
        k += 1;
    }
    std::thread::sleep(Duration::from_millis(200));
    done.store(true, Ordering::Relaxed);
    let (hs_, hh) = rx.join().unwrap();
    (hs_, hh, sent_s, sent_h)
}

fn us(h: &Histogram<u64>, q: f64) -> f64 {
    (h.value_at_quantile(q) as f64 / 1e3 * 10.0).round() / 10.0
}

fn main() {
    let mut a = std::env::args().skip(1);
    let rounds: u32 = a.next().map(|s| s.parse().expect("ROUNDS")).unwrap_or(3);
    let secs: u64 = a.next().map(|s| s.parse().expect("SECONDS")).unwrap_or(10);
    let carriers: Vec<String> =
        a.next().unwrap_or_else(|| "bridge,tunnel".into()).split(',').map(str::to_string).collect();
    let bridge_bin = std::env::var("BRIDGE_BIN").unwrap_or_else(|_| "target/debug/horizon-bridge".into());
    let tunnel_bin =
        std::env::var("TUNNEL_BIN").unwrap_or_else(|_| "/tmp/iox2tunnel/bin/iox2-link-tunnel-zenoh".into());
    let mut merged: Vec<(String, &str, Histogram<u64>, u64)> = Vec::new();
    for round in 1..=rounds {
        for carrier in &carriers {
            let root = std::env::temp_dir().join(format!("hz-bridge-hop-{}-{}", std::process::id(), monotonic_ns()));
            let (da, db) = (domain(&root, "A"), domain(&root, "B"));
            let run = ServiceNames::unique_run_id("hop");
            let port = free_port();
            let listen = ("--listen", format!("tcp/127.0.0.1:{port}"));
            let connect = ("--connect", format!("tcp/127.0.0.1:{port}"));
            let (kind, poll) = match carrier.split_once('@') {
                Some((k, p)) => (k, Some(p)),
                None => (carrier.as_str(), None),
            };
            let (ca, cb) = match kind {
                "bridge" => (
                    spawn_bridge(&bridge_bin, &da, "robot", &run, listen, secs, poll),
                    spawn_bridge(&bridge_bin, &db, "planner", &run, connect, secs, poll),
                ),
                "tunnel" => {
                    (spawn_tunnel(&tunnel_bin, &da, &run, listen), spawn_tunnel(&tunnel_bin, &db, &run, connect))
                }
                other => panic!("carrier {other:?}: expected bridge, bridge@POLL_US or tunnel"),
            };
            std::thread::sleep(Duration::from_millis(500));
            let t_start = monotonic_ns();
            let cpu0 = cpu_s(&ca) + cpu_s(&cb);
            let (hs, hh, sent_s, sent_h) = measure(&da, &db, &run, secs);
            let cpu = cpu_s(&ca) + cpu_s(&cb) - cpu0;
            let wall = (monotonic_ns() - t_start) as f64 * 1e-9;
            eprintln!(
                "{}",
                serde_json::json!({"round": round, "carrier": carrier, "cpu_pct_of_one_core_both_processes": (1000.0 * cpu / wall).round() / 10.0})
            );
            stop(ca);
            stop(cb);
            if kind == "bridge" {
                // The bridges' own figures: pickup (publish → taken, on the
                // sending side) and forwarding (zenoh → published, on the receiving side).
                for d in [&da, &db] {
                    let text = std::fs::read_to_string(d.dir.join("bridge.json")).unwrap_or_default();
                    if let Ok(r) = serde_json::from_str::<serde_json::Value>(text.trim()) {
                        for t in r["topics"].as_array().into_iter().flatten() {
                            if t["forwarded"].as_u64().unwrap_or(0) > 0 {
                                eprintln!(
                                    "{}",
                                    serde_json::json!({"round": round, "bridge": r["side"], "topic": t["topic"],
                                        "direction": t["direction"], "forwarded": t["forwarded"],
                                        "rejected": t["rejected_size"].as_u64().unwrap_or(0) + t["rejected_unpublished"].as_u64().unwrap_or(0),
                                        "latency_us": t["latency_us"]})
                                );
                            }
                        }
                    }
                }
            }
            for (topic, h, sent) in [("state", hs, sent_s), ("horizon", hh, sent_h)] {
                eprintln!(
                    "{}",
                    serde_json::json!({"round": round, "carrier": carrier, "topic": topic, "sent": sent,
                        "received": h.len(), "p50_us": us(&h, 0.5), "p99_us": us(&h, 0.99),
                        "p999_us": us(&h, 0.999), "max_us": (h.max() as f64 / 100.0).round() / 10.0})
                );
                match merged.iter_mut().find(|m| m.0 == *carrier && m.1 == topic) {
                    Some(m) => {
                        m.2.add(&h).unwrap();
                        m.3 += sent;
                    }
                    None => merged.push((carrier.clone(), topic, h, sent)),
                }
            }
            let _ = std::fs::remove_dir_all(&root);
        }
    }
    println!("| carrier | topic | sent | received | p50 µs | p99 µs | p99.9 µs | max µs |");
    println!("|---|---|---|---|---|---|---|---|");
    for (carrier, topic, h, sent) in &merged {
        let rate = if *topic == "state" { "JointState 1 kHz" } else { "Horizon 157 kB 100 Hz" };
        println!(
            "| {carrier} | {rate} | {sent} | {} | {} | {} | {} | {} |",
            h.len(),
            us(h, 0.5),
            us(h, 0.99),
            us(h, 0.999),
            (h.max() as f64 / 100.0).round() / 10.0
        );
        let _ = topic;
    }
}
