//! MCAP recording end to end: `horizon run --record` with real processes,
//! the file read back with the `mcap` crate's reader, `horizon report` on
//! it, and bad files refused. Judged by counts that cannot flake: the file
//! against the run's own report, never a timing threshold.

mod common;

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::Stdio;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use common::{horizon, run_with};

const TOPICS: [&str; 10] = [
    "arm/state",
    "arm/torque",
    "world/obstacles",
    "plan/horizon",
    "plan/goal",
    "plan/goal_status",
    "status/plant",
    "status/obstacles",
    "status/planner",
    "status/controller",
];

/// One set of real processes at a time: every run pins its controller to the same core.
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

fn scratch(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("horizon-test-record-{}-{name}", std::process::id()))
}

#[test]
fn a_recorded_run_has_every_topic_its_counts_and_its_report_and_remakes_its_plots() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let file = scratch("run.mcap");
    let _ = std::fs::remove_file(&file);
    let r = run_with("data/experiments/default.toml", &["--record", file.to_str().unwrap()], true);
    assert_eq!(r["collisions"], 0, "{r:#}");
    assert!(file.is_file(), "{} not written: {r:#}", file.display());
    let mut partial = file.clone().into_os_string();
    partial.push(".partial");
    assert!(!PathBuf::from(partial).exists(), "the .partial file is left behind");
    assert_eq!(r["recording"], file.display().to_string(), "{r:#}");

    // The mcap crate's own reader: channels with JSON schemas.
    let buf = std::fs::read(&file).unwrap();
    let summary = mcap::Summary::read(&buf).unwrap().expect("a summary section");
    let mut channels = BTreeMap::new();
    for c in summary.channels.values() {
        let s = c.schema.as_ref().unwrap_or_else(|| panic!("{}: no schema", c.topic));
        assert_eq!(c.message_encoding, "json", "{}", c.topic);
        assert_eq!(s.encoding, "jsonschema", "{}", c.topic);
        let schema: serde_json::Value = serde_json::from_slice(&s.data).unwrap();
        assert!(schema["properties"]["header"].is_object(), "{}: {schema}", c.topic);
        let want = match c.topic.as_str() {
            "arm/state" => "horizon.JointState",
            "arm/torque" => "horizon.TorqueCommand",
            "world/obstacles" => "horizon.ObstacleSet",
            "plan/horizon" => "horizon.Horizon",
            "plan/goal" => "horizon.Goal",
            "plan/goal_status" => "horizon.GoalStatus",
            _ => "horizon.ServiceStatus",
        };
        assert_eq!(s.name, want, "{}", c.topic);
        assert_eq!(schema["title"], want, "{}", c.topic);
        channels.insert(c.topic.clone(), 0u64);
    }
    for t in TOPICS {
        assert!(channels.contains_key(t), "no channel {t}: {:?}", channels.keys());
    }
    let mut states = Vec::new();
    for m in mcap::MessageStream::new(&buf).unwrap() {
        let m = m.unwrap();
        *channels.get_mut(&m.channel.topic).unwrap() += 1;
        let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        assert_eq!(v["header"]["publish_ns"], m.log_time, "{}: log time is the publish stamp", m.channel.topic);
        assert_eq!(v["receive_ns"], m.publish_time, "{}: publish time is the receive stamp", m.channel.topic);
        if m.channel.topic == "arm/state" {
            assert_eq!(v["q"].as_array().unwrap().len(), 2, "the first n joints: {v}");
            states.push(v["header"]["seq"].as_u64().unwrap());
        }
    }
    // The counts agree with the run's report: what reached the writer is in
    // the file; the recorder saw almost every state the plant published (an
    // observer's 256-deep queue outlasts any scheduling delay it meets here).
    for t in TOPICS {
        assert_eq!(r["recorded"][t], channels[t], "{t}: file against the report\n{r:#}");
    }
    let published = r["states_published"].as_u64().unwrap();
    let recorded = channels["arm/state"];
    assert!(recorded * 10 >= published * 9, "{recorded} of {published} states recorded\n{r:#}");
    assert!(recorded <= published, "{recorded} states recorded, {published} published");
    let dropped = r["recording_dropped"].as_u64().unwrap();
    let missed = r["recording_missed"].as_u64().unwrap();
    eprintln!("recorded {recorded} of {published} states; {dropped} dropped, {missed} missed");
    // Sequence numbers ascend; the recording's gaps are its `missed` and `dropped` at most.
    assert!(states.windows(2).all(|w| w[1] > w[0]), "states out of order");
    let gaps: u64 = states.windows(2).map(|w| w[1] - w[0] - 1).sum();
    assert!(gaps <= dropped + missed, "{gaps} gaps, {dropped} dropped + {missed} missed");
    assert!(channels["plan/horizon"] >= 1 && channels["plan/horizon"] <= r["planner"]["published"].as_u64().unwrap());
    assert!(channels["plan/goal"] >= 1, "the run's goal 1 is recorded");
    assert!(channels["plan/goal_status"] >= 1, "the goal's statuses are recorded");
    assert!(channels["world/obstacles"] >= 1);

    // Metadata: the run id, the experiment's text, the counts, the report.
    let mut meta = BTreeMap::new();
    for idx in &summary.metadata_indexes {
        let m = mcap::read::metadata(&buf, idx).unwrap();
        meta.insert(m.name, m.metadata);
    }
    assert_eq!(meta["horizon"]["run_id"], r["run_id"].as_str().unwrap());
    assert!(meta["experiment"]["text"].contains("[rhc]"), "{:?}", meta["experiment"]);
    assert!(meta.contains_key("recording"), "{:?}", meta.keys());
    let report: serde_json::Value = serde_json::from_str(&meta["report"]["json"]).unwrap();
    assert_eq!(report["run_id"], r["run_id"]);
    assert_eq!(report["recorded"], r["recorded"]);

    // `horizon report` remakes the summary and the plots from the file alone.
    let out = scratch("report");
    let _ = std::fs::remove_dir_all(&out);
    let o =
        horizon().args(["report", file.to_str().unwrap(), "--out", out.to_str().unwrap(), "--json"]).output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "stderr: {stderr}");
    let s: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(s["topics"]["arm/state"]["messages"], recorded, "{s:#}");
    assert_eq!(s["run_id"], r["run_id"]);
    assert!(s["latency_us"]["arm/state → recorder"]["count"].as_u64().unwrap() == recorded, "{s:#}");
    assert!(s["latency_us"]["state → torque published"]["p50"].as_f64().is_some(), "{s:#}");
    // The clearance against the recorded obstacles: the run had no collision.
    assert_eq!(s["clearance"]["collision_samples"], 0, "{s:#}");
    for f in ["joints.svg", "torques.svg", "latency.svg", "summary.json"] {
        let p = out.join(f);
        assert!(
            p.is_file() && std::fs::metadata(&p).unwrap().len() > 100,
            "{} not written; stderr: {stderr}",
            p.display()
        );
    }
    let _ = std::fs::remove_dir_all(&out);

    // `horizon replay`: a fresh planner on the recorded states and
    // obstacles. Solve timing differs from the recorded run's, so judge
    // what does not flake: horizons planned from the very states the
    // recorded planner used, most of them alike; nothing left behind.
    let set = format!("replay-test-{}", std::process::id());
    let o = horizon().args(["replay", file.to_str().unwrap(), "--set", &set, "--json"]).output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("{e}; stderr: {stderr}"));
    assert_eq!(o.status.code(), Some(if v["pass"] == true { 0 } else { 1 }), "{v:#}\nstderr: {stderr}");
    let rows = v["rows"].as_array().unwrap();
    let exact: Vec<&serde_json::Value> = rows.iter().filter(|r| r["state_seq"] == r["recorded_state_seq"]).collect();
    let alike = exact.iter().filter(|r| r["within"] == true).count();
    eprintln!(
        "replay: {} new horizons, {} matched, {} from the same state ({alike} within {} rad), pass {}",
        v["new_horizons"],
        v["matched"],
        exact.len(),
        v["tolerance"],
        v["pass"]
    );
    assert!(!exact.is_empty() && alike * 2 > exact.len(), "{v:#}");
    let names = horizon_messages::ServiceNames::new(&set).unwrap();
    assert!(horizon_messages::leftover_services(&names).is_empty(), "replay left services behind");
    assert!(common::processes_with(&set).is_empty(), "replay left processes behind");
    let _ = std::fs::remove_file(&file);
}

#[test]
fn report_refuses_a_file_that_is_not_a_whole_recording_with_exit_2() {
    // A valid recording, written with the mcap crate, to truncate.
    let good = scratch("good.mcap");
    {
        let mut w = mcap::Writer::new(std::io::BufWriter::new(std::fs::File::create(&good).unwrap())).unwrap();
        let sid = w.add_schema("horizon.JointState", "jsonschema", b"{}").unwrap();
        let ch = w.add_channel(sid, "arm/state", "json", &BTreeMap::new()).unwrap();
        for seq in 1..200u32 {
            let data = format!(
                "{{\"header\":{{\"seq\":{seq},\"publish_ns\":{seq},\"origin_ns\":{seq}}},\"receive_ns\":{seq}}}"
            );
            let h = mcap::records::MessageHeader {
                channel_id: ch,
                sequence: seq,
                log_time: seq as u64,
                publish_time: seq as u64,
            };
            w.write_to_known_channel(&h, data.as_bytes()).unwrap();
        }
        w.finish().unwrap();
    }
    let o = horizon().args(["report", good.to_str().unwrap(), "--json"]).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "a whole file: {}", String::from_utf8_lossy(&o.stderr));

    let bytes = std::fs::read(&good).unwrap();
    let truncated = scratch("truncated.mcap");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    let not_mcap = scratch("not.mcap");
    std::fs::write(&not_mcap, "horizon,was,here\n1,2,3\n").unwrap();
    for (file, says) in [
        (&truncated, "not a whole MCAP file"),
        (&not_mcap, "not an MCAP file"),
        (&scratch("missing.mcap"), "cannot read"),
    ] {
        let o = horizon().args(["report", file.to_str().unwrap()]).output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{}: stderr {stderr}", file.display());
        assert!(
            stderr.contains(says) && stderr.contains(file.to_str().unwrap()),
            "{}: stderr {stderr}",
            file.display()
        );
    }
    // `horizon run --record` into a directory that does not exist is bad
    // input, refused before anything starts.
    let o = horizon().args(["run", "--record", "/nonexistent-dir/run.mcap"]).output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "stderr: {stderr}");
    assert!(stderr.contains("--record /nonexistent-dir/run.mcap"), "stderr: {stderr}");
    // Recording a set that is not running says so (exit 1) and writes nothing.
    let out = scratch("none.mcap");
    let o = horizon().args(["record", "--set", "no-such-set-here", "--out", out.to_str().unwrap()]).output().unwrap();
    assert_eq!(o.status.code(), Some(1), "stderr: {}", String::from_utf8_lossy(&o.stderr));
    assert!(!out.exists());
    for f in [good, truncated, not_mcap] {
        let _ = std::fs::remove_file(f);
    }
}

#[test]
fn horizon_record_records_a_running_set_and_leaves_with_it() {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let set = format!("record-test-{}", std::process::id());
    let file = scratch("set.mcap");
    let _ = std::fs::remove_file(&file);
    let run = horizon()
        .args(["run", "data/experiments/default.toml", "--set", &set, "--json", "--no-early-stop", "--duration", "4"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait for the set's state topic (the plant creates it when it starts).
    let names = horizon_messages::ServiceNames::new(&set).unwrap();
    let until = Instant::now() + Duration::from_secs(30);
    while !horizon_messages::leftover_services(&names).contains(&names.arm_state()) {
        assert!(Instant::now() < until, "the set never came up");
        std::thread::sleep(Duration::from_millis(50));
    }
    // Longer than the run: the recorder must leave when the set stops, so
    // that `horizon run` finds nothing of its set left behind.
    let o = horizon()
        .args(["record", "--set", &set, "--out", file.to_str().unwrap(), "--duration", "60", "--json"])
        .args(["--experiment", "data/experiments/default.toml"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "stderr: {stderr}");
    assert!(stderr.contains("stopped"), "stderr: {stderr}");
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let run = run.wait_with_output().unwrap();
    let report: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    assert_eq!(run.status.code(), Some(0), "run: {report:#}\n{}", String::from_utf8_lossy(&run.stderr));
    assert_eq!(report["leftover_iceoryx2"], serde_json::json!([]));
    // What it says it wrote is in the file, and it saw the run's states.
    let buf = std::fs::read(&file).unwrap();
    let mut counts = BTreeMap::<String, u64>::new();
    for m in mcap::MessageStream::new(&buf).unwrap() {
        *counts.entry(m.unwrap().channel.topic.clone()).or_default() += 1;
    }
    for (t, c) in v["topics"].as_object().unwrap() {
        assert_eq!(c["written"], counts.get(t).copied().unwrap_or(0), "{t}: {v:#}");
        assert_eq!(c["written"].as_u64(), Some(c["received"].as_u64().unwrap() - c["dropped"].as_u64().unwrap()));
    }
    let published = report["states_published"].as_u64().unwrap();
    assert!(counts["arm/state"] >= 1 && counts["arm/state"] <= published, "{counts:?}, {published} published");
    eprintln!("horizon record: {} of {published} states", counts["arm/state"]);
    let o = horizon().args(["report", file.to_str().unwrap(), "--json"]).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let _ = std::fs::remove_file(&file);
}
