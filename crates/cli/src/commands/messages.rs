//! `horizon messages`: every message type's iceoryx2 type name, size,
//! alignment and field layout, the topics they travel on and the services'
//! quality of service, from [`horizon_messages::catalog`] (which is built
//! from the types themselves), for bindings in other languages.

use horizon_messages::catalog::{self, TypeLayout, ICEORYX2_VERSION};
use horizon_messages::{services, Qos};
use serde_json::{json, Value};

/// `horizon messages`'s command line.
#[derive(clap::Args, Debug)]
#[command(
    about = "Print every message type's iceoryx2 type name, size, alignment and field offsets, and the topics",
    long_about = "Print what a binding in another language needs to talk to a running set: every \
message type's iceoryx2 type name (the `#[type_name]` the Rust side registers, e.g. \
`horizon::JointState`), its size and alignment, every field's offset, element type and array \
shape, the topic (service) each travels on, and the quality of service every topic is opened \
with (iceoryx2 refuses to open a service with other settings, another type name, size or \
alignment, or another iceoryx2 version).\n\n\
Full service names are `horizon/SET/TOPIC` (SET: the `--set` of `horizon up`/`horizon run`, \
or a run's own id); each service's live status is on `horizon/SET/status/SERVICE`.\n\n\
The table is built from the types (offset_of!, size_of, the compiler-checked field types), so \
it cannot drift from them; the Python package's tests (python/) compare its ctypes mirrors with \
`--json`.\n\n\
Examples:\n  \
horizon messages\n  \
horizon messages --json | python3 -m json.tool\n\n\
Exit status: 0; 2 a bad command line."
)]
pub struct Args {
    /// Print exactly one JSON object on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
}

fn qos_json(q: Qos) -> Value {
    json!({
        "history": q.history,
        "buffer": q.buffer,
        "max_buffer": q.max_buffer.max(q.buffer),
        "safe_overflow": q.safe_overflow,
        "max_publishers": q.max_publishers,
        "max_subscribers": q.max_subscribers,
        "max_nodes": q.max_nodes,
        "max_borrowed": q.max_borrowed,
    })
}

fn type_json(t: &TypeLayout) -> Value {
    json!({
        "name": t.name,
        "type_name": t.type_name,
        "size": t.size,
        "align": t.align,
        "service": t.service,
        "observer_buffer": t.observer_buffer,
        "qos": t.qos.map(qos_json),
        "fields": t.fields.iter().map(|f| json!({
            "name": f.name,
            "offset": f.offset,
            "size": f.size,
            "type": f.element,
            "shape": f.shape,
        })).collect::<Vec<_>>(),
    })
}

/// The whole catalog as one JSON object (what `--json` prints).
pub fn to_json() -> Value {
    let types = catalog::catalog();
    json!({
        "iceoryx2": ICEORYX2_VERSION,
        "root": services::ROOT,
        "service_name": "horizon/<set>/<topic>",
        "topics": types.iter().filter_map(|t| t.service.map(|s| json!({"topic": s, "type_name": t.type_name})))
            .collect::<Vec<_>>(),
        "qos": qos_json(Qos::LATEST_VALUE),
        "qos_note": "qos: the loop's preset; each type's own qos is what its service is opened with",
        "types": types.iter().map(type_json).collect::<Vec<_>>(),
    })
}

fn shape(s: &[usize]) -> String {
    s.iter().map(|n| format!("[{n}]")).collect()
}

/// Runs the command; returns the exit status.
pub fn run(args: &Args) -> u8 {
    if args.json {
        println!("{}", to_json());
        return 0;
    }
    println!("iceoryx2 {ICEORYX2_VERSION}; services horizon/<set>/<topic>");
    for t in catalog::catalog() {
        println!();
        let on = match (t.service, t.qos) {
            (Some(s), Some(q)) => format!(
                " on {s}\n  qos: history {}, buffer {} (observers up to {}), safe overflow {}, max publishers {}, \
max subscribers {}, max nodes {}, max borrowed samples {}",
                q.history,
                q.buffer,
                q.max_buffer.max(q.buffer),
                q.safe_overflow,
                q.max_publishers,
                q.max_subscribers,
                q.max_nodes,
                q.max_borrowed
            ),
            _ => String::new(),
        };
        println!("{} ({}): {} bytes, align {}{on}", t.type_name, t.name, t.size, t.align);
        for f in &t.fields {
            println!("  {:>7}  {:<20} {}{}", f.offset, f.name, f.element, shape(&f.shape));
        }
    }
    0
}
