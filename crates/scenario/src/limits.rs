//! Input limits: the bounds on every count, size, duration and rate a
//! scenario, experiment, arm or CSV file can set, checked at load time
//! (never in a tick or a solver iteration). A value outside its bound is a
//! [`crate::LoadError`] naming the file, the key and the bound.
//!
//! The bounds follow from what the program can do on the machine class it
//! targets (2 cores, 24 GiB; measured with the release build), not from the
//! shipped files, which all sit far inside them. The table with the reasons
//! is `docs/limits.md`; the constants here are the source of truth, and the
//! command line (`--nodes`, `--duration`, …) uses the same ones.
//!
//! | key | bound | why (in short) |
//! |---|---|---|
//! | file size (scenario, experiment, arm TOML) | ≤ [`MAX_TOML_BYTES`] (32 MiB) | a 600 000-waypoint path fits; the TOML parser's tree stays well under 1 GB |
//! | file size (CSV) | ≤ [`MAX_CSV_BYTES`] (64 MiB) | 600 000 rows of four full-precision numbers (~45 MB) fit |
//! | file type | regular files only | a FIFO blocks, a device (`/dev/zero`) never ends |
//! | `solver.nodes` | 2 ..= [`MAX_SOLVER_NODES`] (5000); `lgl`: ..= [`MAX_LGL_NODES`] (200) | sparse methods: linear memory (six links, 2000 nodes: 0.3 GB, 0.1–2.5 min); LGL is dense over the nodes (2 links, 200 nodes: 15 s; 400: > 2 min) |
//! | `solver.clearance_points` | ..= [`MAX_CLEARANCE_POINTS`] (32) per interval, ..= [`MAX_CHECK_POINTS`] (100 000) in all | the adaptive mode itself uses at most 24; each point is a row per link and obstacle |
//! | `solver.max_iterations` | 1 ..= [`MAX_ITERATIONS`] (10 000) | 20× the default; an interior-point method that has not converged in 10 000 iterations will not |
//! | `solver.tolerance` | [`MIN_TOLERANCE`] (1e-12) ..= [`MAX_TOLERANCE`] (0.1) | below 1e-12 the KKT residual of O(1)–O(100) quantities is at rounding level (1e-16 × the condition); 0.1 accepts nonsense |
//! | `rhc.nodes` | 2 ..= [`MAX_RHC_NODES`] (128) | a `Horizon` message holds at most `horizon_messages::MAX_NODES` = 128 nodes |
//! | `rhc.prediction`, `rhc.control` | (0, [`MAX_HORIZON_S`]] (10 s) | a window of 128 nodes over 10 s is already 80 ms per interval; the obstacle prediction is constant-velocity |
//! | `task.duration` | (0, [`MAX_TASK_S`]] (600 s) | the one-shot's intervals (≤ 5000 nodes: ≥ 0.12 s each) and the report's replay (60 000 RK4 steps of 10 ms) stay bounded; CSV tracks hold 10 min at 1 kHz |
//! | `run.duration` | (0, [`MAX_RUN_S`]] (86 400 s = 24 h) | memory does not grow with the run (fixed histograms, the plant keeps at most 2 000 000 rows ≈ 0.4 GB); 24 h allows a soak run, 1e9 s is a typo |
//! | `[[obstacle]]` count | ..= [`MAX_OBSTACLES`] (16) | an `ObstacleSet` message holds at most `horizon_messages::MAX_OBSTACLES` = 16 |
//! | `obstacle[i].path` waypoints, CSV rows | ..= [`MAX_WAYPOINTS`] (600 000) | 10 min at 1 kHz; loading and pre-checking one is O(N log N), ~0.1 s |
//! | circle segments, walk knots | ..= [`MAX_MOTION_SEGMENTS`] (100 000) | 64 segments per turn: `until / period × 64`; a 1e-9 s period would be 10 TB |
//! | all obstacles' track points | ..= [`MAX_TRACK_POINTS`] (2 000 000) | 48 MB per process that holds the scenario (CLI, planner, plant, obstacles) |
//! | times: `until`, path and CSV `t` | ≤ [`MAX_TIME_S`] (100 000 s) | beyond the longest run (24 h) |
//! | positions: `at`, `path` x y, `circle.center`, `reference`, CSV x y | \|x\|, \|y\| ≤ [`MAX_POSITION_M`] (1000 m) | the longest arm reaches 80 m (8 × 10 m) |
//! | `radius`, `circle.orbit`, `walk.step` | ≤ [`MAX_POSITION_M`] / 10 (100 m) | same scale as the workspace |
//! | `link[i].length`, `ellipse.a`, `ellipse.b`, \|`ellipse.center`\| | (0, [`MAX_LENGTH_M`]] (10 m) | a planar arm link; squares and products of 1e300 overflow to inf in the dynamics |
//! | `link[i].com` | 0 ..= `length` | the centre of mass lies on the link |
//! | `link[i].mass` | (0, [`MAX_MASS_KG`]] (1000 kg) | an industrial arm's heaviest link is a few hundred kg |
//! | `link[i].inertia` | (0, [`MAX_INERTIA`]] (10 000 kg m²) | a 1000 kg, 10 m rod has m L²/12 ≈ 8333 kg m² |
//! | `link[i].qd` | finite, lo ≤ hi, \|·\| ≤ [`MAX_JOINT_SPEED`] (1000 rad/s) | 1 rad per 1 ms tick: beyond it the 1 kHz loop cannot follow |
//! | `link[i].tau` | finite, lo ≤ 0 ≤ hi, \|·\| ≤ [`MAX_TORQUE`] (1e5 N m) | the torque scale of the mass and length bounds (1000 kg × 100 m/s² × 10 m = 1e6 would be absurd already) |
//! | `link[i].q` | lo ≤ hi, ±inf allowed | a continuous joint has no limits |
//! | `gravity` | \|g\| ≤ [`MAX_GRAVITY`] (100 m/s²) | 10 g; Jupiter has 25 |
//! | `controller.lqr_step` | (0, 0.1] s | (unchanged) |

/// Largest scenario, experiment or arm file (bytes).
pub const MAX_TOML_BYTES: u64 = 32 << 20;
/// Largest CSV obstacle track (bytes).
pub const MAX_CSV_BYTES: u64 = 64 << 20;

/// Most nodes of a one-shot solve with a sparse method (trapezoidal,
/// Hermite-Simpson, DMOC).
pub const MAX_SOLVER_NODES: usize = 5000;
/// Most nodes with LGL (one global polynomial: dense rows over the nodes).
pub const MAX_LGL_NODES: usize = 200;
/// Fewest nodes of any transcription.
pub const MIN_NODES: usize = 2;
/// Most fixed clearance check points per interval (`solver.clearance_points`).
pub const MAX_CLEARANCE_POINTS: usize = 32;
/// Most fixed clearance check points in all: (nodes − 1) × clearance_points.
pub const MAX_CHECK_POINTS: usize = 100_000;
/// Most solver iterations (`solver.max_iterations`).
pub const MAX_ITERATIONS: usize = 10_000;
/// Smallest solver tolerance.
pub const MIN_TOLERANCE: f64 = 1e-12;
/// Largest solver tolerance.
pub const MAX_TOLERANCE: f64 = 0.1;

/// Most nodes of a receding-horizon window (= `horizon_messages::MAX_NODES`,
/// the capacity of a `Horizon` message; this crate does not depend on the
/// messages crate, so the value is repeated here).
pub const MAX_RHC_NODES: usize = 128;
/// Longest prediction or control horizon (s).
pub const MAX_HORIZON_S: f64 = 10.0;
/// Longest task (s).
pub const MAX_TASK_S: f64 = 600.0;
/// Longest run (s).
pub const MAX_RUN_S: f64 = 86_400.0;

/// Most obstacles (= `horizon_messages::MAX_OBSTACLES`, the capacity of an
/// `ObstacleSet` message).
pub const MAX_OBSTACLES: usize = 16;
/// Most waypoints of one obstacle's `path`, and most rows of one CSV track.
pub const MAX_WAYPOINTS: usize = 600_000;
/// Most segments of a circle (64 per turn) or knots of a random walk.
pub const MAX_MOTION_SEGMENTS: usize = 100_000;
/// Most track points over all obstacles.
pub const MAX_TRACK_POINTS: usize = 2_000_000;
/// Latest time in a track (`until`, path and CSV times), s.
pub const MAX_TIME_S: f64 = 100_000.0;
/// Largest |x| or |y| of a position (m).
pub const MAX_POSITION_M: f64 = 1000.0;
/// Largest obstacle radius, circle orbit or walk step (m).
pub const MAX_OBSTACLE_SIZE_M: f64 = 100.0;

/// Longest link, ellipse semi-axis or |ellipse centre| (m).
pub const MAX_LENGTH_M: f64 = 10.0;
/// Heaviest link (kg).
pub const MAX_MASS_KG: f64 = 1000.0;
/// Largest link inertia about its centre of mass (kg m²).
pub const MAX_INERTIA: f64 = 10_000.0;
/// Largest |velocity limit| (rad/s).
pub const MAX_JOINT_SPEED: f64 = 1000.0;
/// Largest |torque limit| (N m).
pub const MAX_TORQUE: f64 = 1e5;
/// Largest |gravity| (m/s²).
pub const MAX_GRAVITY: f64 = 100.0;

/// Most nodes a method can take (`lgl` is dense over the nodes).
pub fn max_nodes(method: crate::Method) -> usize {
    match method {
        crate::Method::Lgl => MAX_LGL_NODES,
        _ => MAX_SOLVER_NODES,
    }
}

/// The rule for a key, as said after "expected " in a message (used for type
/// errors too, so that `nodes = -3` is told the real rule, not "a whole
/// number >= 0"). `key` may carry array indices and an `arm.` prefix
/// (`arm.link[1].mass`); they are ignored.
pub fn rule(key: &str) -> Option<String> {
    let mut k = String::with_capacity(key.len());
    let mut depth = 0;
    for ch in key.chars() {
        match ch {
            '[' => depth += 1,
            ']' => depth -= 1,
            _ if depth == 0 => k.push(ch),
            _ => {}
        }
    }
    let k = k.strip_prefix("arm.").unwrap_or(&k);
    let k = if k.starts_with("obstacle.") { k.replacen("obstacle.", "", 1) } else { k.to_string() };
    let r = match k.as_str() {
        "solver.nodes" => {
            format!("a whole number >= {MIN_NODES} and <= {MAX_SOLVER_NODES} (<= {MAX_LGL_NODES} with method \"lgl\")")
        }
        "solver.clearance_points" => format!("a whole number >= 0 and <= {MAX_CLEARANCE_POINTS}"),
        "solver.max_iterations" => format!("a whole number >= 1 and <= {MAX_ITERATIONS}"),
        "solver.tolerance" => format!("a number >= {} and <= {MAX_TOLERANCE}", num(MIN_TOLERANCE)),
        "rhc.nodes" => format!("a whole number >= {MIN_NODES} and <= {MAX_RHC_NODES}"),
        "rhc.prediction" | "rhc.control" => format!("a number > 0 and <= {MAX_HORIZON_S} s"),
        "task.duration" => format!("a number > 0 and <= {MAX_TASK_S} s"),
        "run.duration" => format!("a number > 0 and <= {MAX_RUN_S} s (24 h)"),
        "circle.period" => "a number > 0 (s)".into(),
        "circle.until" | "walk.until" => format!("a number > 0 and <= {MAX_TIME_S} s"),
        "walk.every" => "a number > 0 (s)".into(),
        "walk.seed" => "a whole number >= 0".into(),
        "radius" | "circle.orbit" | "walk.step" => format!("a number >= 0 and <= {MAX_OBSTACLE_SIZE_M} m"),
        "link.length" | "link.ellipse.a" | "link.ellipse.b" => format!("a number > 0 and <= {MAX_LENGTH_M} m"),
        "link.ellipse.center" => format!("a number >= -{MAX_LENGTH_M} and <= {MAX_LENGTH_M} m"),
        "link.com" => "a number >= 0 and <= the link's length (m)".into(),
        "link.mass" => format!("a number > 0 and <= {MAX_MASS_KG} kg"),
        "link.inertia" => format!("a number > 0 and <= {MAX_INERTIA} kg m^2"),
        "gravity" => format!("a number >= -{MAX_GRAVITY} and <= {MAX_GRAVITY} m/s^2"),
        _ => return None,
    };
    Some(r)
}

/// A number in a short form: as written up to 1e6 in magnitude (and down to
/// 1e-4), in exponent form beyond (`1e300`, not 301 digits).
pub fn num(x: f64) -> String {
    let a = x.abs();
    if x.is_finite() && a != 0.0 && !(1e-4..1e6).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}
