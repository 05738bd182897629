//! The zenoh session of a bridge: peer mode (no router between the two
//! hosts), the endpoints given explicitly, multicast scouting off unless
//! asked for (a robot's network should not find planners by itself), and
//! zenoh's shared memory off (this crate is built without it; the
//! messages are copied into iceoryx2's shared memory on each side).

use zenoh::{Config, Session, Wait};

/// How a bridge reaches its peer.
#[derive(Clone, Debug, Default)]
pub struct LinkOptions {
    /// zenoh endpoints to listen on (`tcp/0.0.0.0:7447`).
    pub listen: Vec<String>,
    /// zenoh endpoints to connect to (`tcp/10.0.0.2:7447`).
    pub connect: Vec<String>,
    /// Find peers by UDP multicast scouting as well.
    pub scout: bool,
    /// Further zenoh settings, `(key, JSON5 value)`, applied last
    /// (`transport/link/tx/queue/batching/enabled`, `false`).
    pub set: Vec<(String, String)>,
}

/// Parses one `--zenoh KEY=VALUE` (VALUE in JSON5).
pub fn check_setting(s: &str) -> Result<(String, String), String> {
    match s.split_once('=') {
        Some((k, v)) if !k.trim().is_empty() && !v.trim().is_empty() => {
            Ok((k.trim().to_string(), v.trim().to_string()))
        }
        _ => Err(format!(
            "expected a zenoh setting KEY=JSON5 (e.g. transport/link/tx/queue/batching/enabled=false), got {s:?}"
        )),
    }
}

/// Checks one endpoint: `tcp/HOST:PORT` (the one transport this build has).
pub fn check_endpoint(e: &str) -> Result<String, String> {
    let Some(addr) = e.strip_prefix("tcp/") else {
        return Err(format!("expected a zenoh endpoint tcp/HOST:PORT, got {e:?}"));
    };
    let ok = addr.rsplit_once(':').is_some_and(|(host, port)| !host.is_empty() && port.parse::<u16>().is_ok());
    if ok {
        Ok(e.to_string())
    } else {
        Err(format!("expected a zenoh endpoint tcp/HOST:PORT, got {e:?}"))
    }
}

/// The zenoh configuration of `opts`.
pub fn config(opts: &LinkOptions) -> Result<Config, String> {
    let json = |v: &[String]| serde_json::to_string(v).unwrap_or_else(|_| "[]".into());
    let mut c = Config::default();
    let mut set = |key: &str, value: &str| c.insert_json5(key, value).map_err(|e| format!("zenoh config {key}: {e}"));
    set("mode", "\"peer\"")?;
    set("listen/endpoints", &json(&opts.listen))?;
    set("connect/endpoints", &json(&opts.connect))?;
    set("scouting/multicast/enabled", if opts.scout { "true" } else { "false" })?;
    // Keep retrying a peer that is not up yet (the two halves start in any
    // order, and a cut link comes back): every 250 ms at most.
    set("connect/timeout_ms", "-1")?;
    set("connect/exit_on_failure", "false")?;
    set("connect/retry", "{ period_init_ms: 100, period_max_ms: 250, period_increase_factor: 2 }")?;
    set("listen/exit_on_failure", "true")?;
    // Room for 16 express messages per priority in flight (zenoh's default
    // is 2 batches): a stream at 1 kHz then survives a 16 ms stall of the
    // TX thread on a loaded host instead of dropping after 1 ms.
    set("transport/link/tx/queue/size", "{ control: 2, real_time: 16, interactive_high: 16, interactive_low: 2, data_high: 2, data: 2, data_low: 2, background: 2 }")?;
    // No peer found by gossip either: exactly the endpoints given (unless scouting).
    set("scouting/gossip/enabled", if opts.scout { "true" } else { "false" })?;
    for (k, v) in &opts.set {
        set(k, v)?;
    }
    Ok(c)
}

impl LinkOptions {
    /// Whether the options give a way to reach the peer, and a zenoh
    /// configuration can be built from them (checked before anything opens).
    pub fn check(&self) -> Result<(), String> {
        if self.listen.is_empty() && self.connect.is_empty() && !self.scout {
            return Err("no way to reach the peer: give --listen ENDPOINT, --connect ENDPOINT or --scout".into());
        }
        config(self).map(|_| ())
    }
}

/// Opens the session (blocking until zenoh's runtime is up and the
/// listeners are bound).
pub fn open(opts: &LinkOptions) -> Result<Session, String> {
    opts.check()?;
    zenoh::open(config(opts)?).wait().map_err(|e| format!("zenoh: {e}"))
}
