//! The catalog of every message type: its iceoryx2 type name, size,
//! alignment, every field's offset, element type and array shape, and the
//! service it travels on, for bindings in other languages (`horizon messages
//! --json`, checked by the Python package's tests).
//!
//! The table cannot drift from the types: offsets and sizes come from
//! `offset_of!`/`size_of`, each listed field's declared type is checked by
//! the compiler against the struct's own field (the `fields!` macro), and
//! [`catalog`] checks (tested) that the listed fields tile each struct with no
//! hole and nothing missing, so a field added to a message but not here fails
//! the tests.

use core::mem::{align_of, offset_of, size_of};

use iceoryx2::prelude::ZeroCopySend;

use crate::service_status::{SeriesStatus, StatusCounters, StatusPercentiles};
use crate::{
    Goal, GoalStatus, Header, Horizon, JointState, Message, ObstacleSet, ObstacleState, Qos, ServiceStatus,
    TorqueCommand,
};

/// The iceoryx2 version of the Rust side: other languages' bindings must use
/// exactly this one (iceoryx2 refuses to open services across versions).
/// Checked against `Cargo.lock` by the tests.
pub const ICEORYX2_VERSION: &str = "0.10.0";

/// One field of a message type.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FieldLayout {
    /// The field's name in the Rust struct.
    pub name: &'static str,
    /// Byte offset from the start of the struct.
    pub offset: usize,
    /// Size in bytes of the whole field (all its array elements).
    pub size: usize,
    /// The element type: `u8`, `u32`, `i32`, `u64`, `f64` or another
    /// message type's iceoryx2 type name (`horizon::Header`, …).
    pub element: String,
    /// The array lengths, outermost first (`[]` for a scalar or struct,
    /// `[128, 8]` for `[[f64; 8]; 128]`).
    pub shape: Vec<usize>,
}

/// One message type.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TypeLayout {
    /// The Rust type's name (`JointState`).
    pub name: &'static str,
    /// The iceoryx2 type name, from the type's `ZeroCopySend` `#[type_name]`
    /// (`horizon::JointState`): a binding must give exactly this name.
    pub type_name: String,
    /// `size_of` in bytes.
    pub size: usize,
    /// `align_of` in bytes.
    pub align: usize,
    /// The relative service name it travels on (`arm/state`; `status/<service>`
    /// for [`ServiceStatus`]), `None` for a type only nested in others.
    pub service: Option<&'static str>,
    /// The deepest subscriber queue its service admits
    /// ([`Message::OBSERVER_BUFFER`]), `None` for a nested type.
    pub observer_buffer: Option<usize>,
    /// The settings its service is opened with (its `max_buffer` is the
    /// service's `subscriber_max_buffer_size`), `None` for a nested type.
    pub qos: Option<Qos>,
    /// Every field, in declaration (= offset) order.
    pub fields: Vec<FieldLayout>,
}

/// How a field's declared type is described: element type and shape.
trait FieldType {
    fn element() -> String;
    fn shape() -> Vec<usize>;
}

macro_rules! primitive {
    ($($t:ty => $name:literal),*) => {$(
        impl FieldType for $t {
            fn element() -> String {
                $name.into()
            }
            fn shape() -> Vec<usize> {
                Vec::new()
            }
        }
    )*};
}
primitive!(u8 => "u8", u32 => "u32", i32 => "i32", u64 => "u64", f64 => "f64");

macro_rules! nested {
    ($($t:ty),*) => {$(
        impl FieldType for $t {
            fn element() -> String {
                type_name::<$t>()
            }
            fn shape() -> Vec<usize> {
                Vec::new()
            }
        }
    )*};
}
nested!(Header, ObstacleState, StatusPercentiles, SeriesStatus, StatusCounters);

impl<T: FieldType, const N: usize> FieldType for [T; N] {
    fn element() -> String {
        T::element()
    }
    fn shape() -> Vec<usize> {
        let mut s = vec![N];
        s.extend(T::shape());
        s
    }
}

fn type_name<T: ZeroCopySend>() -> String {
    // SAFETY: `type_name` only reads the derive's constant string.
    unsafe { <T as ZeroCopySend>::type_name() }.to_string()
}

/// The fields of `$ty`, each with its declared type; the closure makes the
/// compiler check that `$ty::$field` has exactly type `$fty`.
macro_rules! fields {
    ($ty:ty { $($field:ident : $fty:ty),* $(,)? }) => {
        vec![$({
            let _check: fn(&$ty) -> &$fty = |m| &m.$field;
            FieldLayout {
                name: stringify!($field),
                offset: offset_of!($ty, $field),
                size: size_of::<$fty>(),
                element: <$fty as FieldType>::element(),
                shape: <$fty as FieldType>::shape(),
            }
        }),*]
    };
}

fn layout<T: ZeroCopySend>(
    name: &'static str,
    service: Option<(&'static str, Qos)>,
    fields: Vec<FieldLayout>,
) -> TypeLayout {
    TypeLayout {
        name,
        type_name: type_name::<T>(),
        size: size_of::<T>(),
        align: align_of::<T>(),
        service: service.map(|s| s.0),
        observer_buffer: service.map(|s| s.1.max_buffer.max(s.1.buffer)),
        qos: service.map(|s| s.1),
        fields,
    }
}

/// A message type opened with `qos` as [`open_service`](crate::open_service) opens it.
fn message<M: Message>(name: &'static str, qos: Qos, fields: Vec<FieldLayout>) -> TypeLayout {
    layout::<M>(name, Some((M::SERVICE, qos.observed(M::OBSERVER_BUFFER))), fields)
}

/// Every message type, nested types first (the order a binding declares them in).
pub fn catalog() -> Vec<TypeLayout> {
    use crate::capacity::{MAX_GAINS, MAX_JOINTS, MAX_NODES, MAX_OBSTACLES};
    use crate::service_status::{MAX_SERIES, NAME_BYTES};
    const J: usize = MAX_JOINTS;
    vec![
        layout::<Header>("Header", None, fields!(Header { seq: u64, publish_ns: u64, origin_ns: u64 })),
        message::<JointState>(
            "JointState",
            Qos::CONTROL_PATH,
            fields!(JointState {
                header: Header,
                n: u32,
                _pad: u32,
                t: f64,
                applied_torque_seq: u64,
                q: [f64; J],
                qd: [f64; J],
                tau: [f64; J],
            }),
        ),
        message::<TorqueCommand>(
            "TorqueCommand",
            Qos::CONTROL_PATH,
            fields!(TorqueCommand {
                header: Header,
                n: u32,
                mode: u32,
                state_seq: u64,
                horizon_seq: u64,
                seen_horizon_seq: u64,
                tau: [f64; J],
            }),
        ),
        layout::<ObstacleState>(
            "ObstacleState",
            None,
            fields!(ObstacleState { x: f64, y: f64, vx: f64, vy: f64, radius: f64 }),
        ),
        message::<ObstacleSet>(
            "ObstacleSet",
            Qos::LATEST_VALUE,
            fields!(ObstacleSet {
                header: Header,
                count: u32,
                _pad: u32,
                t: f64,
                obstacles: [ObstacleState; MAX_OBSTACLES],
            }),
        ),
        message::<Horizon>(
            "Horizon",
            Qos::LATEST_VALUE,
            fields!(Horizon {
                header: Header,
                n: u32,
                nodes: u32,
                status: i32,
                flags: u32,
                state_seq: u64,
                obstacle_seq: u64,
                t0_ns: u64,
                valid_until_ns: u64,
                solve_ns: u64,
                iterations: u32,
                _pad: u32,
                q0: [f64; J],
                qd0: [f64; J],
                t: [f64; MAX_NODES],
                q: [[f64; J]; MAX_NODES],
                qd: [[f64; J]; MAX_NODES],
                tau: [[f64; J]; MAX_NODES],
                gains: [[f64; MAX_GAINS]; MAX_NODES],
            }),
        ),
        message::<Goal>(
            "Goal",
            Qos::GOAL,
            fields!(Goal {
                header: Header,
                goal_id: u64,
                n: u32,
                flags: u32,
                deadline_ns: u64,
                q: [f64; J],
                qd: [f64; J],
            }),
        ),
        message::<GoalStatus>(
            "GoalStatus",
            Qos::GOAL_STATUS,
            fields!(GoalStatus {
                header: Header,
                goal_id: u64,
                state: u32,
                _pad: u32,
                t: f64,
                elapsed_s: f64,
                distance: f64,
            }),
        ),
        layout::<StatusPercentiles>(
            "StatusPercentiles",
            None,
            fields!(StatusPercentiles { count: u64, p50_ns: u64, p99_ns: u64, p999_ns: u64, max_ns: u64 }),
        ),
        layout::<SeriesStatus>(
            "SeriesStatus",
            None,
            fields!(SeriesStatus { name: [u8; NAME_BYTES], window: StatusPercentiles, run: StatusPercentiles }),
        ),
        layout::<StatusCounters>(
            "StatusCounters",
            None,
            fields!(StatusCounters {
                ticks: u64,
                deadline_misses: u64,
                published: u64,
                received: u64,
                rejected: u64,
                lost: u64,
                collisions: u64,
            }),
        ),
        layout::<ServiceStatus>(
            "ServiceStatus",
            Some(("status/<service>", Qos::LATEST_VALUE)),
            fields!(ServiceStatus {
                header: Header,
                pid: u32,
                incarnation: u32,
                service: [u8; NAME_BYTES],
                start_ns: u64,
                epoch_ns: u64,
                window_start_ns: u64,
                window_end_ns: u64,
                counters: StatusCounters,
                n_series: u32,
                _pad: u32,
                series: [SeriesStatus; MAX_SERIES],
            }),
        ),
    ]
}

/// Where a catalog entry does not tile its struct: a hole before a field,
/// an overlap, or bytes after the last field (a field missing from the table).
pub fn gaps(t: &TypeLayout) -> Vec<String> {
    let mut errors = Vec::new();
    let mut end = 0;
    for f in &t.fields {
        if f.offset != end {
            errors.push(format!("{}.{}: at offset {}, expected {end}", t.name, f.name, f.offset));
        }
        end = f.offset + f.size;
    }
    if end != t.size {
        errors.push(format!("{}: fields end at {end}, the type has {} bytes", t.name, t.size));
    }
    errors
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_entry_tiles_its_struct() {
        for t in catalog() {
            assert_eq!(gaps(&t), Vec::<String>::new(), "{}", t.name);
        }
    }

    #[test]
    fn type_names_and_shapes() {
        let c = catalog();
        let js = c.iter().find(|t| t.name == "JointState").unwrap();
        assert_eq!(js.type_name, "horizon::JointState");
        assert_eq!(js.service, Some("arm/state"));
        assert_eq!(js.fields[0].element, "horizon::Header");
        let h = c.iter().find(|t| t.name == "Horizon").unwrap();
        let q = h.fields.iter().find(|f| f.name == "q").unwrap();
        assert_eq!((q.element.as_str(), q.shape.clone()), ("f64", vec![128, 8]));
    }

    #[test]
    fn the_pinned_iceoryx2_version_is_the_one_built() {
        let lock = include_str!("../../../Cargo.lock");
        let at = lock.find("name = \"iceoryx2\"\n").expect("iceoryx2 in Cargo.lock");
        let version = lock[at..].lines().nth(1).unwrap();
        assert_eq!(version, format!("version = \"{ICEORYX2_VERSION}\""));
    }
}
