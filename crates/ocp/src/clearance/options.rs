//! Clearance settings: where clearance is imposed and how the check points
//! are placed and refined.

/// Where clearance is imposed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ClearanceMode {
    /// At the nodes only (the thesis).
    NodesOnly,
    /// At the nodes and this many evenly spaced points per interval.
    Fixed(usize),
    /// At the nodes and a sweep-adaptive number of points per interval, with refinement.
    Adaptive,
}

/// Clearance settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClearanceOptions {
    /// Nodes only, a fixed count, or adaptive with refinement.
    pub mode: ClearanceMode,
    /// κ: the largest sweep between two checks, as a fraction of the semi-minor axis.
    pub sweep_fraction: f64,
    /// Fewest extra points per interval in adaptive mode.
    pub min_points: usize,
    /// Most extra points per interval (adaptive counts and refinement).
    pub max_points: usize,
    /// Refinement rounds after the first solve (0: none). Also used by `Fixed`.
    pub refine_rounds: usize,
    /// Samples per interval of the dense check (report and refinement).
    pub dense_samples: usize,
    /// Dense-check clearance below −`tolerance` triggers a refinement point.
    pub tolerance: f64,
    /// Adaptive mode: solve the nodes-only problem first and place the check
    /// points from its solution (a homotopy: the first solve is not pushed to
    /// one side of an obstacle by check points of the straight-line guess).
    pub nodes_first: bool,
    /// Adaptive mode: the rows at check points between nodes require
    /// h ≥ `check_margin` instead of h ≥ 0 (the node rows keep 0). Between
    /// two touching checks the interpolant dips by ~h''·g²/8; a margin a
    /// little above `tolerance` absorbs the last few-µ dips that would
    /// otherwise cost one more refinement round (a new transcription,
    /// symbolic analysis and warm solve) — see [`crate::solve`]. The
    /// objective moves by about Σλ·margin (S1–S6: below 1e-5).
    pub check_margin: f64,
    /// Adaptive mode with `nodes_first`: the nodes-only stage stops at its
    /// central point when the trajectory there already passes through an
    /// obstacle, and the first refinement round starts from that point
    /// (which is where it would start from anyway); see [`crate::solve`].
    pub homotopy_pause: bool,
}

impl Default for ClearanceOptions {
    fn default() -> Self {
        ClearanceOptions {
            mode: ClearanceMode::Adaptive,
            sweep_fraction: 0.25,
            min_points: 1,
            max_points: 24,
            refine_rounds: 4,
            dense_samples: 64,
            tolerance: 1e-6,
            nodes_first: true,
            check_margin: 1e-5,
            homotopy_pause: true,
        }
    }
}
