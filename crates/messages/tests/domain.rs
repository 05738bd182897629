//! Two iceoryx2 domains on one machine: a publisher in domain A is invisible
//! to a subscriber in domain B on the same service name, while a second
//! subscriber in A receives it; each domain's resource checks see only its
//! own; a bad config file is refused with the file and the key named.

use std::path::PathBuf;

use horizon_messages::domain::{config_text, load, parse};
use horizon_messages::iceoryx2::config::Config;
use horizon_messages::iceoryx2::prelude::ipc_threadsafe;
use horizon_messages::*;

fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hz-domain-{tag}-{}-{}", std::process::id(), monotonic_ns()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A domain of its own under a fresh temp dir: (its config, the dir).
fn domain(tag: &str, prefix: &str) -> (Config, PathBuf) {
    let dir = temp_dir(tag);
    let file = dir.join("iceoryx2.toml");
    std::fs::write(&file, config_text(prefix, &dir.join("root"))).unwrap();
    (load(&file).unwrap(), dir)
}

fn state(seq: u64) -> JointState {
    JointState { header: Header::source(seq), ..Default::default() }
}

#[test]
fn a_publisher_in_one_domain_is_invisible_in_another() {
    let (a, dir_a) = domain("a", "hzA_");
    let (b, dir_b) = domain("b", "hzB_");
    assert_eq!(a.global.prefix.to_string(), "hzA_");
    let names = ServiceNames::new(&ServiceNames::unique_run_id("domain")).unwrap();
    {
        let node_a = node_in::<Ipc>(&a, "pub", &names).unwrap();
        let node_a2 = node_in::<Ipc>(&a, "sub-a", &names).unwrap();
        let node_b = node_in::<Ipc>(&b, "sub-b", &names).unwrap();
        let svc_a = open_service::<JointState>(&node_a, &names, Qos::LATEST_VALUE).unwrap();
        let publ = publisher(&svc_a).unwrap();
        let svc_a2 = open_service::<JointState>(&node_a2, &names, Qos::LATEST_VALUE).unwrap();
        let sub_a = subscriber(&svc_a2, Qos::LATEST_VALUE).unwrap();
        // B opens the same name: it creates a service of its own, it does not find A's.
        let svc_b = open_service::<JointState>(&node_b, &names, Qos::LATEST_VALUE).unwrap();
        let sub_b = subscriber(&svc_b, Qos::LATEST_VALUE).unwrap();
        for k in 1..=5 {
            assert!(publish(&publ, state(k)));
        }
        let (got_a, _) = drain_latest(&sub_a);
        assert_eq!(got_a.map(|s| s.header.seq), Some(5), "same domain receives");
        let (got_b, n_b) = drain_latest(&sub_b);
        assert!(got_b.is_none() && n_b == 0, "the other domain received {n_b} samples");
        // Each domain's checks see its own nodes only.
        assert_eq!(leftover_nodes_in(&a, &names).len(), 2);
        assert_eq!(leftover_nodes_in(&b, &names).len(), 1);
        assert_eq!(leftover_services_in(&b, &names).len(), 1);
        // Nothing of either is in the default domain.
        assert!(leftover_nodes_in(Config::global_config(), &names).is_empty());
        // The thread-safe service type shares A's shared memory (the bridge's ports).
        let node_ts = node_in::<ipc_threadsafe::Service>(&a, "sub-ts", &names).unwrap();
        let svc_ts = open_service_on::<_, JointState>(&node_ts, &names, Qos::LATEST_VALUE).unwrap();
        let sub_ts = subscriber(&svc_ts, Qos::LATEST_VALUE).unwrap();
        assert!(publish(&publ, state(6)));
        let (got_ts, _) = drain_latest(&sub_ts);
        assert_eq!(got_ts.map(|s| s.header.seq), Some(6), "ipc_threadsafe sees ipc's samples");
    }
    for c in [&a, &b] {
        assert!(leftover_nodes_in(c, &names).is_empty());
        assert!(leftover_services_in(c, &names).is_empty());
    }
    let _ = std::fs::remove_dir_all(dir_a);
    let _ = std::fs::remove_dir_all(dir_b);
}

#[test]
fn a_bad_config_names_the_file_and_the_key() {
    let e = parse("[global]\nprefix = 7\n").unwrap_err();
    assert!(e.contains("global.prefix"), "{e}");
    let e = parse("[global]\nprefix = \"a/b\"\n").unwrap_err();
    assert!(e.contains("global.prefix"), "{e}");
    let e = parse("[global\n").unwrap_err();
    assert!(e.contains("not TOML"), "{e}");
    let e = parse("[defaults.publish-subscribe]\nmax-subscribers = -1\n").unwrap_err();
    assert!(e.contains("defaults.publish-subscribe.max-subscribers"), "{e}");
    let dir = temp_dir("bad");
    let file = dir.join("nope.toml");
    let e = load(&file).unwrap_err().to_string();
    assert!(e.contains("nope.toml"), "{e}");
    std::fs::write(&file, "[global]\nroot-path = 3\n").unwrap();
    let e = load(&file).unwrap_err().to_string();
    assert!(e.contains("nope.toml") && e.contains("global.root-path"), "{e}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn the_written_config_round_trips() {
    let c = parse(&config_text("hzX_", std::path::Path::new("/tmp/hz x"))).unwrap();
    assert_eq!(c.global.prefix.to_string(), "hzX_");
    assert_eq!(c.global.root_path().to_string(), "/tmp/hz x/");
}
