//! The telemetry thread: best effort, off the loop's core. It merges each
//! window it is handed into the run's histograms, publishes the
//! [`ServiceStatus`] on its own iceoryx2 node, and hands the emptied
//! window histograms back to the loop.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use horizon_messages::service_status::name_bytes;
use horizon_messages::{self as msg, Header, Qos, SeriesStatus, ServiceStatus, StatusPercentiles, MAX_SERIES};
use horizon_rt::hdrhistogram::Histogram;
use horizon_rt::Latency;

use super::link::Window;

/// Who publishes: the service, its set, its process.
pub(crate) struct Identity {
    pub(crate) service: &'static str,
    pub(crate) names: msg::ServiceNames,
    pub(crate) start_ns: u64,
    pub(crate) epoch_ns: u64,
    /// The loop thread's core when it is pinned to one (the thread avoids it).
    pub(crate) loop_core: Option<usize>,
}

fn percentiles(h: &Histogram<u64>) -> StatusPercentiles {
    if h.is_empty() {
        return StatusPercentiles::default();
    }
    StatusPercentiles {
        count: h.len(),
        p50_ns: h.value_at_quantile(0.50),
        p99_ns: h.value_at_quantile(0.99),
        p999_ns: h.value_at_quantile(0.999),
        max_ns: h.max(),
    }
}

/// The thread's body: until `stop`, then once more for what is queued.
pub(crate) fn run(
    id: Identity,
    names: Vec<&'static str>,
    mut windows: rtrb::Consumer<Window>,
    mut spares: rtrb::Producer<Histogram<u64>>,
    stop: Arc<AtomicBool>,
) {
    horizon_rt::best_effort_thread(id.loop_core);
    let node_name = format!("{}.status", id.service);
    let port = msg::node(&node_name, &id.names).and_then(|node| {
        let svc = msg::open_named::<ServiceStatus>(&node, &id.names.status(id.service), Qos::LATEST_VALUE)?;
        let publisher = msg::publisher(&svc)?;
        Ok((node, svc, publisher))
    });
    let (_node, _svc, publisher) = match port {
        Ok(p) => p,
        Err(e) => {
            eprintln!("horizon-{}: live status off: {e}", id.service);
            return;
        }
    };
    let mut run: Vec<Histogram<u64>> = names.iter().map(|_| Latency::histogram()).collect();
    let incarnation = std::env::var("HORIZON_INCARNATION").ok().and_then(|v| v.parse().ok()).unwrap_or(0);
    let mut seq = 0;
    loop {
        let stopping = stop.load(Ordering::Acquire);
        while let Ok(mut w) = windows.pop() {
            seq += 1;
            let mut status = ServiceStatus {
                header: Header::source(seq),
                pid: std::process::id(),
                incarnation,
                service: name_bytes(id.service),
                start_ns: id.start_ns,
                epoch_ns: id.epoch_ns,
                window_start_ns: w.start_ns,
                window_end_ns: w.end_ns,
                counters: w.counters,
                n_series: names.len().min(MAX_SERIES) as u32,
                ..ServiceStatus::default()
            };
            for (i, slot) in w.hists.iter_mut().enumerate().take(names.len()) {
                let mut s = SeriesStatus { name: name_bytes(names[i]), ..SeriesStatus::default() };
                if let Some(h) = slot.as_mut() {
                    let _ = run[i].add(&*h);
                    s.window = percentiles(h);
                }
                s.run = percentiles(&run[i]);
                status.series[i] = s;
                if let Some(mut h) = slot.take() {
                    h.reset();
                    let _ = spares.push(h);
                }
            }
            status.header = Header::source(seq);
            if !horizon_rt::silence::active() {
                msg::publish(&publisher, status);
            }
        }
        if stopping {
            return;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}
