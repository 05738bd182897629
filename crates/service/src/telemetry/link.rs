//! The loop thread's side of the telemetry: the series it registered, the
//! two wait-free queues to and from the telemetry thread, and the window
//! being recorded ([`Link`]); what a task sees of it ([`StatusWindow`]).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;

use horizon_messages::{StatusCounters, MAX_SERIES};
use horizon_rt::hdrhistogram::Histogram;
use horizon_rt::Latency;

use super::thread::{self, Identity};
use super::WINDOW_NS;

/// One full window, moved to the telemetry thread.
pub(crate) struct Window {
    pub(crate) start_ns: u64,
    pub(crate) end_ns: u64,
    pub(crate) counters: StatusCounters,
    pub(crate) hists: [Option<Histogram<u64>>; MAX_SERIES],
}

/// The telemetry of one service as its loop thread holds it.
pub struct Link {
    names: Vec<&'static str>,
    windows: Option<rtrb::Producer<Window>>,
    spares: Option<rtrb::Consumer<Histogram<u64>>>,
    start_ns: u64,
    next_ns: u64,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

/// What a task's [`Task::status`](crate::Task::status) is given: register
/// (at setup) or hand over (once a window) each latency series with
/// [`StatusWindow::series`], in the same order every time, and set the
/// task's [`counters`](StatusWindow::counters) (totals since the process
/// started; `ticks` and `deadline_misses` are filled by the runtime).
pub struct StatusWindow<'a> {
    link: &'a mut Link,
    registering: bool,
    index: usize,
    hists: [Option<Histogram<u64>>; MAX_SERIES],
    /// The task's counters, totals since the process started.
    pub counters: StatusCounters,
}

impl StatusWindow<'_> {
    /// One latency series: at setup, turns its window on (allocates) and
    /// registers its name; once a window, swaps its full window for an
    /// empty histogram (a move: no allocation). Series past
    /// [`MAX_SERIES`] are ignored.
    pub fn series(&mut self, latency: &mut Latency) {
        let i = self.index;
        if i >= MAX_SERIES {
            return;
        }
        self.index += 1;
        if self.registering {
            latency.enable_window();
            self.link.names.push(latency.name);
        } else if let Some(fresh) = self.link.spares.as_mut().and_then(|s| s.pop().ok()) {
            self.hists[i] = latency.swap_window(fresh);
        }
    }
}

impl StatusWindow<'_> {
    /// A latency series whose windows another thread cuts (e.g. the floor
    /// companion's, [`horizon_rt::FloorWindows`]): at setup registers
    /// `name`; once a window, `exchange` takes an empty histogram and gives
    /// back that thread's full window, if it has one. No allocation.
    pub fn series_exchanged(
        &mut self,
        name: &'static str,
        exchange: impl FnOnce(Histogram<u64>) -> Option<Histogram<u64>>,
    ) {
        let i = self.index;
        if i >= MAX_SERIES {
            return;
        }
        self.index += 1;
        if self.registering {
            self.link.names.push(name);
        } else if let Some(fresh) = self.link.spares.as_mut().and_then(|s| s.pop().ok()) {
            self.hists[i] = exchange(fresh);
        }
    }
}

impl Link {
    /// No telemetry (a runtime without, or before [`Link::register`]).
    pub fn off() -> Link {
        Link {
            names: Vec::new(),
            windows: None,
            spares: None,
            start_ns: 0,
            next_ns: u64::MAX,
            stop: Arc::new(AtomicBool::new(false)),
            thread: None,
        }
    }

    /// Setup: registers the series through `f` (the runtime's own first,
    /// then the task's) and starts the telemetry thread of `id`, the first
    /// window beginning at `now_ns`. Allocates every histogram the
    /// telemetry will ever use. On failure the service runs without.
    pub(crate) fn register(id: Identity, now_ns: u64, f: impl FnOnce(&mut StatusWindow<'_>)) -> Link {
        let mut link = Link::off();
        let mut w = StatusWindow {
            link: &mut link,
            registering: true,
            index: 0,
            hists: Default::default(),
            counters: StatusCounters::default(),
        };
        f(&mut w);
        let n = link.names.len();
        // Per series: one window in the loop, one on its way or being
        // merged, one spare ready for the next swap.
        let (windows_tx, windows_rx) = rtrb::RingBuffer::<Window>::new(4);
        let (mut spares_tx, spares_rx) = rtrb::RingBuffer::<Histogram<u64>>::new(4 * n.max(1));
        for _ in 0..2 * n {
            let _ = spares_tx.push(Latency::histogram());
        }
        let stop = link.stop.clone();
        let names = link.names.clone();
        match std::thread::Builder::new()
            .name("telemetry".into())
            .spawn(move || thread::run(id, names, windows_rx, spares_tx, stop))
        {
            Ok(handle) => {
                link.thread = Some(handle);
                link.windows = Some(windows_tx);
                link.spares = Some(spares_rx);
                link.start_ns = now_ns;
                link.next_ns = now_ns + WINDOW_NS;
            }
            Err(e) => eprintln!("telemetry thread not started: {e}"),
        }
        link
    }

    /// Whether the window ending at `now_ns` is due (one comparison: call
    /// it every tick).
    #[inline]
    pub fn due(&self, now_ns: u64) -> bool {
        now_ns >= self.next_ns
    }

    /// Once a window, from the loop thread: hands the window ending at
    /// `now_ns` over (`f` swaps each series, as at setup, and sets the
    /// counters), with `ticks` and `deadline_misses`. Wait-free and
    /// allocation-free; when the telemetry thread has not handed enough
    /// empty histograms back, nothing is swapped and the window goes on.
    pub fn hand_over(&mut self, now_ns: u64, ticks: u64, deadline_misses: u64, f: impl FnOnce(&mut StatusWindow<'_>)) {
        let n = self.names.len();
        let ready = matches!((&self.windows, &self.spares), (Some(w), Some(s)) if w.slots() >= 1 && s.slots() >= n);
        if !ready {
            return;
        }
        let start_ns = self.start_ns;
        let mut w = StatusWindow {
            link: self,
            registering: false,
            index: 0,
            hists: Default::default(),
            counters: StatusCounters::default(),
        };
        f(&mut w);
        let mut counters = w.counters;
        counters.ticks = ticks;
        counters.deadline_misses = deadline_misses;
        let window = Window { start_ns, end_ns: now_ns, counters, hists: std::mem::take(&mut w.hists) };
        if let Some(tx) = self.windows.as_mut() {
            let _ = tx.push(window);
        }
        self.start_ns = now_ns;
        self.next_ns = now_ns + WINDOW_NS;
    }

    /// Stops the telemetry thread (after the loop; it publishes what it
    /// has, then closes its node).
    pub fn stop(&mut self) {
        self.stop.store(true, Ordering::Release);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
        self.windows = None;
        self.spares = None;
        self.next_ns = u64::MAX;
    }
}

impl Drop for Link {
    fn drop(&mut self) {
        self.stop();
    }
}
