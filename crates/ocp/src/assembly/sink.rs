//! Sinks: where the elements' Jacobian and Hessian entries go.
//!
//! Every element pushes its entries in a fixed order through a [`Sink`]. At
//! setup a [`StructureSink`] records the (row, col) pairs and [`merge`]
//! numbers the distinct ones (the slots); later value sinks ([`StoreSink`],
//! [`AddSink`]) put each pushed value into its slot. One code path produces
//! structure and values, so they cannot disagree, and evaluation allocates
//! nothing.

/// Receives Jacobian or Hessian entries.
pub(crate) trait Sink {
    fn push(&mut self, r: usize, c: usize, v: f64);
}

/// Records the structure.
pub(crate) struct StructureSink<'a> {
    /// The pushed (row, col) pairs, in push order.
    pub entries: &'a mut Vec<(usize, usize)>,
    /// Store (r, c) with r < c as (c, r): the Hessian's lower triangle.
    pub lower: bool,
}
impl Sink for StructureSink<'_> {
    #[inline]
    fn push(&mut self, r: usize, c: usize, _v: f64) {
        if self.lower && r < c {
            self.entries.push((c, r));
        } else {
            self.entries.push((r, c));
        }
    }
}

/// Adds values into their merged slots (`map[k]` is slot << 1 | first, the
/// flag unused here): the value array must be zeroed first.
pub(crate) struct AddSink<'a> {
    /// Slot << 1 | first-flag of every pushed entry ([`merge`]).
    pub map: &'a [usize],
    /// The values, one per slot.
    pub vals: &'a mut [f64],
    /// Entries pushed so far.
    pub k: usize,
}
impl Sink for AddSink<'_> {
    #[inline]
    fn push(&mut self, _r: usize, _c: usize, v: f64) {
        self.vals[self.map[self.k] >> 1] += v;
        self.k += 1;
    }
}

/// Writes values into their merged slots without a zero-fill: `map[k]` is
/// slot << 1 | first, and the first entry of every slot (in push order)
/// stores `0.0 + v` (bitwise what adding it to a zeroed slot gives, −0
/// included) instead of adding. Every slot has a first entry: the pushes are
/// the structure's (same sequence at every x). Used for the Jacobian, where
/// most slots get a single entry (so the zero-fill would cost more than
/// the select); the Hessian, with many repeated slots, is cheaper
/// with zero-fill and a plain add ([`AddSink`]).
pub(crate) struct StoreSink<'a> {
    /// Slot << 1 | first-flag of every pushed entry ([`merge`]).
    pub map: &'a [usize],
    /// The values, one per slot.
    pub vals: &'a mut [f64],
    /// Entries pushed so far.
    pub k: usize,
}
impl Sink for StoreSink<'_> {
    #[inline]
    fn push(&mut self, _r: usize, _c: usize, v: f64) {
        let e = self.map[self.k];
        let slot = &mut self.vals[e >> 1];
        // A select, not a branch.
        let base = if e & 1 != 0 { 0.0 } else { *slot };
        *slot = base + v;
        self.k += 1;
    }
}

/// FxHash (rustc's multiply-rotate hash, the `rustc-hash` crate) for the
/// build-time maps keyed by small integers: std's SipHash made `merge` and
/// the check-point index a visible part of every refinement round's
/// transcription.
pub(crate) type FxMap<K, V> = rustc_hash::FxHashMap<K, V>;

/// Unique entries of `raw` (in first-seen order) and, per raw entry, its
/// slot << 1 | (whether it is that slot's first occurrence), see [`StoreSink`].
///
/// Entries are bucketed by row (a stable counting sort) and deduplicated per
/// row with a column marker, then numbered in first-seen order: the same
/// result as a hash map from entry to slot, but in two `u32` arrays of
/// `raw.len()` instead of a table of 24-byte buckets: a table that large
/// comes from a fresh `mmap` in every round's transcription, and its first
/// touch costs page faults a one-shot solve does not otherwise have.
pub(crate) fn merge(raw: &[(usize, usize)]) -> (Vec<(usize, usize)>, Vec<usize>) {
    let rows = raw.iter().map(|e| e.0 + 1).max().unwrap_or(0);
    let cols = raw.iter().map(|e| e.1 + 1).max().unwrap_or(0);
    assert!(raw.len() < u32::MAX as usize, "structure too large");
    // Raw indices bucketed by row, in raw order within a row.
    let mut start = vec![0u32; rows + 1];
    for e in raw {
        start[e.0 + 1] += 1;
    }
    for r in 0..rows {
        start[r + 1] += start[r];
    }
    let mut order = vec![0u32; raw.len()];
    {
        let mut next = start.clone();
        for (i, e) in raw.iter().enumerate() {
            order[next[e.0] as usize] = i as u32;
            next[e.0] += 1;
        }
    }
    // first[i]: raw index of the first occurrence of raw[i].
    let mut first = vec![0u32; raw.len()];
    let mut seen_in = vec![u32::MAX; cols];
    let mut seen_at = vec![0u32; cols];
    for r in 0..rows {
        for &i in &order[start[r] as usize..start[r + 1] as usize] {
            let c = raw[i as usize].1;
            if seen_in[c] != r as u32 {
                seen_in[c] = r as u32;
                seen_at[c] = i;
            }
            first[i as usize] = seen_at[c];
        }
    }
    // Slots in first-seen order; `first` of a first occurrence becomes its
    // slot (a later entry's first occurrence comes before it in raw order).
    let mut unique = Vec::new();
    let mut map = Vec::with_capacity(raw.len());
    for (i, &e) in raw.iter().enumerate() {
        let f = first[i] as usize;
        if f == i {
            first[i] = unique.len() as u32;
            map.push(unique.len() << 1 | 1);
            unique.push(e);
        } else {
            map.push((first[f] as usize) << 1);
        }
    }
    (unique, map)
}

#[cfg(test)]
mod tests {
    use super::merge;

    /// Slots are numbered in first-seen order, every raw entry points at its
    /// slot, and only an entry's first occurrence carries the flag.
    #[test]
    fn merge_numbers_unique_entries_in_first_seen_order() {
        let raw = [(3, 1), (0, 2), (3, 1), (0, 0), (0, 2), (5, 4), (3, 1), (0, 0)];
        let (unique, map) = merge(&raw);
        assert_eq!(unique, vec![(3, 1), (0, 2), (0, 0), (5, 4)]);
        // A map entry: slot << 1 | whether it is the slot's first occurrence.
        let e = |slot: usize, first: bool| slot << 1 | usize::from(first);
        assert_eq!(
            map,
            vec![e(0, true), e(1, true), e(0, false), e(2, true), e(1, false), e(3, true), e(0, false), e(2, false)]
        );
        for (e, &m) in raw.iter().zip(&map) {
            assert_eq!(unique[m >> 1], *e);
        }
        assert_eq!(merge(&[]), (vec![], vec![]));
    }
}
