//! `horizon messages --json`: one JSON object with every topic of
//! `horizon_messages::services::ALL` (a topic added to the set but not to
//! the catalog fails here), each type tiling its size, and the iceoryx2
//! version; the table form names every type.

use std::process::Command;

fn messages(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_horizon")).arg("messages").args(args).output().expect("run horizon")
}

#[test]
fn json_lists_every_topic_with_a_tiled_layout() {
    let out = messages(&["--json"]);
    assert_eq!(out.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    assert_eq!(v["iceoryx2"], horizon_messages::catalog::ICEORYX2_VERSION);
    let types = v["types"].as_array().unwrap();
    let services: Vec<&str> = types.iter().filter_map(|t| t["service"].as_str()).collect();
    for topic in horizon_messages::services::ALL {
        assert!(services.contains(&topic), "{topic} is not in the catalog: {services:?}");
    }
    for t in types {
        let end =
            t["fields"].as_array().unwrap().last().map(|f| f["offset"].as_u64().unwrap() + f["size"].as_u64().unwrap());
        assert_eq!(end, t["size"].as_u64(), "{t}");
        assert!(t["type_name"].as_str().unwrap().starts_with("horizon::"), "{t}");
        assert_eq!(t["service"].is_null(), t["qos"].is_null(), "{t}");
    }
    let table = String::from_utf8(messages(&[]).stdout).unwrap();
    for t in types {
        assert!(table.contains(t["type_name"].as_str().unwrap()), "{table}");
    }
    assert_eq!(messages(&["--bogus"]).status.code(), Some(2));
}
