//! The iterates of the solver: where it is, where it tries, where it goes.

use crate::iterate::Iterate;

/// The current and trial primal-dual iterates and the two search
/// directions (the Newton step and the second-order correction), all in
/// scaled units.
pub(crate) struct Variables {
    /// The current iterate.
    pub cur: Iterate,
    /// The trial point of the line search.
    pub trial: Iterate,
    /// The Newton direction.
    pub dir: Iterate,
    /// The second-order-correction direction.
    pub dir_soc: Iterate,
}

impl Variables {
    /// Zeroed iterates for `n` variables and `m` rows.
    pub fn new(n: usize, m: usize) -> Self {
        Self {
            cur: Iterate::new(n, m),
            trial: Iterate::new(n, m),
            dir: Iterate::new(n, m),
            dir_soc: Iterate::new(n, m),
        }
    }
}
