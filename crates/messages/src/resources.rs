//! What a run leaves behind in shared memory: the services and nodes of a
//! run that still exist (a clean run leaves none), and the removal of the
//! resources of dead nodes (processes killed with SIGKILL).

use iceoryx2::prelude::*;

use crate::{Ipc, ServiceNames};

/// Whether any service of run `names` still exists (resources left behind).
/// Returns the full names of those that do.
pub fn leftover_services(names: &ServiceNames) -> Vec<String> {
    let prefix = names.prefix();
    let mut found = Vec::new();
    let _ = <Ipc as iceoryx2::service::Service>::list(Config::global_config(), |details| {
        let name = details.static_details.name().as_str().to_owned();
        if name.starts_with(&prefix) {
            found.push(name);
        }
        CallbackProgression::Continue
    });
    found
}

/// The nodes of run `names` that still exist, alive or dead, as
/// `(name, alive)`. Empty after a clean run.
pub fn leftover_nodes(names: &ServiceNames) -> Vec<(String, bool)> {
    use iceoryx2::node::NodeView;
    let suffix = format!("@{}", names.run_id());
    let mut found = Vec::new();
    let _ = Node::<Ipc>::list(Config::global_config(), |state| {
        let (details, alive) = match &state {
            NodeState::Alive(v) => (v.details().clone(), true),
            NodeState::Dead(v) => (v.details().clone(), false),
            _ => (None, false),
        };
        if let Some(d) = details {
            let name = d.name().as_str().to_owned();
            if name.ends_with(&suffix) {
                found.push((name, alive));
            }
        }
        CallbackProgression::Continue
    });
    found
}

/// Nodes of processes that died without cleaning up (read only).
pub fn dead_nodes() -> usize {
    let mut dead = 0;
    let _ = Node::<Ipc>::list(Config::global_config(), |state| {
        if let NodeState::Dead(_) = state {
            dead += 1;
        }
        CallbackProgression::Continue
    });
    dead
}

/// Removes the resources of dead nodes (e.g. of a process killed with
/// SIGKILL), so that their services can be recreated. Returns how many.
pub fn cleanup_dead_nodes() -> usize {
    let mut dead = Vec::new();
    let _ = Node::<Ipc>::list(Config::global_config(), |state| {
        if let NodeState::Dead(view) = state {
            dead.push(view);
        }
        CallbackProgression::Continue
    });
    let count = dead.len();
    for view in dead {
        let _ = view.try_remove_stale_resources();
    }
    count
}
