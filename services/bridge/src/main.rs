//! `horizon-bridge`: carries the topics that cross hosts between this
//! host's iceoryx2 domain and the other host's bridge, over zenoh.
//!
//! One bridge per host. It joins the domain that `HORIZON_IOX2_CONFIG`
//! names (or iceoryx2's default one), opens a zenoh session in peer mode
//! with the endpoints given, and then, until the run's end or SIGINT /
//! SIGTERM: polls the topics its side sends and puts every sample on
//! zenoh; publishes every message that arrives from the peer into the
//! domain, from zenoh's receive thread. At the end it prints one JSON line
//! of counters and latencies per topic.

use clap::Parser;
use horizon_bridge::egress::{self, Outlet};
use horizon_bridge::ingress::{self, Inlet};
use horizon_bridge::link::{self, check_endpoint, check_setting, LinkOptions};
use horizon_bridge::summary::BridgeSummary;
use horizon_bridge::topics::Side;
use horizon_bridge::Shared;
use horizon_messages::{self as msg, domain};
use horizon_rt::{Latency, LoopStats};
use horizon_scenario::experiment;
use horizon_service::{whole, Choice, CommonArgs, End, Pacing, StatusWindow, Step, Task};
use zenoh::Wait;

const ABOUT: &str = "horizon's bridge: carry the topics that cross hosts over zenoh";

const LONG_ABOUT: &str = "\
horizon's bridge: carry the topics that cross hosts over zenoh.

Run one per host, each in its host's iceoryx2 domain, with the same --run-id.
The robot's side (plant, controller, obstacle source) sends arm/state,
world/obstacles and plan/goal and receives plan/horizon and plan/goal_status;
the planner's side the reverse. Messages travel as their bytes with their
headers unchanged (sequence number and stamps are the sender's); a payload
of the wrong size or with sequence number 0 is counted and dropped.

The domain: HORIZON_IOX2_CONFIG=FILE names an iceoryx2 config TOML (its
[global] prefix and root-path set the domain); without it, iceoryx2's own
lookup (config/iceoryx2.toml in the working directory, then the user's, the
system's).

The link: zenoh in peer mode, TCP only, exactly the endpoints given (one side
--listen, the other --connect, or both), multicast scouting off unless
--scout; a peer that is not up yet (or lost) is retried every 250 ms.

Example (two hosts, or two domains on one machine):
  HORIZON_IOX2_CONFIG=a.toml horizon-bridge --side robot   --run-id r1 --listen  tcp/0.0.0.0:7447 --duration 0
  HORIZON_IOX2_CONFIG=b.toml horizon-bridge --side planner --run-id r1 --connect tcp/10.0.0.1:7447 --duration 0";

#[derive(Parser, Debug)]
#[command(name = "horizon-bridge", about = ABOUT, long_about = LONG_ABOUT)]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
    /// Which host's half this bridge serves: robot (sends state, obstacles, goals) or planner (sends horizons, goal statuses).
    #[arg(long, value_parser = Choice::<Side>::new())]
    side: Side,
    /// zenoh endpoint to listen on, tcp/HOST:PORT (repeatable).
    #[arg(long, value_name = "ENDPOINT", value_parser = check_endpoint)]
    listen: Vec<String>,
    /// zenoh endpoint of the peer to connect to, tcp/HOST:PORT (repeatable).
    #[arg(long, value_name = "ENDPOINT", value_parser = check_endpoint)]
    connect: Vec<String>,
    /// Also find the peer by UDP multicast scouting (off: only the endpoints given).
    #[arg(long)]
    scout: bool,
    /// Sleep between polls of the sent topics when nothing was queued (µs,
    /// in [1, 1000]): the bridge's pickup delay is about half of it plus the
    /// wake-up latency; shorter costs CPU (bench/RESULTS.md §2c).
    #[arg(long, value_name = "US", default_value_t = 100, value_parser = whole::<u64>(1, 1_000, "a poll period in µs"))]
    poll_us: u64,
    /// A further zenoh setting, KEY=JSON5, applied after the above
    /// (repeatable; keys as in zenoh's DEFAULT_CONFIG.json5, e.g.
    /// transport/link/tx/queue/batching/enabled=false). A bad key or value is refused.
    #[arg(long = "zenoh", value_name = "KEY=JSON5", value_parser = check_setting)]
    zenoh: Vec<(String, String)>,
}

/// The bridge's task: the polled outlets, the inlets zenoh drives, the session.
struct BridgeTask {
    side: Side,
    opts: LinkOptions,
    poll_ns: u64,
    outlets: Vec<Box<dyn Outlet>>,
    inlets: Vec<Box<dyn Inlet>>,
    session: zenoh::Session,
    peers: u64,
    latencies: Vec<Latency>,
    summaries: Vec<horizon_bridge::summary::TopicSummary>,
    // The ports' node (the ports in outlets and inlets go first).
    _node: msg::iceoryx2::node::Node<Shared>,
}

impl Task for BridgeTask {
    type Summary = BridgeSummary;

    fn tick(&mut self, _step: &Step) {
        let mut n = 0;
        for o in &mut self.outlets {
            n += o.poll();
        }
        if n == 0 {
            std::thread::sleep(std::time::Duration::from_nanos(self.poll_ns));
        }
    }

    fn stop(&mut self) {
        for i in &mut self.inlets {
            i.close();
        }
        self.peers = self.session.info().peers_zid().wait().count() as u64;
        self.summaries =
            self.outlets.iter().map(|o| o.summary()).chain(self.inlets.iter().map(|i| i.summary())).collect();
        self.latencies = self
            .outlets
            .iter_mut()
            .map(|o| o.take_latency())
            .chain(self.inlets.iter_mut().map(|i| i.take_latency()))
            .collect();
        // Name each histogram for its topic in the interval log.
        for (l, s) in self.latencies.iter_mut().zip(&self.summaries) {
            l.name = hlog_tag(&s.topic, s.direction);
        }
        let _ = self.session.close().wait();
    }

    fn summary(&self, end: &End<'_>) -> BridgeSummary {
        BridgeSummary {
            service: "bridge".into(),
            run_id: end.run_id.into(),
            exit: end.exit,
            side: self.side,
            listen: self.opts.listen.clone(),
            connect: self.opts.connect.clone(),
            scout: self.opts.scout,
            domain: std::env::var(domain::CONFIG_ENV).ok(),
            peers: self.peers,
            topics: self.summaries.clone(),
            rt: end.rt.clone(),
        }
    }

    fn histograms<'a>(&'a self, _stats: Option<&'a LoopStats>) -> Vec<&'a Latency> {
        self.latencies.iter().collect()
    }

    fn status(&mut self, w: &mut StatusWindow<'_>) {
        let (mut sent, mut got, mut rejected) = (0, 0, 0);
        for o in &self.outlets {
            sent += o.counters().forwarded;
        }
        for i in &self.inlets {
            let c = i.counters();
            got += c.forwarded;
            rejected += c.rejected_size + c.rejected_unpublished;
        }
        w.counters.published = sent;
        w.counters.received = got;
        w.counters.rejected = rejected;
    }
}

/// The interval log's tag of a topic's histogram (`out_arm_state`, `in_plan_horizon`, …).
fn hlog_tag(topic: &str, d: horizon_bridge::topics::Direction) -> &'static str {
    use horizon_bridge::topics::Direction::{In, Out};
    use horizon_messages::services as s;
    match (d, topic) {
        (Out, s::ARM_STATE) => "out_arm_state",
        (Out, s::WORLD_OBSTACLES) => "out_world_obstacles",
        (Out, s::PLAN_HORIZON) => "out_plan_horizon",
        (Out, s::PLAN_GOAL) => "out_plan_goal",
        (Out, s::PLAN_GOAL_STATUS) => "out_plan_goal_status",
        (In, s::ARM_STATE) => "in_arm_state",
        (In, s::WORLD_OBSTACLES) => "in_world_obstacles",
        (In, s::PLAN_HORIZON) => "in_plan_horizon",
        (In, s::PLAN_GOAL) => "in_plan_goal",
        (In, s::PLAN_GOAL_STATUS) => "in_plan_goal_status",
        _ => "other",
    }
}

fn main() {
    let start_ns = horizon_service::begin();
    let args = Args::parse();
    let c = &args.common;
    let setup = horizon_service::setup("bridge", c, start_ns, experiment::load);
    let duration = setup.duration(c);
    let opts = LinkOptions {
        listen: args.listen.clone(),
        connect: args.connect.clone(),
        scout: args.scout,
        set: args.zenoh.clone(),
    };
    opts.check().unwrap_or_else(|e| setup.fail(e));
    let config = domain::config().unwrap_or_else(|e| setup.fail(e));

    // Granted before zenoh starts its threads, so that they inherit it
    // (the timer slack, a pinned core).
    let report = horizon_rt::apply(&c.rt_config());
    let ports = setup.connect();
    let node = msg::node_in::<Shared>(config, "bridge-ports", &setup.names).unwrap_or_else(|e| setup.fail(e));
    let session = link::open(&opts).unwrap_or_else(|e| setup.fail(e));
    let outlets: Vec<Box<dyn Outlet>> = args
        .side
        .sends()
        .iter()
        .map(|t| egress::open(&node, &setup.names, &session, t).unwrap_or_else(|e| setup.fail(e)))
        .collect();
    let inlets: Vec<Box<dyn Inlet>> = args
        .side
        .receives()
        .iter()
        .map(|t| ingress::open(&node, &setup.names, &session, t).unwrap_or_else(|e| setup.fail(e)))
        .collect();
    let runtime = setup.runtime(c, duration);
    let task = BridgeTask {
        side: args.side,
        opts,
        poll_ns: args.poll_us * 1_000,
        outlets,
        inlets,
        session,
        peers: 0,
        latencies: Vec::new(),
        summaries: Vec::new(),
        _node: node,
    };
    runtime.run(ports, task, Pacing::Free, report);
}
