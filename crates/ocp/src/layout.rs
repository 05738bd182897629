//! Variable indexing of a transcription.
//!
//! The decision vector is a sequence of *points* (collocation points, or the
//! configurations of DMOC). Each point owns contiguous blocks of `n` entries:
//!
//! | method           | point                          | blocks per point         |
//! |------------------|--------------------------------|--------------------------|
//! | trapezoidal, LGL | node k                         | q, q̇, q̈, τ  (4n)         |
//! | Hermite-Simpson  | node k, midpoint k+½ (interleaved: even = node) | q, q̇, q̈, τ (4n) |
//! | DMOC             | configuration k                | q, τ_{k+½} (2n; last: q) |
//!
//! so `x = [q₀ q̇₀ q̈₀ τ₀ | q₁ q̇₁ …]`: every constraint touches a few
//! neighbouring blocks, which keeps the KKT matrix banded (LGL's differentiation
//! rows are the exception: dense over the nodes).
//!
//! Start (and given goal) values are imposed as fixed variables
//! (x_lo = x_hi), which the solver removes from the step; DMOC's start and
//! goal *velocities* are rows (discrete Legendre transforms).

/// Offsets of the blocks of one point (each block has `n` entries).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointVars {
    /// Time of the point, relative to the start of the problem.
    pub t: f64,
    /// Offset of q.
    pub q: usize,
    /// Offset of q̇ (collocation methods).
    pub qd: Option<usize>,
    /// Offset of q̈ (collocation methods, implicit dynamics).
    pub a: Option<usize>,
    /// Offset of τ (DMOC: the torque τ_{k+½} of the interval after the point).
    pub tau: Option<usize>,
}

/// The variable layout: points, which of them are nodes, and the size.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    /// Number of links.
    pub n: usize,
    /// Total number of variables.
    pub num_vars: usize,
    /// All points in time order.
    pub points: Vec<PointVars>,
    /// Indices into `points` of the nodes (the trajectory grid).
    pub nodes: Vec<usize>,
}

impl Layout {
    /// Layout with `count` points of four blocks (q, q̇, q̈, τ) at `times`;
    /// `nodes` lists which points are nodes.
    pub fn collocation(n: usize, times: &[f64], nodes: Vec<usize>) -> Layout {
        let points = times
            .iter()
            .enumerate()
            .map(|(k, &t)| {
                let o = 4 * n * k;
                PointVars { t, q: o, qd: Some(o + n), a: Some(o + 2 * n), tau: Some(o + 3 * n) }
            })
            .collect();
        Layout { n, num_vars: 4 * n * times.len(), points, nodes }
    }

    /// DMOC layout: configurations at `times`, a torque block after each but the last.
    pub fn dmoc(n: usize, times: &[f64]) -> Layout {
        let count = times.len();
        let points = times
            .iter()
            .enumerate()
            .map(|(k, &t)| PointVars {
                t,
                q: 2 * n * k,
                qd: None,
                a: None,
                tau: if k + 1 < count { Some(2 * n * k + n) } else { None },
            })
            .collect();
        Layout { n, num_vars: 2 * n * (count - 1) + n, points, nodes: (0..count).collect() }
    }

    /// Number of nodes.
    pub fn num_nodes(&self) -> usize {
        self.nodes.len()
    }
    /// The `i`-th node.
    pub fn node(&self, i: usize) -> &PointVars {
        &self.points[self.nodes[i]]
    }
    /// Node times.
    pub fn node_times(&self) -> Vec<f64> {
        self.nodes.iter().map(|&p| self.points[p].t).collect()
    }
    /// The `n` entries of the block at `offset`.
    pub fn block<'a>(&self, x: &'a [f64], offset: usize) -> &'a [f64] {
        &x[offset..offset + self.n]
    }
}

/// An `n`-vector that is a fixed linear combination of blocks of x:
/// `Σ coef · x[offset .. offset + n]` (an interpolant evaluated at a fixed time).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Combo {
    /// (block offset, coefficient) pairs ([`Combo::new`] drops zero
    /// coefficients and merges repeated offsets).
    pub terms: Vec<(usize, f64)>,
}

impl Combo {
    /// A single block.
    pub fn block(offset: usize) -> Combo {
        Combo { terms: vec![(offset, 1.0)] }
    }
    /// From terms, dropping zero coefficients and merging repeated offsets.
    pub fn new(terms: impl IntoIterator<Item = (usize, f64)>) -> Combo {
        let mut out: Vec<(usize, f64)> = Vec::new();
        for (o, c) in terms {
            if c == 0.0 {
                continue;
            }
            match out.iter_mut().find(|(oo, _)| *oo == o) {
                Some(t) => t.1 += c,
                None => out.push((o, c)),
            }
        }
        Combo { terms: out }
    }
    /// Evaluates the combination into `out[..n]`.
    #[inline]
    pub fn eval(&self, x: &[f64], n: usize, out: &mut [f64]) {
        out[..n].iter_mut().for_each(|v| *v = 0.0);
        for &(o, c) in &self.terms {
            for i in 0..n {
                out[i] += c * x[o + i];
            }
        }
    }
}
