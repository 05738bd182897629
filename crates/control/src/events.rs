//! [`EventTimes`]: the run times of rare events in the loop (motion resumed,
//! a new planner's first horizon executed), kept in a fixed array so that
//! recording one in a tick allocates nothing; past its capacity events are
//! counted, not kept.

/// At most [`EventTimes::CAPACITY`] run times (s), then a count of the rest.
#[derive(Clone, Copy, Debug)]
pub struct EventTimes {
    times: [f64; EventTimes::CAPACITY],
    len: usize,
    /// Events past the capacity, not kept.
    pub dropped: u64,
}

impl Default for EventTimes {
    fn default() -> Self {
        EventTimes { times: [0.0; EventTimes::CAPACITY], len: 0, dropped: 0 }
    }
}

impl EventTimes {
    /// How many run times are kept.
    pub const CAPACITY: usize = 64;

    /// Records an event at run time `t_s`.
    #[inline]
    pub fn push(&mut self, t_s: f64) {
        if self.len < Self::CAPACITY {
            self.times[self.len] = t_s;
            self.len += 1;
        } else {
            self.dropped += 1;
        }
    }

    /// The run times kept, in order.
    pub fn as_slice(&self) -> &[f64] {
        &self.times[..self.len]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_the_first_events_and_counts_the_rest() {
        let mut e = EventTimes::default();
        for k in 0..70 {
            e.push(k as f64);
        }
        assert_eq!(e.as_slice().len(), EventTimes::CAPACITY);
        assert_eq!(e.as_slice()[63], 63.0);
        assert_eq!(e.dropped, 6);
    }
}
