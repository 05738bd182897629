//! The shared command line refuses bad choices naming the flag and every
//! value; the summaries keep their JSON shape; the runtime stops a task at
//! the end of the run and writes its summary and histograms.

use clap::Parser;
use horizon_rt::{Latency, LoopStats, OverrunPolicy, RtConfig};
use horizon_service::{choices, Choice, CommonArgs, End, Exit, Pacing, Runtime, Schedule, Step, Task};

#[derive(Parser, Debug)]
struct Cli {
    #[command(flatten)]
    common: CommonArgs,
    #[arg(long, default_value = "poll", value_parser = Choice::<Schedule>::new())]
    schedule: Schedule,
}

#[test]
fn choices_are_listed_as_prose() {
    assert_eq!(choices::<Schedule>(), "poll or legacy");
    assert_eq!(choices::<OverrunPolicy>(), "skip-missed or catch-up");
}

#[test]
fn a_bad_choice_names_the_flag_and_the_values() {
    let e = Cli::try_parse_from(["x", "--schedule", "fast"]).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("--schedule: expected poll or legacy, got \"fast\""), "{e}");
    let e = Cli::try_parse_from(["x", "--overrun", "late"]).unwrap_err();
    assert!(e.to_string().contains("--overrun: expected skip-missed or catch-up, got \"late\""), "{e}");
}

#[test]
fn choices_take_their_aliases_and_defaults() {
    let c = Cli::try_parse_from(["x", "--overrun", "catchup", "--schedule", "legacy"]).unwrap();
    assert_eq!(c.common.policy(), OverrunPolicy::CatchUp);
    assert_eq!(c.schedule, Schedule::Legacy);
    let c = Cli::try_parse_from(["x"]).unwrap();
    assert_eq!(c.common.policy(), OverrunPolicy::SkipMissed);
    assert_eq!(c.schedule.name(), "poll");
}

#[test]
fn an_empty_histogram_summarises_as_its_count_only() {
    let mut l = Latency::new("x");
    assert_eq!(l.summary_us().to_string(), r#"{"count":0}"#);
    l.record(1_500);
    let v = l.summary_us();
    for k in ["count", "p50", "p99", "p999", "max", "mean"] {
        assert!(v.get(k).is_some(), "{k} missing in {v}");
    }
    assert_eq!(v["p50"], 1.5);
}

/// A task that counts its ticks.
struct Counter {
    ticks: u64,
    stopped: bool,
    hist: Latency,
}

#[derive(serde::Serialize)]
struct CounterSummary {
    exit: Exit,
    ticks: u64,
    stopped: bool,
}

impl Task for Counter {
    type Summary = CounterSummary;
    fn tick(&mut self, step: &Step) {
        assert_eq!(step.ticks_done, self.ticks);
        self.ticks += 1;
        self.hist.record(1_000);
        std::thread::sleep(std::time::Duration::from_micros(200));
    }
    fn stop(&mut self) {
        self.stopped = true;
    }
    fn summary(&self, end: &End<'_>) -> CounterSummary {
        assert!(end.stats.is_none(), "a free task has no loop counters");
        CounterSummary { exit: end.exit, ticks: self.ticks, stopped: self.stopped }
    }
    fn histograms<'a>(&'a self, _stats: Option<&'a LoopStats>) -> Vec<&'a Latency> {
        vec![&self.hist]
    }
}

#[test]
fn the_runtime_runs_a_task_to_the_end_and_writes_its_outputs() {
    let dir = std::env::temp_dir().join(format!("horizon-service-test-{}", std::process::id()));
    let names =
        horizon_messages::ServiceNames::new(&horizon_messages::ServiceNames::unique_run_id("svc-test")).unwrap();
    let ports = horizon_service::Ports::new("svc-test", &names);
    let now = horizon_rt::monotonic_ns();
    let rt = Runtime {
        service: "counter",
        run_id: "test".into(),
        out: Some(dir.clone()),
        epoch_ns: now,
        end_ns: now + 20 * horizon_rt::MS,
        start_ns: now,
        telemetry: true,
        status_log: None,
    };
    let task = Counter { ticks: 0, stopped: false, hist: Latency::new("counter") };
    rt.run(ports, task, Pacing::Free, horizon_rt::apply(&RtConfig::default()));
    let line = std::fs::read_to_string(dir.join("counter.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&line).unwrap();
    assert_eq!(v["exit"], "duration");
    assert_eq!(v["stopped"], true);
    assert!(v["ticks"].as_u64().unwrap() >= 1);
    assert!(dir.join("counter.hlog").is_file());
    assert!(horizon_messages::leftover_nodes(&names).is_empty(), "the node is gone once the summary is out");
    std::fs::remove_dir_all(&dir).unwrap();
}
