//! # horizon-scenario — arm, scenario and experiment files
//!
//! * [`load`](fn@load) / [`load_full`]: a scenario or experiment TOML file (DESIGN.md §5)
//!   → a validated [`Scenario`]; [`load_arm`]: an arm file → [`horizon_arm::Arm`].
//!   Unknown keys are errors; every [`LoadError`] names the file, the key
//!   path and what was expected. An obstacle's `csv = "FILE"` replays its
//!   motion from a CSV file ([`csv`]), read and checked at load time.
//! * [`limits`]: the bound on every count, size, duration and rate a file
//!   can set (table with reasons there and in `docs/limits.md`), checked at
//!   load; input files are regular files under a size cap, read through a
//!   bounded reader ([`input`]): a FIFO, a device or a directory is refused
//!   at once.
//! * [`experiment`]: the experiment of a run, a file or a built-in one by
//!   name (`builtin:safe`), as every service of a run loads it.
//! * [`precheck`](mod@precheck): impossible problems (start in collision, goal out of reach,
//!   boundary conditions outside the limits, …) as [`PrecheckError`]s, before
//!   any solve.
//! * [`reach`]: when a goal counts as reached and held (`horizon run`'s
//!   report and the planner's goal status share it).
//!
//! ```no_run
//! let s = horizon_scenario::load("data/scenarios/s1.toml")?;
//! if let Err(problems) = horizon_scenario::precheck(&s) {
//!     for p in problems { eprintln!("{}: {p}", s.source.display()); }
//! }
//! # Ok::<(), horizon_scenario::LoadError>(())
//! ```
#![warn(missing_docs)]

pub mod csv;
pub mod error;
pub mod experiment;
pub mod input;
pub mod limits;
pub mod load;
pub mod motion;
pub mod precheck;
mod raw;
pub mod reach;
pub mod task;

pub use error::LoadError;
pub use load::{load, load_arm, load_arm_named, load_full, load_str, sniff, FileKind, Loaded};
pub use precheck::{precheck, precheck_all, warnings, Boundary, PrecheckError, Quantity};
pub use task::*;
