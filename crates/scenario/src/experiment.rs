//! The experiment of a run: what every service of a run is given with
//! `--experiment`, either a TOML file (through [`crate::load()`]) or a built-in
//! one by name (`builtin:safe`, for tests and smoke runs).

use crate::Scenario;

/// A small, safe experiment for tests: the thesis's 2-link arm (Table
/// 4.1), gravity off, from (0, π/3) to (π/4, π/4), one obstacle far from
/// the arm's reach moving slowly, and one static round obstacle.
pub const BUILTIN_SAFE: &str = r#"
name = "builtin:safe — thesis arm, obstacles out of reach"

[arm]
name = "two-link (thesis Table 4.1)"
gravity = 0.0

[[arm.link]]
length = 0.32
mass = 9.244
inertia = 0.2097
com = 0.16
ellipse = { center = 0.16, a = 0.256821, b = 0.094144 }
q = [-3.1416, 3.1416]
qd = [-10.0, 10.0]
tau = [-30.0, 30.0]

[[arm.link]]
length = 0.21
mass = 3.529
inertia = 0.0206
com = 0.046
ellipse = { center = 0.083545, a = 0.173652, b = 0.064171 }
q = [-3.1416, 3.1416]
qd = [-10.0, 10.0]
tau = [-6.0, 6.0]

[task]
duration = 2.0
start = { q = [0.0, 1.0471976], qd = [0.0, 0.0] }
goal = { q = [0.7853982, 0.7853982], qd = [0.0, 0.0] }
w_u = 1.0
w_e = 0.0

[[obstacle]]
at = [-0.9, -0.9]
radius = 0.0
path = [[1.0, -0.9, -0.8], [2.0, -0.8, -0.8]]

[[obstacle]]
at = [0.9, -0.9]
radius = 0.05

[rhc]
prediction = 0.6
control = 0.3
nodes = 16

[run]
duration = 3.0
"#;

/// The names of the built-in experiments.
pub const BUILTINS: [&str; 1] = ["builtin:safe"];

/// Loads `spec`: `builtin:NAME`, or a TOML file through
/// `horizon_scenario::load` (errors name the file and the key).
pub fn load(spec: &str) -> Result<Scenario, String> {
    match spec {
        "builtin:safe" => crate::load_str(BUILTIN_SAFE, "builtin-safe.toml").map_err(|e| e.to_string()),
        s if s.starts_with("builtin:") => Err(format!("unknown built-in experiment {s:?} (have {BUILTINS:?})")),
        path => crate::load(path).map_err(|e| e.to_string()),
    }
}
