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
    /// Where to append every window's histograms as an interval log.
    pub(crate) status_log: Option<std::path::PathBuf>,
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
    let mut log = id.status_log.as_deref().and_then(|dir| match WindowLog::create(dir, id.service) {
        Ok(l) => Some(l),
        Err(e) => {
            eprintln!("horizon-{}: status log off: {e}", id.service);
            None
        }
    });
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
                    if let Some(l) = log.as_mut() {
                        if let Err(e) = l.write(
                            h,
                            names[i],
                            w.start_ns.saturating_sub(id.epoch_ns),
                            w.end_ns.saturating_sub(w.start_ns),
                        ) {
                            eprintln!("horizon-{}: status log stopped: {e}", id.service);
                            log = None;
                        }
                    }
                }
                s.run = percentiles(&run[i]);
                status.series[i] = s;
                if let Some(mut h) = slot.take() {
                    h.reset();
                    let _ = spares.push(h);
                }
            }
            if let Some(l) = log.as_mut() {
                l.flush();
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

/// The live status's windows as an HdrHistogram interval log (V2 +
/// deflate, base64, one tagged interval per series and window; interval
/// start = run time of the window's start, values in ns), flushed after
/// every window so that a reader sees whole windows.
struct WindowLog {
    file: std::io::BufWriter<std::fs::File>,
    ser: horizon_rt::hdrhistogram::serialization::V2DeflateSerializer,
    path: std::path::PathBuf,
    /// A window serialised, and as base64: reused, and sized at setup for
    /// the largest histogram there can be, so that a long run's memory does
    /// not creep up each time a window is wider than every one before.
    bytes: Vec<u8>,
    text: String,
}

impl WindowLog {
    fn create(dir: &std::path::Path, service: &str) -> Result<WindowLog, String> {
        use std::io::Write;
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let path = dir.join(format!("{service}.{}.hlog", std::process::id()));
        let f = std::fs::File::create(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut file = std::io::BufWriter::new(f);
        writeln!(
            file,
            "#horizon-{service} live-status windows: values in ns, interval start = run time (s)\n\
             \"StartTimestamp\",\"Interval_Length\",\"Interval_Max\",\"Interval_Compressed_Histogram\""
        )
        .map_err(|e| format!("{}: {e}", path.display()))?;
        let mut log = WindowLog {
            file,
            ser: horizon_rt::hdrhistogram::serialization::V2DeflateSerializer::new(),
            path,
            bytes: Vec::new(),
            text: String::new(),
        };
        log.prewarm()?;
        Ok(log)
    }

    /// Serialises once a histogram with a count in every bucket (the
    /// largest encoding there is), so the serialiser's buffers and ours
    /// reach their final size here.
    fn prewarm(&mut self) -> Result<(), String> {
        use base64::Engine;
        use horizon_rt::hdrhistogram::serialization::Serializer;
        let mut full = Latency::histogram();
        let mut v = 1;
        while v < Latency::HIGH_NS {
            let _ = full.record(v);
            v = full.next_non_equivalent(v);
        }
        self.ser.serialize(&full, &mut self.bytes).map_err(|e| format!("{}: {e:?}", self.path.display()))?;
        base64::engine::general_purpose::STANDARD.encode_string(&self.bytes, &mut self.text);
        self.text.reserve(64);
        Ok(())
    }

    /// One interval line, in the format hdrhistogram's interval log
    /// writer uses: `Tag=NAME,START,LENGTH,MAX,BASE64`.
    fn write(&mut self, h: &Histogram<u64>, tag: &str, start_ns: u64, length_ns: u64) -> Result<(), String> {
        use base64::Engine;
        use horizon_rt::hdrhistogram::serialization::Serializer;
        use std::io::Write;
        self.bytes.clear();
        self.ser.serialize(h, &mut self.bytes).map_err(|e| format!("{}: {e:?}", self.path.display()))?;
        self.text.clear();
        base64::engine::general_purpose::STANDARD.encode_string(&self.bytes, &mut self.text);
        writeln!(
            self.file,
            "Tag={tag},{:.3},{:.3},{:.3},{}",
            start_ns as f64 * 1e-9,
            length_ns as f64 * 1e-9,
            h.max() as f64 * 1e-9,
            self.text
        )
        .map_err(|e| format!("{}: {e}", self.path.display()))
    }

    fn flush(&mut self) {
        use std::io::Write;
        let _ = self.file.flush();
    }
}
