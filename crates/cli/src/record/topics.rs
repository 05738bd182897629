//! What a recording holds per topic: the MCAP channel's topic name, the JSON
//! schema of its messages, and each message type as JSON. Arrays hold the
//! used entries only (the first `n` joints, `count` obstacles, `nodes`
//! horizon nodes), so that Foxglove plots `q[0]`, `tau[1]`,
//! `obstacles[0].x` or a horizon's `q[k][i]` without plugins.

use horizon_messages::service_status::name_str;
use horizon_messages::{
    goal_state, Goal, GoalStatus, Header, Horizon, JointState, ObstacleSet, ServiceStatus, StatusPercentiles,
    TorqueCommand, MAX_JOINTS, MAX_NODES,
};
use serde_json::{json, Value};

/// The schema name of each message type (MCAP schema record name), by topic.
pub const SCHEMA_NAMES: [(&str, &str); 7] = [
    ("arm/state", "horizon.JointState"),
    ("arm/torque", "horizon.TorqueCommand"),
    ("world/obstacles", "horizon.ObstacleSet"),
    ("plan/horizon", "horizon.Horizon"),
    ("plan/goal", "horizon.Goal"),
    ("plan/goal_status", "horizon.GoalStatus"),
    ("status/", "horizon.ServiceStatus"),
];

/// The schema name of `topic` (`status/<service>` topics share one).
pub fn schema_name(topic: &str) -> &'static str {
    // Exact names ("plan/goal" is a prefix of "plan/goal_status"); only the
    // status topics are matched by their prefix.
    SCHEMA_NAMES
        .iter()
        .find(|(t, _)| if t.ends_with('/') { topic.starts_with(t) } else { topic == *t })
        .map_or("horizon.Unknown", |(_, s)| s)
}

fn header_json(h: &Header) -> Value {
    json!({ "seq": h.seq, "publish_ns": h.publish_ns, "origin_ns": h.origin_ns })
}

fn used(v: &[f64], n: u32) -> &[f64] {
    &v[..(n as usize).min(v.len())]
}

/// A [`JointState`] as JSON; `receive_ns` is the recorder's receive stamp.
pub fn joint_state(s: &JointState, receive_ns: u64) -> Value {
    json!({
        "header": header_json(&s.header), "receive_ns": receive_ns, "n": s.n, "t": s.t,
        "applied_torque_seq": s.applied_torque_seq,
        "q": used(&s.q, s.n), "qd": used(&s.qd, s.n), "tau": used(&s.tau, s.n),
    })
}

/// A [`TorqueCommand`] as JSON.
pub fn torque_command(c: &TorqueCommand, receive_ns: u64) -> Value {
    json!({
        "header": header_json(&c.header), "receive_ns": receive_ns, "n": c.n, "mode": c.mode,
        "state_seq": c.state_seq, "horizon_seq": c.horizon_seq, "seen_horizon_seq": c.seen_horizon_seq,
        "tau": used(&c.tau, c.n),
    })
}

/// An [`ObstacleSet`] as JSON.
pub fn obstacle_set(o: &ObstacleSet, receive_ns: u64) -> Value {
    let obstacles: Vec<Value> =
        o.active().iter().map(|b| json!({ "x": b.x, "y": b.y, "vx": b.vx, "vy": b.vy, "radius": b.radius })).collect();
    json!({
        "header": header_json(&o.header), "receive_ns": receive_ns, "count": o.count, "t": o.t,
        "obstacles": obstacles,
    })
}

/// A [`Horizon`] as JSON: the used nodes, each of `n` joints (the feedback
/// gains are left out: 2n² numbers a node that no plot wants).
pub fn horizon(h: &Horizon, receive_ns: u64) -> Value {
    let m = (h.nodes as usize).min(MAX_NODES);
    let n = (h.n as usize).min(MAX_JOINTS);
    let rows = |a: &[[f64; MAX_JOINTS]; MAX_NODES]| a[..m].iter().map(|r| r[..n].to_vec()).collect::<Vec<_>>();
    json!({
        "header": header_json(&h.header), "receive_ns": receive_ns, "n": h.n, "nodes": h.nodes,
        "status": h.status, "flags": h.flags, "state_seq": h.state_seq, "obstacle_seq": h.obstacle_seq,
        "t0_ns": h.t0_ns, "valid_until_ns": h.valid_until_ns, "solve_ns": h.solve_ns, "iterations": h.iterations,
        "q0": &h.q0[..n], "qd0": &h.qd0[..n], "t": &h.t[..m],
        "q": rows(&h.q), "qd": rows(&h.qd), "tau": rows(&h.tau),
    })
}

/// A [`Goal`] as JSON.
pub fn goal(g: &Goal, receive_ns: u64) -> Value {
    json!({
        "header": header_json(&g.header), "receive_ns": receive_ns, "goal_id": g.goal_id, "n": g.n,
        "flags": g.flags, "deadline_ns": g.deadline_ns, "q": used(&g.q, g.n), "qd": used(&g.qd, g.n),
    })
}

/// A [`GoalStatus`] as JSON (with the state's name beside its code).
pub fn goal_status(s: &GoalStatus, receive_ns: u64) -> Value {
    json!({
        "header": header_json(&s.header), "receive_ns": receive_ns, "goal_id": s.goal_id, "state": s.state,
        "state_name": goal_state::name(s.state), "t": s.t, "elapsed_s": s.elapsed_s, "distance": s.distance,
    })
}

fn percentiles_json(p: &StatusPercentiles) -> Value {
    json!({ "count": p.count, "p50_ns": p.p50_ns, "p99_ns": p.p99_ns, "p999_ns": p.p999_ns, "max_ns": p.max_ns })
}

/// A [`ServiceStatus`] as JSON.
pub fn service_status(s: &ServiceStatus, receive_ns: u64) -> Value {
    let c = &s.counters;
    let series: Vec<Value> = s
        .series()
        .iter()
        .map(|x| json!({ "name": name_str(&x.name), "window": percentiles_json(&x.window), "run": percentiles_json(&x.run) }))
        .collect();
    json!({
        "header": header_json(&s.header), "receive_ns": receive_ns, "pid": s.pid, "incarnation": s.incarnation,
        "service": s.service_name(), "start_ns": s.start_ns, "epoch_ns": s.epoch_ns,
        "window_start_ns": s.window_start_ns, "window_end_ns": s.window_end_ns,
        "counters": {
            "ticks": c.ticks, "deadline_misses": c.deadline_misses, "published": c.published,
            "received": c.received, "rejected": c.rejected, "lost": c.lost, "collisions": c.collisions,
        },
        "series": series,
    })
}

fn int() -> Value {
    json!({ "type": "integer" })
}
fn number() -> Value {
    json!({ "type": "number" })
}
fn numbers(what: &str) -> Value {
    json!({ "type": "array", "items": { "type": "number" }, "description": what })
}
fn object(title: &str, props: Value) -> Value {
    let required: Vec<String> = props.as_object().map(|m| m.keys().cloned().collect()).unwrap_or_default();
    json!({ "type": "object", "title": title, "properties": props, "required": required })
}
fn header_schema() -> Value {
    object(
        "horizon.Header",
        json!({
            "seq": { "type": "integer", "description": "per-publisher sequence number from 1" },
            "publish_ns": { "type": "integer", "description": "CLOCK_MONOTONIC ns just before send" },
            "origin_ns": { "type": "integer", "description": "publish_ns of the oldest input" },
        }),
    )
}
fn receive() -> Value {
    json!({ "type": "integer", "description": "CLOCK_MONOTONIC ns when the recorder received it" })
}

/// The JSON schema (draft 2020-12, as Foxglove reads it) of `topic`'s messages.
pub fn schema(topic: &str) -> Value {
    let mut s = match schema_name(topic) {
        "horizon.JointState" => object(
            "horizon.JointState",
            json!({
                "header": header_schema(), "receive_ns": receive(), "n": int(), "t": number(),
                "applied_torque_seq": int(),
                "q": numbers("joint angles (rad), first n"), "qd": numbers("joint velocities (rad/s), first n"),
                "tau": numbers("applied torque (N m), first n"),
            }),
        ),
        "horizon.TorqueCommand" => object(
            "horizon.TorqueCommand",
            json!({
                "header": header_schema(), "receive_ns": receive(), "n": int(), "mode": int(), "state_seq": int(),
                "horizon_seq": int(), "seen_horizon_seq": int(), "tau": numbers("commanded torque (N m), first n"),
            }),
        ),
        "horizon.ObstacleSet" => object(
            "horizon.ObstacleSet",
            json!({
                "header": header_schema(), "receive_ns": receive(), "count": int(), "t": number(),
                "obstacles": { "type": "array", "items": object("horizon.ObstacleState", json!({
                    "x": number(), "y": number(), "vx": number(), "vy": number(), "radius": number(),
                })) },
            }),
        ),
        "horizon.Horizon" => {
            let nodes =
                |what: &str| json!({ "type": "array", "items": numbers(what), "description": "one row per node" });
            object(
                "horizon.Horizon",
                json!({
                    "header": header_schema(), "receive_ns": receive(), "n": int(), "nodes": int(), "status": int(),
                    "flags": int(), "state_seq": int(), "obstacle_seq": int(), "t0_ns": int(),
                    "valid_until_ns": int(), "solve_ns": int(), "iterations": int(),
                    "q0": numbers("initial joint angles"), "qd0": numbers("initial joint velocities"),
                    "t": numbers("node times (s after t0_ns)"), "q": nodes("joint angles (rad)"),
                    "qd": nodes("joint velocities (rad/s)"), "tau": nodes("torques (N m)"),
                }),
            )
        }
        "horizon.Goal" => object(
            "horizon.Goal",
            json!({
                "header": header_schema(), "receive_ns": receive(), "goal_id": int(), "n": int(), "flags": int(),
                "deadline_ns": int(), "q": numbers("goal angles"), "qd": numbers("goal velocities"),
            }),
        ),
        "horizon.GoalStatus" => object(
            "horizon.GoalStatus",
            json!({
                "header": header_schema(), "receive_ns": receive(), "goal_id": int(), "state": int(),
                "state_name": { "type": "string" }, "t": number(), "elapsed_s": number(), "distance": number(),
            }),
        ),
        _ => {
            let p = object(
                "horizon.StatusPercentiles",
                json!({ "count": int(), "p50_ns": int(), "p99_ns": int(), "p999_ns": int(), "max_ns": int() }),
            );
            object(
                "horizon.ServiceStatus",
                json!({
                    "header": header_schema(), "receive_ns": receive(), "pid": int(), "incarnation": int(),
                    "service": { "type": "string" }, "start_ns": int(), "epoch_ns": int(),
                    "window_start_ns": int(), "window_end_ns": int(),
                    "counters": object("horizon.StatusCounters", json!({
                        "ticks": int(), "deadline_misses": int(), "published": int(), "received": int(),
                        "rejected": int(), "lost": int(), "collisions": int(),
                    })),
                    "series": { "type": "array", "items": object("horizon.SeriesStatus", json!({
                        "name": { "type": "string" }, "window": p.clone(), "run": p,
                    })) },
                }),
            )
        }
    };
    s["$schema"] = json!("https://json-schema.org/draft/2020-12/schema");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_state_carries_its_first_n_values_and_both_stamps() {
        let mut s = JointState { n: 2, t: 0.5, ..Default::default() };
        s.header = Header { seq: 7, publish_ns: 100, origin_ns: 100 };
        s.q[0] = 1.0;
        s.q[1] = 2.0;
        s.q[2] = 9.0;
        let v = joint_state(&s, 150);
        assert_eq!(v["q"], json!([1.0, 2.0]));
        assert_eq!(v["header"]["publish_ns"], 100);
        assert_eq!(v["receive_ns"], 150);
    }

    #[test]
    fn every_topic_has_a_schema_that_names_every_field_it_writes() {
        let mut h = Horizon::boxed_zeroed();
        h.n = 2;
        h.nodes = 3;
        let samples = [
            ("arm/state", joint_state(&JointState::default(), 0)),
            ("arm/torque", torque_command(&TorqueCommand::default(), 0)),
            ("world/obstacles", obstacle_set(&ObstacleSet::default(), 0)),
            ("plan/horizon", horizon(&h, 0)),
            ("plan/goal", goal(&Goal::default(), 0)),
            ("plan/goal_status", goal_status(&GoalStatus::default(), 0)),
            ("status/plant", service_status(&ServiceStatus::default(), 0)),
        ];
        for (topic, v) in samples {
            let s = schema(topic);
            let props = s["properties"].as_object().unwrap();
            for k in v.as_object().unwrap().keys() {
                assert!(props.contains_key(k), "{topic}: {k} not in its schema");
            }
            assert_eq!(props.len(), v.as_object().unwrap().len(), "{topic}");
        }
        assert_eq!(horizon(&h, 0)["q"].as_array().unwrap().len(), 3);
        assert_eq!(schema_name("plan/goal_status"), "horizon.GoalStatus");
        assert_eq!(schema_name("plan/goal"), "horizon.Goal");
        assert_eq!(schema_name("status/planner"), "horizon.ServiceStatus");
    }
}
