//! One `horizon-bridge` process (the robot's side, in a domain of its own)
//! against this test as its zenoh peer: a state published in the domain
//! arrives over zenoh as its bytes with its header untouched; of three
//! payloads put on `plan/horizon` (10 bytes, a horizon-sized payload with
//! sequence number 0, a sound horizon) only the sound one is published into
//! the domain, and the bridge's summary counts the two others by reason.

use std::process::{Command, Stdio};
use std::time::Duration;

use horizon_messages::domain::{config_text, load};
use horizon_messages::{self as msg, monotonic_ns, Header, Horizon, JointState, Message, Qos, ServiceNames};
use zenoh::Wait;

fn header_bytes(h: &Header) -> [u8; 24] {
    let mut b = [0u8; 24];
    b[..8].copy_from_slice(&h.seq.to_le_bytes());
    b[8..16].copy_from_slice(&h.publish_ns.to_le_bytes());
    b[16..].copy_from_slice(&h.origin_ns.to_le_bytes());
    b
}

#[test]
fn the_bridge_forwards_bytes_unchanged_and_refuses_garbage() {
    let dir = std::env::temp_dir().join(format!("hz-bridge-link-{}-{}", std::process::id(), monotonic_ns()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("iceoryx2.toml");
    std::fs::write(&file, config_text("hzL_", &dir.join("iox2"))).unwrap();
    let domain = load(&file).unwrap();
    let run = ServiceNames::unique_run_id("bridge-link");
    let names = ServiceNames::new(&run).unwrap();
    let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
    let endpoint = format!("tcp/127.0.0.1:{port}");

    let bridge = Command::new(env!("CARGO_BIN_EXE_horizon-bridge"))
        .env(msg::domain::CONFIG_ENV, &file)
        .args(["--side", "robot", "--run-id", &run, "--duration", "0", "--listen", &endpoint])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();

    let mut zc = zenoh::Config::default();
    zc.insert_json5("mode", "\"peer\"").unwrap();
    zc.insert_json5("connect/endpoints", &format!("[\"{endpoint}\"]")).unwrap();
    zc.insert_json5("scouting/multicast/enabled", "false").unwrap();
    let session = zenoh::open(zc).wait().unwrap();
    let states = session.declare_subscriber(names.arm_state()).wait().unwrap();
    let horizons = session.declare_publisher(names.plan_horizon()).wait().unwrap();

    let node = msg::node_in::<msg::Ipc>(&domain, "test", &names).unwrap();
    let ssvc = msg::open_service::<JointState>(&node, &names, JointState::QOS).unwrap();
    let spub = msg::publisher(&ssvc).unwrap();
    let hsvc = msg::open_service::<Horizon>(&node, &names, Qos::LATEST_VALUE).unwrap();
    let hsub = msg::subscriber(&hsvc, Qos::LATEST_VALUE).unwrap();

    // The bridge starts, connects and subscribes: publish until a state arrives.
    let deadline = monotonic_ns() + 30_000_000_000;
    let mut sent: Vec<Header> = Vec::new();
    let got = loop {
        assert!(monotonic_ns() < deadline, "no state crossed the bridge within 30 s");
        let h = Header { seq: sent.len() as u64 + 1, publish_ns: monotonic_ns(), origin_ns: 12345 };
        assert!(msg::publish(&spub, JointState { header: h, n: 2, ..Default::default() }));
        sent.push(h);
        if let Ok(Some(s)) = states.recv_timeout(Duration::from_millis(20)) {
            break s;
        }
    };
    let bytes = got.payload().to_bytes();
    assert_eq!(bytes.len(), core::mem::size_of::<JointState>());
    let head: [u8; 24] = bytes[..24].try_into().unwrap();
    assert!(sent.iter().any(|h| header_bytes(h) == head), "the header crossed unchanged");
    assert_eq!(u64::from_le_bytes(bytes[16..24].try_into().unwrap()), 12345, "origin stamp untouched");

    // Garbage, a never-published horizon, a sound one.
    let size = core::mem::size_of::<Horizon>();
    horizons.put(vec![7u8; 10]).wait().unwrap();
    horizons.put(vec![0u8; size]).wait().unwrap();
    let mut sound = vec![0u8; size];
    let h = Header { seq: 7, publish_ns: 99, origin_ns: 98 };
    sound[..24].copy_from_slice(&header_bytes(&h));
    horizons.put(sound).wait().unwrap();
    let deadline = monotonic_ns() + 10_000_000_000;
    let horizon = loop {
        assert!(monotonic_ns() < deadline, "the sound horizon was not published within 10 s");
        if let (Some(s), _) = msg::drain_latest(&hsub) {
            break s.payload().header;
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    assert_eq!(horizon, h, "published into the domain as it arrived");

    drop(horizons);
    drop(states);
    session.close().wait().unwrap();
    unsafe { libc::kill(bridge.id() as i32, libc::SIGTERM) };
    let out = bridge.wait_with_output().unwrap();
    assert!(out.status.success(), "bridge: {:?}\n{}", out.status, String::from_utf8_lossy(&out.stderr));
    let line = String::from_utf8_lossy(&out.stdout).lines().last().unwrap_or_default().to_string();
    let r: serde_json::Value = serde_json::from_str(&line).unwrap_or_else(|e| panic!("{e}: {line:?}"));
    assert_eq!(r["service"], "bridge");
    assert_eq!(r["exit"], "signal");
    let topic = |t: &str| r["topics"].as_array().unwrap().iter().find(|x| x["topic"] == t).cloned().unwrap();
    let hz = topic("plan/horizon");
    assert_eq!(hz["direction"], "in");
    assert_eq!((hz["received"].as_u64(), hz["forwarded"].as_u64()), (Some(3), Some(1)), "{hz}");
    assert_eq!((hz["rejected_size"].as_u64(), hz["rejected_unpublished"].as_u64()), (Some(1), Some(1)), "{hz}");
    assert_eq!(hz["last_seq"], 7);
    assert_eq!(hz["latency_us"]["count"], 1);
    let st = topic("arm/state");
    assert_eq!(st["direction"], "out");
    let fwd = st["forwarded"].as_u64().unwrap();
    assert!(fwd >= 1 && fwd <= sent.len() as u64 && st["received"].as_u64() == Some(fwd), "{st}");
    assert_eq!(st["failures"], 0);

    drop((spub, ssvc, hsub, hsvc, node));
    assert!(msg::leftover_nodes_in(&domain, &names).is_empty(), "{:?}", msg::leftover_nodes_in(&domain, &names));
    assert!(msg::leftover_services_in(&domain, &names).is_empty());
    let _ = std::fs::remove_dir_all(dir);
}
