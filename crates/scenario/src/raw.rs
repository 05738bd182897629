//! The files as written: serde structs that mirror the TOML contract of
//! DESIGN.md §5 one to one. Unknown keys are errors everywhere.
//! [`crate::load`] turns these into the validated types of [`crate::task`].

use serde::de::{self, MapAccess, Visitor};
use serde::{Deserialize, Deserializer};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawScenario {
    pub name: String,
    pub arm: RawArmRef,
    pub task: RawTask,
    #[serde(default)]
    pub obstacle: Vec<RawObstacle>,
    pub solver: Option<RawSolver>,
    pub rhc: Option<RawRhc>,
    pub run: Option<RawRun>,
    pub controller: Option<RawController>,
}

/// `arm = "path.toml"` or an inline `[arm]` table.
#[derive(Debug)]
pub(crate) enum RawArmRef {
    Path(String),
    Inline(Box<RawArm>),
}

impl<'de> Deserialize<'de> for RawArmRef {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RawArmRef;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a path to an arm file (a string) or an inline [arm] table")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<RawArmRef, E> {
                Ok(RawArmRef::Path(v.to_string()))
            }
            fn visit_string<E: de::Error>(self, v: String) -> Result<RawArmRef, E> {
                Ok(RawArmRef::Path(v))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<RawArmRef, A::Error> {
                RawArm::deserialize(de::value::MapAccessDeserializer::new(map)).map(|a| RawArmRef::Inline(Box::new(a)))
            }
        }
        d.deserialize_any(V)
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawTask {
    pub duration: f64,
    pub start: RawStart,
    #[serde(default)]
    pub goal: RawGoal,
    pub w_u: Option<f64>,
    pub w_e: Option<f64>,
    pub reference: Option<RawReference>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawStart {
    pub q: Vec<f64>,
    pub qd: Option<Vec<f64>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawGoal {
    pub q: Option<Vec<f64>>,
    pub qd: Option<Vec<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawReference {
    pub from: Vec<f64>,
    pub to: Vec<f64>,
    pub profile: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawObstacle {
    /// Required unless `csv` is given.
    pub at: Option<Vec<f64>>,
    pub radius: Option<f64>,
    #[serde(default)]
    pub path: Vec<Vec<f64>>,
    /// A CSV file (t, x, y[, radius]) replaying the obstacle's motion.
    pub csv: Option<String>,
    /// Uniform motion on a circle (instead of `at`/`path`).
    pub circle: Option<RawCircle>,
    /// A seeded random walk starting at `at` (instead of `path`).
    pub walk: Option<RawWalk>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawCircle {
    pub center: Vec<f64>,
    pub orbit: f64,
    pub period: f64,
    pub phase: Option<f64>,
    pub until: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawWalk {
    pub seed: u64,
    pub step: f64,
    pub every: Option<f64>,
    pub until: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSolver {
    pub method: Option<String>,
    pub nodes: Option<usize>,
    pub tolerance: Option<f64>,
    pub clearance_points: Option<usize>,
    pub nodes_only: Option<bool>,
    pub max_iterations: Option<usize>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawRhc {
    pub prediction: f64,
    pub control: f64,
    pub nodes: usize,
    pub objective: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawController {
    pub law: Option<String>,
    pub lqr_q: Option<f64>,
    pub lqr_qd: Option<f64>,
    pub lqr_r: Option<f64>,
    pub lqr_step: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawRun {
    pub duration: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawArm {
    pub name: Option<String>,
    pub gravity: Option<f64>,
    #[serde(default)]
    pub link: Vec<RawLink>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawLink {
    pub length: f64,
    pub mass: f64,
    pub inertia: f64,
    pub com: f64,
    pub ellipse: RawEllipse,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub tau: Vec<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawEllipse {
    pub center: f64,
    pub a: f64,
    pub b: f64,
}
