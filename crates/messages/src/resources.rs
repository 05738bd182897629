//! What a run leaves behind in shared memory: the services and nodes of a
//! run that still exist (a clean run leaves none), and the removal of the
//! resources of dead nodes (processes killed with SIGKILL). Each looks in
//! the process's own iceoryx2 domain ([`domain::config`](crate::domain::config));
//! the `*_in` forms in the domain of a given configuration (a test that
//! runs a set across two domains checks both).

use iceoryx2::prelude::*;

use crate::{Ipc, ServiceNames};

/// The process's domain, or iceoryx2's global configuration if
/// `HORIZON_IOX2_CONFIG` names a bad file (the node of the process has
/// already failed with that error; a check must not hide what is left).
fn own() -> &'static Config {
    crate::domain::config().unwrap_or_else(|_| Config::global_config())
}

/// Whether any service of run `names` still exists (resources left behind).
/// Returns the full names of those that do.
pub fn leftover_services(names: &ServiceNames) -> Vec<String> {
    leftover_services_in(own(), names)
}

/// [`leftover_services`] in the domain of `config`.
pub fn leftover_services_in(config: &Config, names: &ServiceNames) -> Vec<String> {
    let prefix = names.prefix();
    let mut found = Vec::new();
    let _ = <Ipc as iceoryx2::service::Service>::list(config, |details| {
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
    leftover_nodes_in(own(), names)
}

/// [`leftover_nodes`] in the domain of `config`.
pub fn leftover_nodes_in(config: &Config, names: &ServiceNames) -> Vec<(String, bool)> {
    use iceoryx2::node::NodeView;
    let suffix = format!("@{}", names.run_id());
    let mut found = Vec::new();
    let _ = Node::<Ipc>::list(config, |state| {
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
    dead_nodes_in(own())
}

/// [`dead_nodes`] in the domain of `config`.
pub fn dead_nodes_in(config: &Config) -> usize {
    let mut dead = 0;
    let _ = Node::<Ipc>::list(config, |state| {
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
    cleanup_dead_nodes_in(own())
}

/// [`cleanup_dead_nodes`] in the domain of `config`.
pub fn cleanup_dead_nodes_in(config: &Config) -> usize {
    let mut dead = Vec::new();
    let _ = Node::<Ipc>::list(config, |state| {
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
