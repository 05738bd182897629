//! What a bridge did, per topic: its counters while it runs and the JSON
//! summary it prints at the end (one line, like every service's).

use horizon_rt::{LatencySummary, RtReport};
use horizon_service::Exit;
use serde::{Deserialize, Serialize};

use crate::topics::{Direction, Side};

/// The counters of one topic through one bridge.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Counters {
    /// Out: samples taken from the domain. In: payloads received over zenoh.
    pub received: u64,
    /// Out: sent over zenoh. In: published into the domain.
    pub forwarded: u64,
    /// In: payloads whose length is not the message's size (never published).
    pub rejected_size: u64,
    /// In: payloads of the right size with sequence number 0 (never published).
    pub rejected_unpublished: u64,
    /// Out: zenoh put failures. In: iceoryx2 loan or send failures.
    pub failures: u64,
    /// Forwarded messages whose sequence number did not follow the
    /// last one's (samples the latest-value ports or the link skipped, or
    /// a restarted publisher).
    pub seq_jumps: u64,
    /// The last forwarded message's sequence number (0: none).
    pub last_seq: u64,
    /// In: CLOCK_MONOTONIC ns of this host when the last forwarded
    /// message arrived (what a receiver judges its age by, without the
    /// sender's clock). Out: when it was taken.
    pub last_receive_ns: u64,
}

impl Counters {
    /// Notes a forwarded message of sequence number `seq`, received at `now_ns`.
    pub fn forwarded(&mut self, seq: u64, now_ns: u64) {
        if self.last_seq != 0 && seq != self.last_seq + 1 {
            self.seq_jumps += 1;
        }
        self.forwarded += 1;
        self.last_seq = seq;
        self.last_receive_ns = now_ns;
    }
}

/// One topic of the summary.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TopicSummary {
    /// The relative topic (`arm/state`, …).
    pub topic: String,
    /// Which way it went through this bridge.
    pub direction: Direction,
    /// Its counters.
    #[serde(flatten)]
    pub counters: Counters,
    /// Out: publish stamp → taken by the bridge (µs, this host's clock:
    /// the polling delay). In: received from zenoh → published into the
    /// domain (µs: the bridge's own forwarding time).
    pub latency_us: LatencySummary,
}

/// What `horizon-bridge` reports at the end of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BridgeSummary {
    /// `bridge`.
    pub service: String,
    /// The run id.
    pub run_id: String,
    /// How the run ended.
    pub exit: Exit,
    /// Which host's half it served.
    pub side: Side,
    /// The zenoh endpoints it listened on and connected to.
    pub listen: Vec<String>,
    /// The zenoh endpoints it connected to.
    pub connect: Vec<String>,
    /// Whether multicast scouting was on.
    pub scout: bool,
    /// The iceoryx2 config file of its domain (`HORIZON_IOX2_CONFIG`), if any.
    pub domain: Option<String>,
    /// zenoh peers seen at the end.
    pub peers: u64,
    /// Every topic it carried.
    pub topics: Vec<TopicSummary>,
    /// What the OS granted its polling thread.
    pub rt: RtReport,
}
