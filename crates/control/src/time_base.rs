//! Which clock a horizon's times are read in.
//!
//! A horizon's `t0_ns` and `valid_until_ns` are CLOCK_MONOTONIC times of
//! the planner's host. On one host that is the controller's clock too
//! ([`TimeBase::PlannerClock`], the default). When the planner runs on
//! another machine its clock is not the controller's: the offset between
//! two hosts' CLOCK_MONOTONIC is arbitrary (boot times differ), so a time
//! from there says nothing here. What does carry over is *which state* the
//! plan starts from (`state_seq`), and the planner starts every plan at
//! the run time of that state (`t0 = epoch + state.t`). With
//! [`TimeBase::PlannedState`] the controller keeps the run times of the
//! states it received itself ([`StateTimes`], the newest
//! [`STATE_TIMES`]), and reads a horizon in its own clock:
//!
//! t0_here = epoch_here + t(state_seq),
//! valid_until_here = t0_here + (valid_until_ns − t0_ns),
//!
//! and its publish stamp as its receive time here. Nothing about the
//! offset between the clocks is assumed; the age of a horizon is the age,
//! on this host's clock, of the state it was planned from. A horizon from a
//! state older than the window kept is stale; one from a state this
//! controller has not received yet is a plan for the future (refused).

/// How many recent states' run times are kept (≈ 1 s at 1 kHz: a horizon
/// from an older state is past any validity).
pub const STATE_TIMES: usize = 1024;

/// The clock a horizon's times are read in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TimeBase {
    /// The planner's clock is this host's (one machine).
    #[default]
    PlannerClock,
    /// The planner's clock is unknown: read the horizon from the state it
    /// was planned from (the planner on another host).
    PlannedState,
}

impl TimeBase {
    /// The command-line name (`clock`, `state`).
    pub fn name(&self) -> &'static str {
        match self {
            TimeBase::PlannerClock => "clock",
            TimeBase::PlannedState => "state",
        }
    }
}

/// Where a state seq is in the window of recent states.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Lookup {
    /// Its run time on this host's clock (ns since CLOCK_MONOTONIC 0).
    At(u64),
    /// Older than the window (or never received).
    TooOld,
    /// Newer than any state received.
    NotYet,
}

/// The run times of the newest [`STATE_TIMES`] states received, by seq.
/// Fixed size; recording and looking up never allocate.
pub struct StateTimes {
    seqs: Box<[u64; STATE_TIMES]>,
    times: Box<[u64; STATE_TIMES]>,
    newest: u64,
}

impl Default for StateTimes {
    fn default() -> Self {
        StateTimes { seqs: Box::new([0; STATE_TIMES]), times: Box::new([0; STATE_TIMES]), newest: 0 }
    }
}

impl StateTimes {
    /// Records that state `seq` was measured at `at_ns` (this host's clock).
    #[inline]
    pub fn record(&mut self, seq: u64, at_ns: u64) {
        if seq == 0 {
            return;
        }
        let i = (seq % STATE_TIMES as u64) as usize;
        self.seqs[i] = seq;
        self.times[i] = at_ns;
        self.newest = self.newest.max(seq);
    }
    /// The measured time of state `seq`.
    #[inline]
    pub fn lookup(&self, seq: u64) -> Lookup {
        if seq > self.newest {
            return Lookup::NotYet;
        }
        let i = (seq % STATE_TIMES as u64) as usize;
        if seq != 0 && self.seqs[i] == seq {
            Lookup::At(self.times[i])
        } else {
            Lookup::TooOld
        }
    }
}
