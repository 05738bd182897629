//! The [`Recorder`]: every topic of a set, received as an observer on a
//! thread of its own and written to MCAP by a second thread.
//!
//! It is never on the set's critical path: it subscribes with the deep
//! observer queues the services admit ([`Message::OBSERVER_BUFFER`]), so a
//! recorder that falls behind loses its own samples, never the loop's. The
//! receive thread turns each sample into JSON and hands it to the writer
//! through a bounded queue ([`QUEUE`] messages): a sample that does not fit
//! is dropped and counted (never blocking the receiver, never growing
//! memory). Gaps in a topic's sequence numbers (samples the observer queue
//! overwrote before they were received) are counted as `missed`. The file
//! is written as `FILE.partial` and renamed to `FILE` by [`Recorder::finish`]
//! only: a recording under its final name is always whole.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender, TrySendError};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use horizon_messages::iceoryx2::port::subscriber::Subscriber;
use horizon_messages::iceoryx2::prelude::ZeroCopySend;
use horizon_messages::{
    self as msg, monotonic_ns, Goal, GoalStatus, Header, Horizon, Ipc, JointState, Message, ObstacleSet, Qos,
    ServiceNames, ServiceStatus, TorqueCommand,
};
use mcap::records::{MessageHeader, Metadata};
use serde_json::{json, Value};

use super::topics;

/// Messages the queue between the receive and the write thread holds (each
/// at most a horizon's JSON, ~10-40 kB: the queue stays within ~100 MB even
/// when full of horizons, and a few MB for the 1 kHz streams).
pub const QUEUE: usize = 4096;

/// The MCAP profile name of horizon's recordings.
pub const PROFILE: &str = "horizon";

/// What travels from the receive thread to the write thread.
enum Item {
    Message { topic: usize, sequence: u32, log_time: u64, publish_time: u64, data: Vec<u8> },
    Metadata(Metadata),
}

/// One topic's counts of a recording.
#[derive(Debug, Clone, Default)]
pub struct TopicCount {
    /// The topic (relative service name, e.g. `arm/state`).
    pub topic: String,
    /// Samples received from iceoryx2.
    pub received: u64,
    /// Samples received but dropped because the write queue was full.
    pub dropped: u64,
    /// Samples published but never received (gaps in the sequence numbers).
    pub missed: u64,
    /// Messages written to the file.
    pub written: u64,
}

/// What a recording holds: where, and per topic how many.
#[derive(Debug, Clone, Default)]
pub struct RecordSummary {
    /// The finished file.
    pub path: PathBuf,
    /// Per topic, in channel order.
    pub topics: Vec<TopicCount>,
}

impl RecordSummary {
    /// Messages written, over every topic.
    pub fn written(&self) -> u64 {
        self.topics.iter().map(|t| t.written).sum()
    }
    /// Samples dropped (write queue full), over every topic.
    pub fn dropped(&self) -> u64 {
        self.topics.iter().map(|t| t.dropped).sum()
    }
    /// Samples missed (never received), over every topic.
    pub fn missed(&self) -> u64 {
        self.topics.iter().map(|t| t.missed).sum()
    }
    /// As JSON: `{path, written, dropped, missed, topics: {TOPIC: {received, written, dropped, missed}}}`.
    pub fn to_json(&self) -> Value {
        let topics: serde_json::Map<String, Value> = self
            .topics
            .iter()
            .map(|t| {
                let v =
                    json!({ "received": t.received, "written": t.written, "dropped": t.dropped, "missed": t.missed });
                (t.topic.clone(), v)
            })
            .collect();
        json!({
            "path": self.path.display().to_string(),
            "written": self.written(),
            "dropped": self.dropped(),
            "missed": self.missed(),
            "topics": topics,
        })
    }
    /// A table, one line per topic.
    pub fn print(&self) {
        println!("recorded {}", self.path.display());
        println!("  {:<22}{:>10}{:>10}{:>10}{:>10}", "topic", "written", "received", "dropped", "missed");
        for t in &self.topics {
            println!("  {:<22}{:>10}{:>10}{:>10}{:>10}", t.topic, t.written, t.received, t.dropped, t.missed);
        }
        println!(
            "  {:<22}{:>10}{:>10}{:>10}{:>10}",
            "total",
            self.written(),
            self.topics.iter().map(|t| t.received).sum::<u64>(),
            self.dropped(),
            self.missed()
        );
    }
}

/// A metadata record named `name` with `pairs`.
pub fn metadata(name: &str, pairs: &[(&str, String)]) -> Metadata {
    Metadata {
        name: name.to_string(),
        metadata: pairs.iter().map(|(k, v)| (k.to_string(), v.clone())).collect::<BTreeMap<_, _>>(),
    }
}

/// The topics of a recording of a set whose services are `services`, in
/// channel order: the loop's and the goals' topics, then each service's
/// `status/<service>`.
pub fn topic_names(services: &[&str]) -> Vec<String> {
    let mut t: Vec<String> = [
        msg::services::ARM_STATE,
        msg::services::ARM_TORQUE,
        msg::services::WORLD_OBSTACLES,
        msg::services::PLAN_HORIZON,
        msg::services::PLAN_GOAL,
        msg::services::PLAN_GOAL_STATUS,
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    t.extend(services.iter().map(|s| format!("{}/{s}", msg::services::STATUS)));
    t
}

/// A recording under way.
pub struct Recorder {
    stop: Arc<AtomicBool>,
    receiver: Option<JoinHandle<Vec<TopicCount>>>,
    writer: Option<JoinHandle<Result<Vec<u64>, String>>>,
    tx: Option<SyncSender<Item>>,
    received: Option<Vec<TopicCount>>,
    partial: PathBuf,
    out: PathBuf,
}

/// `FILE.partial` of `FILE`.
pub fn partial_path(out: &Path) -> PathBuf {
    let mut s = out.as_os_str().to_owned();
    s.push(".partial");
    PathBuf::from(s)
}

impl Recorder {
    /// Starts recording set `names` (its status topics those of `services`)
    /// to `out` (written as `out.partial` until [`Recorder::finish`]), with
    /// the `metadata` records first. Fails (naming the file or the topic)
    /// when the file cannot be created or a topic cannot be subscribed to.
    pub fn start(names: &ServiceNames, services: &[&str], out: &Path, metadata: Vec<Metadata>) -> Result<Self, String> {
        let topics = topic_names(services);
        let partial = partial_path(out);
        let file = File::create(&partial).map_err(|e| format!("{}: cannot create: {e}", partial.display()))?;
        let mcap_err = |e: mcap::McapError| format!("{}: {e}", partial.display());
        let mut w = mcap::WriteOptions::new()
            .compression(None)
            .profile(PROFILE)
            .create(BufWriter::new(file))
            .map_err(mcap_err)?;
        let mut channels = Vec::with_capacity(topics.len());
        for t in &topics {
            let schema = serde_json::to_vec(&topics::schema(t)).unwrap_or_default();
            let sid = w.add_schema(topics::schema_name(t), "jsonschema", &schema).map_err(mcap_err)?;
            channels.push(w.add_channel(sid, t, "json", &BTreeMap::new()).map_err(mcap_err)?);
        }
        for m in &metadata {
            w.write_metadata(m).map_err(mcap_err)?;
        }
        let (tx, rx) = sync_channel::<Item>(QUEUE);
        let writer = std::thread::Builder::new()
            .name("record-write".into())
            .spawn(move || write_loop(w, rx, channels))
            .map_err(|e| format!("cannot start the recorder's writer thread: {e}"))?;
        let stop = Arc::new(AtomicBool::new(false));
        let (ready_tx, ready_rx) = sync_channel::<Result<(), String>>(1);
        let (names, services, stop2, tx2) =
            (names.clone(), services.iter().map(|s| s.to_string()).collect::<Vec<_>>(), stop.clone(), tx.clone());
        let receiver = std::thread::Builder::new()
            .name("record-receive".into())
            .spawn(move || receive_loop(&names, &services, topics, tx2, &stop2, ready_tx))
            .map_err(|e| format!("cannot start the recorder's receive thread: {e}"))?;
        let mut rec = Recorder {
            stop,
            receiver: Some(receiver),
            writer: Some(writer),
            tx: Some(tx),
            received: None,
            partial,
            out: out.to_path_buf(),
        };
        let e = match ready_rx.recv() {
            Ok(Ok(())) => return Ok(rec),
            Ok(Err(e)) => e,
            Err(_) => "the recorder's receive thread ended before it subscribed".into(),
        };
        // Nothing was recorded: leave no file behind, not even a partial one.
        rec.abandon();
        let _ = std::fs::remove_file(&rec.partial);
        Err(e)
    }

    /// Stops receiving (after one last drain of every queue) and returns the
    /// per-topic counts so far (`written` still 0). The set's iceoryx2 ports
    /// of the recorder are gone when this returns.
    pub fn stop_receiving(&mut self) -> Vec<TopicCount> {
        if self.received.is_none() {
            self.stop.store(true, Ordering::Release);
            let counts = self.receiver.take().and_then(|h| h.join().ok()).unwrap_or_default();
            self.received = Some(counts);
        }
        self.received.clone().unwrap_or_default()
    }

    /// Stops, writes the `extra` metadata records (the report, the counts),
    /// finishes the file and renames it to its final name.
    pub fn finish(mut self, extra: Vec<Metadata>) -> Result<RecordSummary, String> {
        let mut counts = self.stop_receiving();
        let tx = self.tx.take().ok_or("the recording was already finished")?;
        for m in extra {
            // Blocking: metadata is never dropped (the writer drains the queue).
            tx.send(Item::Metadata(m)).map_err(|_| "the recorder's writer thread has stopped".to_string())?;
        }
        drop(tx);
        let written = match self.writer.take().map(|h| h.join()) {
            Some(Ok(Ok(w))) => w,
            Some(Ok(Err(e))) => return Err(e),
            _ => return Err("the recorder's writer thread failed".into()),
        };
        for (c, w) in counts.iter_mut().zip(written) {
            c.written = w;
        }
        std::fs::rename(&self.partial, &self.out)
            .map_err(|e| format!("{} → {}: cannot rename: {e}", self.partial.display(), self.out.display()))?;
        Ok(RecordSummary { path: self.out.clone(), topics: counts })
    }

    /// Stops both threads without renaming (the `.partial` file stays).
    fn abandon(&mut self) {
        self.stop.store(true, Ordering::Release);
        if let Some(h) = self.receiver.take() {
            let _ = h.join();
        }
        self.tx = None;
        if let Some(h) = self.writer.take() {
            let _ = h.join();
        }
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        // Not finished (an error path): the file stays `FILE.partial`.
        self.abandon();
    }
}

/// Writes every item to the file until every sender is gone, then finishes
/// the MCAP (summary, footer) and flushes; the messages written per channel.
fn write_loop(
    mut w: mcap::Writer<BufWriter<File>>,
    rx: Receiver<Item>,
    channels: Vec<u16>,
) -> Result<Vec<u64>, String> {
    let mut written = vec![0u64; channels.len()];
    let mut failure = None;
    for item in rx {
        if failure.is_some() {
            continue; // keep draining so the receiver never blocks on a dead writer
        }
        let r = match item {
            Item::Message { topic, sequence, log_time, publish_time, data } => {
                let header = MessageHeader { channel_id: channels[topic], sequence, log_time, publish_time };
                w.write_to_known_channel(&header, &data).map(|_| written[topic] += 1)
            }
            Item::Metadata(m) => w.write_metadata(&m),
        };
        if let Err(e) = r {
            failure = Some(format!("writing the recording: {e}"));
        }
    }
    if let Some(e) = failure {
        return Err(e);
    }
    w.finish().map_err(|e| format!("finishing the recording: {e}"))?;
    let mut buf = w.into_inner();
    std::io::Write::flush(&mut buf).map_err(|e| format!("writing the recording: {e}"))?;
    if let Ok(f) = buf.into_inner() {
        let _ = f.sync_all();
    }
    Ok(written)
}

/// One topic's subscriber and what the receive loop keeps of it.
struct Tap<M: core::fmt::Debug + ZeroCopySend + Copy + 'static> {
    topic: usize,
    sub: Subscriber<Ipc, M, ()>,
    to_json: fn(&M, u64) -> Value,
    header: fn(&M) -> &Header,
}

/// Per-topic counts and the last sequence number seen (for the gaps).
struct Tally {
    counts: Vec<TopicCount>,
    last_seq: Vec<u64>,
}

impl<M: core::fmt::Debug + ZeroCopySend + Copy + 'static> Tap<M> {
    /// Receives everything queued; how many.
    fn drain(&self, tx: &SyncSender<Item>, tally: &mut Tally) -> usize {
        let mut got = 0;
        while let Ok(Some(sample)) = self.sub.receive() {
            got += 1;
            let receive_ns = monotonic_ns();
            let m: &M = &sample;
            let h = *(self.header)(m);
            let c = &mut tally.counts[self.topic];
            c.received += 1;
            let last = &mut tally.last_seq[self.topic];
            if *last != 0 && h.seq > *last + 1 {
                c.missed += h.seq - *last - 1;
            }
            // A restarted publisher starts again from 1: no gap to count.
            *last = h.seq;
            let data = serde_json::to_vec(&(self.to_json)(m, receive_ns)).unwrap_or_default();
            drop(sample);
            let item = Item::Message {
                topic: self.topic,
                sequence: h.seq as u32,
                log_time: h.publish_ns,
                publish_time: receive_ns,
                data,
            };
            match tx.try_send(item) {
                Ok(()) => {}
                Err(TrySendError::Full(_)) | Err(TrySendError::Disconnected(_)) => c.dropped += 1,
            }
        }
        got
    }
}

fn tap<M: Message>(
    node: &msg::iceoryx2::prelude::Node<Ipc>,
    names: &ServiceNames,
    qos: Qos,
    topic: usize,
    to_json: fn(&M, u64) -> Value,
) -> Result<Tap<M>, String> {
    let svc = msg::open_service::<M>(node, names, qos).map_err(|e| format!("{}: {e}", M::SERVICE))?;
    let sub = svc
        .subscriber_builder()
        .buffer_size(M::OBSERVER_BUFFER)
        .create()
        .map_err(|e| format!("{}: cannot subscribe: {e:?}", M::SERVICE))?;
    Ok(Tap { topic, sub, to_json, header: |m: &M| m.header() })
}

fn receive_loop(
    names: &ServiceNames,
    services: &[String],
    topics: Vec<String>,
    tx: SyncSender<Item>,
    stop: &AtomicBool,
    ready: SyncSender<Result<(), String>>,
) -> Vec<TopicCount> {
    let counts: Vec<TopicCount> =
        topics.iter().map(|t| TopicCount { topic: t.clone(), ..Default::default() }).collect();
    let mut tally = Tally { last_seq: vec![0; counts.len()], counts };
    let opened = (|| {
        let node = msg::node("record", names).map_err(|e| e.to_string())?;
        let lv = Qos::LATEST_VALUE;
        let state = tap::<JointState>(&node, names, lv, 0, topics::joint_state)?;
        let torque = tap::<TorqueCommand>(&node, names, lv, 1, topics::torque_command)?;
        let obstacles = tap::<ObstacleSet>(&node, names, lv, 2, topics::obstacle_set)?;
        let horizon = tap::<Horizon>(&node, names, lv, 3, topics::horizon)?;
        let goal = tap::<Goal>(&node, names, Qos::GOAL, 4, topics::goal)?;
        let goal_status = tap::<GoalStatus>(&node, names, Qos::GOAL_STATUS, 5, topics::goal_status)?;
        let mut status = Vec::new();
        for (i, s) in services.iter().enumerate() {
            let full = names.status(s);
            let svc = msg::open_named::<ServiceStatus>(&node, &full, lv).map_err(|e| format!("{full}: {e}"))?;
            let sub = msg::subscriber(&svc, lv).map_err(|e| format!("{full}: {e}"))?;
            status.push(Tap {
                topic: 6 + i,
                sub,
                to_json: topics::service_status,
                header: |m: &ServiceStatus| &m.header,
            });
        }
        Ok::<_, String>((node, state, torque, obstacles, horizon, goal, goal_status, status))
    })();
    let (_node, state, torque, obstacles, horizon, goal, goal_status, status) = match opened {
        Ok(p) => {
            let _ = ready.send(Ok(()));
            p
        }
        Err(e) => {
            let _ = ready.send(Err(format!("recorder: {e}")));
            return tally.counts;
        }
    };
    let drain_all = |tally: &mut Tally| {
        let mut got = state.drain(&tx, tally)
            + torque.drain(&tx, tally)
            + obstacles.drain(&tx, tally)
            + horizon.drain(&tx, tally)
            + goal.drain(&tx, tally)
            + goal_status.drain(&tx, tally);
        for s in &status {
            got += s.drain(&tx, tally);
        }
        got
    };
    while !stop.load(Ordering::Acquire) {
        if drain_all(&mut tally) == 0 {
            // The deepest queue (256 states at 1 kHz) outlasts this by far.
            std::thread::sleep(Duration::from_millis(1));
        }
    }
    drain_all(&mut tally);
    tally.counts
}
