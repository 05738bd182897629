//! Reading a recording back with the `mcap` crate's reader: its channels,
//! metadata records and every message as JSON, refusing (with the reason)
//! a file that is not MCAP, is truncated, or was not written by horizon.

use std::collections::BTreeMap;
use std::path::Path;

use serde_json::Value;

/// One recorded message.
#[derive(Debug, Clone)]
pub struct Recorded {
    /// MCAP log time: the message's publish stamp (CLOCK_MONOTONIC ns).
    pub log_time: u64,
    /// MCAP publish time: the recorder's receive stamp (CLOCK_MONOTONIC ns).
    pub publish_time: u64,
    /// The message as JSON.
    pub value: Value,
}

/// One channel of a recording.
#[derive(Debug, Clone)]
pub struct ChannelInfo {
    /// Its topic (`arm/state`, …).
    pub topic: String,
    /// Its schema's name (`horizon.JointState`, …); empty without a schema.
    pub schema: String,
    /// Its schema's encoding (`jsonschema`).
    pub schema_encoding: String,
    /// Its message encoding (`json`).
    pub message_encoding: String,
}

/// A whole recording.
#[derive(Debug, Clone, Default)]
pub struct Recording {
    /// The channels, by topic.
    pub channels: BTreeMap<String, ChannelInfo>,
    /// The metadata records, by name.
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// Every message, by topic, in file order.
    pub messages: BTreeMap<String, Vec<Recorded>>,
}

impl Recording {
    /// The messages of `topic` (empty when there are none).
    pub fn topic(&self, topic: &str) -> &[Recorded] {
        self.messages.get(topic).map_or(&[], |v| v.as_slice())
    }
    /// Metadata value `key` of record `name`.
    pub fn meta(&self, name: &str, key: &str) -> Option<&str> {
        self.metadata.get(name).and_then(|m| m.get(key)).map(String::as_str)
    }
}

/// Reads the recording at `path`. The error names the file and what is wrong
/// with it (not MCAP, truncated, a message that is not JSON).
pub fn read(path: &Path) -> Result<Recording, String> {
    let bad = |what: String| format!("{}: {what}", path.display());
    let buf = std::fs::read(path).map_err(|e| bad(format!("cannot read: {e}")))?;
    if buf.len() < mcap::MAGIC.len() || &buf[..mcap::MAGIC.len()] != mcap::MAGIC {
        return Err(bad("not an MCAP file (it does not start with the MCAP magic bytes)".into()));
    }
    let summary = match mcap::Summary::read(&buf) {
        Ok(Some(s)) => s,
        Ok(None) => {
            return Err(bad("an MCAP file without a summary section (not written by `horizon record`?)".into()))
        }
        Err(e) => {
            return Err(bad(format!("not a whole MCAP file (truncated, or a recorder that did not finish?): {e}")))
        }
    };
    let mut rec = Recording::default();
    for c in summary.channels.values() {
        let (schema, schema_encoding) =
            c.schema.as_ref().map_or((String::new(), String::new()), |s| (s.name.clone(), s.encoding.clone()));
        rec.channels.insert(
            c.topic.clone(),
            ChannelInfo {
                topic: c.topic.clone(),
                schema,
                schema_encoding,
                message_encoding: c.message_encoding.clone(),
            },
        );
    }
    for idx in &summary.metadata_indexes {
        let m = mcap::read::metadata(&buf, idx).map_err(|e| bad(format!("metadata record {:?}: {e}", idx.name)))?;
        rec.metadata.insert(m.name, m.metadata);
    }
    let stream = mcap::MessageStream::new(&buf).map_err(|e| bad(format!("cannot read the messages: {e}")))?;
    for m in stream {
        let m = m.map_err(|e| bad(format!("a broken record: {e}")))?;
        let value: Value = serde_json::from_slice(&m.data)
            .map_err(|e| bad(format!("a message on {} is not JSON: {e}", m.channel.topic)))?;
        rec.messages.entry(m.channel.topic.clone()).or_default().push(Recorded {
            log_time: m.log_time,
            publish_time: m.publish_time,
            value,
        });
    }
    Ok(rec)
}
