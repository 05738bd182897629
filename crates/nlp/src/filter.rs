//! The filter of the line search (Wächter & Biegler 2006, §2.3), with
//! preallocated storage.

/// A set of (θ, φ) pairs (constraint violation, barrier objective); a trial
/// point is acceptable if it is not dominated by any entry.
pub(crate) struct Filter {
    entries: Vec<(f64, f64)>,
    capacity: usize,
}

impl Filter {
    pub fn with_capacity(capacity: usize) -> Self {
        let capacity = capacity.max(1);
        Self { entries: Vec::with_capacity(capacity), capacity }
    }

    pub fn clear(&mut self) {
        self.entries.clear();
    }

    /// True if (θ, φ) is not in the forbidden region of any entry.
    pub fn acceptable(&self, theta: f64, phi: f64) -> bool {
        self.entries.iter().all(|&(t, p)| theta < t || phi < p)
    }

    /// Adds an entry (the margins are applied by the caller) and removes the
    /// entries it dominates. When full, the oldest entry is dropped; this
    /// never allocates.
    pub fn add(&mut self, theta: f64, phi: f64) {
        self.entries.retain(|&(t, p)| !(t >= theta && p >= phi));
        if self.entries.len() == self.capacity {
            self.entries.remove(0);
        }
        self.entries.push((theta, phi));
    }

    #[allow(dead_code)]
    pub fn len(&self) -> usize {
        self.entries.len()
    }
}
