//! The summary of a run remade from its recording alone: per-topic counts
//! and sequence gaps, the latencies the stamps give (publish → recorder per
//! topic; state → torque, state → horizon, torque → applied state through
//! the loop), the planner's statuses and solve times, the goals' outcomes,
//! and (given the arm) the clearance of every recorded state against the
//! obstacle set recorded before it.

use horizon_arm::{Arm, Joints, Obstacle};
use horizon_rt::hdrhistogram::Histogram;
use serde_json::{json, Value};

use super::reader::{Recorded, Recording};

/// A distribution of latencies (ns), summarised in µs.
#[derive(Default)]
pub struct Latency {
    values: Vec<u64>,
}

impl Latency {
    /// Adds one latency (ns); a negative one (clock skew cannot happen on
    /// one CLOCK_MONOTONIC, but a hand-made file may have it) counts as 0.
    pub fn push(&mut self, later: u64, earlier: u64) {
        self.values.push(later.saturating_sub(earlier));
    }
    /// `{count, p50, p99, p999, max}` in µs (null figures when empty).
    pub fn to_json(&self) -> Value {
        let mut v = self.values.clone();
        v.sort_unstable();
        let at = |p: f64| -> Value {
            if v.is_empty() {
                return Value::Null;
            }
            let k = ((p / 100.0 * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1;
            json!(v[k] as f64 / 1e3)
        };
        json!({ "count": v.len(), "p50": at(50.0), "p99": at(99.0), "p999": at(99.9), "max": at(100.0) })
    }
    /// The whole distribution as (percentile, µs) points, for a latency plot.
    pub fn curve(&self) -> Vec<(f64, f64)> {
        let Ok(mut h) = Histogram::<u64>::new(3) else { return Vec::new() };
        for &x in &self.values {
            let _ = h.record(x.max(1));
        }
        horizon_rt::percentile_curve(&h, 8)
    }
}

fn u(v: &Value, k: &str) -> u64 {
    v[k].as_u64().unwrap_or(0)
}
fn publish_ns(m: &Recorded) -> u64 {
    m.log_time
}

/// The latencies a recording's stamps give, by name, in display order.
pub fn latencies(rec: &Recording) -> Vec<(String, Latency)> {
    let mut out = Vec::new();
    for (topic, msgs) in &rec.messages {
        let mut l = Latency::default();
        for m in msgs {
            l.push(m.publish_time, m.log_time);
        }
        out.push((format!("{topic} → recorder"), l));
    }
    // Through the loop: a torque's origin is the state it was computed
    // from, a horizon's the state it was planned from.
    let mut through = |topic: &str, name: &str| {
        let mut l = Latency::default();
        for m in rec.topic(topic) {
            let h = &m.value["header"];
            if u(h, "origin_ns") > 0 {
                l.push(u(h, "publish_ns"), u(h, "origin_ns"));
            }
        }
        out.push((name.to_string(), l));
    };
    through("arm/torque", "state → torque published");
    through("plan/horizon", "state → horizon published");
    // A state names the torque applied over the step that led to it.
    let torque_at: std::collections::HashMap<u64, u64> =
        rec.topic("arm/torque").iter().map(|m| (u(&m.value["header"], "seq"), publish_ns(m))).collect();
    let mut applied = Latency::default();
    for m in rec.topic("arm/state") {
        if let Some(&t) = torque_at.get(&u(&m.value, "applied_torque_seq")) {
            applied.push(publish_ns(m), t);
        }
    }
    out.push(("torque → state that applied it".into(), applied));
    out
}

/// One topic's counts: messages, first and last sequence numbers, and the
/// gaps between consecutive ones (samples the recording lacks).
fn topic_counts(msgs: &[Recorded]) -> Value {
    let seqs: Vec<u64> = msgs.iter().map(|m| u(&m.value["header"], "seq")).collect();
    let gaps: u64 = seqs.windows(2).map(|w| if w[1] > w[0] { w[1] - w[0] - 1 } else { 0 }).sum();
    let span_s = match (msgs.iter().map(|m| m.log_time).min(), msgs.iter().map(|m| m.log_time).max()) {
        (Some(a), Some(b)) if b > a => Some((b - a) as f64 * 1e-9),
        _ => None,
    };
    json!({
        "messages": msgs.len(),
        "first_seq": seqs.first(),
        "last_seq": seqs.last(),
        "gaps": gaps,
        "rate_hz": span_s.map(|s| ((msgs.len() as f64 - 1.0) / s * 10.0).round() / 10.0),
    })
}

fn obstacles_of(v: &Value) -> Vec<Obstacle> {
    v["obstacles"]
        .as_array()
        .map(|a| {
            a.iter()
                .map(|o| {
                    let f = |k: &str| o[k].as_f64().unwrap_or(0.0);
                    Obstacle::round(f("x"), f("y"), f("radius"))
                })
                .collect()
        })
        .unwrap_or_default()
}

/// Joint values `key` of a recorded message as [`Joints`].
pub fn joints(v: &Value, key: &str) -> Joints {
    let mut j = Joints::zeros();
    for (i, x) in v[key].as_array().into_iter().flatten().enumerate().take(horizon_arm::MAX_LINKS) {
        j[i] = x.as_f64().unwrap_or(0.0);
    }
    j
}

/// The clearance of every recorded state against the newest obstacle set
/// published before it: `{min_clearance, collision_samples, collisions}`
/// (collisions: entries into clearance < 0), or null without obstacles.
fn clearance(rec: &Recording, arm: &Arm) -> Value {
    let mut sets: Vec<(u64, Vec<Obstacle>)> =
        rec.topic("world/obstacles").iter().map(|m| (m.log_time, obstacles_of(&m.value))).collect();
    if sets.is_empty() {
        return Value::Null;
    }
    sets.sort_by_key(|s| s.0);
    let mut states: Vec<&Recorded> = rec.topic("arm/state").iter().collect();
    states.sort_by_key(|m| m.log_time);
    let (mut k, mut min, mut samples, mut entries, mut inside) = (0usize, f64::INFINITY, 0u64, 0u64, false);
    for s in states {
        while k + 1 < sets.len() && sets[k + 1].0 <= s.log_time {
            k += 1;
        }
        if sets[k].0 > s.log_time || sets[k].1.is_empty() {
            continue;
        }
        let c = arm.clearance(&joints(&s.value, "q"), &sets[k].1).value;
        if c.is_finite() {
            min = min.min(c);
        }
        if c < 0.0 {
            samples += 1;
            if !inside {
                entries += 1;
            }
        }
        inside = c < 0.0;
    }
    json!({
        "min_clearance": min.is_finite().then_some(min),
        "collision_samples": samples,
        "collisions": entries,
        "against": "the newest recorded world/obstacles set before each state",
    })
}

/// The summary of `rec` (`arm`: the experiment's, for the clearance).
pub fn summarize(rec: &Recording, arm: Option<&Arm>) -> Value {
    let topics: serde_json::Map<String, Value> =
        rec.channels.keys().map(|t| (t.clone(), topic_counts(rec.topic(t)))).collect();
    let lat: serde_json::Map<String, Value> = latencies(rec).iter().map(|(k, l)| (k.clone(), l.to_json())).collect();
    let horizons = rec.topic("plan/horizon");
    let mut by_status = std::collections::BTreeMap::<i64, u64>::new();
    let mut solve = Latency::default();
    for h in horizons {
        *by_status.entry(h.value["status"].as_i64().unwrap_or(0)).or_default() += 1;
        solve.push(u(&h.value, "solve_ns"), 0);
    }
    let goals: Vec<Value> = rec
        .topic("plan/goal_status")
        .iter()
        .map(|m| json!({ "goal_id": m.value["goal_id"], "state": m.value["state_name"], "t": m.value["t"] }))
        .collect();
    let recorded_report: Option<Value> = rec.meta("report", "json").and_then(|s| serde_json::from_str(s).ok());
    let pick = |k: &str| recorded_report.as_ref().map_or(Value::Null, |r| r[k].clone());
    json!({
        "run_id": rec.meta("horizon", "run_id"),
        "experiment": rec.meta("experiment", "path"),
        "topics": topics,
        "latency_us": lat,
        "planner": {
            "horizons": horizons.len(),
            "by_status": by_status.iter().map(|(s, n)| (s.to_string(), json!(n))).collect::<serde_json::Map<_, _>>(),
            "solve_us": solve.to_json(),
        },
        "goal_statuses": goals,
        "clearance": arm.map_or(Value::Null, |a| clearance(rec, a)),
        "run_report": {
            "present": recorded_report.is_some(),
            "collisions": pick("collisions"),
            "min_clearance": pick("min_clearance"),
            "goal_reached": pick("goal_reached"),
            "recorded": pick("recorded"),
            "recording_dropped": pick("recording_dropped"),
        },
        "recording": rec.metadata.get("recording"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn latency_percentiles_are_nearest_rank() {
        let mut l = Latency::default();
        for x in 1..=100u64 {
            l.push(x * 1000, 0);
        }
        let v = l.to_json();
        assert_eq!(v["count"], 100);
        assert_eq!(v["p50"], 50.0);
        assert_eq!(v["p99"], 99.0);
        assert_eq!(v["max"], 100.0);
        assert!(Latency::default().to_json()["p50"].is_null());
    }
}
