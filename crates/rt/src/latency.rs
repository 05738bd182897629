//! Fixed-range latency histograms (HdrHistogram, ns), their percentile
//! summaries and the interval log a run writes at its end.

use std::io::Write;
use std::path::Path;

use hdrhistogram::Histogram;
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// A fixed-range latency histogram in ns. Allocated at construction; recording
/// never allocates.
pub struct Latency {
    /// The tag of this histogram in the interval log (`hop_state`, `compute`, …).
    pub name: &'static str,
    /// The recorded values, in ns, 1 ns … [`Latency::HIGH_NS`], 3 significant digits.
    pub hist: Histogram<u64>,
    /// The values recorded since the last [`Latency::swap_window`], when
    /// windows are on ([`Latency::enable_window`]): the live status
    /// (horizon-service's telemetry) hands each full window to a
    /// non-real-time thread and records on into a fresh one.
    window: Option<Histogram<u64>>,
}

/// The percentiles of a [`Latency`] in µs, as a service's summary writes them
/// (`{count, p50, p99, p999, max, mean}`; only `count` for an empty one).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LatencySummary {
    /// Values recorded.
    pub count: u64,
    /// Median (µs).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub p50: Option<f64>,
    /// 99th percentile (µs).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub p99: Option<f64>,
    /// 99.9th percentile (µs).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub p999: Option<f64>,
    /// Largest value (µs).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
    /// Mean (µs).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean: Option<f64>,
}

impl Latency {
    /// Highest trackable value: 60 s.
    pub const HIGH_NS: u64 = 60_000_000_000;

    /// An empty histogram tagged `name`; the only allocation it ever makes.
    pub fn new(name: &'static str) -> Latency {
        Latency { name, hist: Latency::histogram(), window: None }
    }
    /// An empty histogram of a [`Latency`]'s range and precision (allocates:
    /// setup only).
    pub fn histogram() -> Histogram<u64> {
        Histogram::new_with_bounds(1, Self::HIGH_NS, 3).expect("static bounds are valid")
    }
    /// From now on every value is also recorded into a window histogram
    /// (allocated here, at setup; recording then writes two counters).
    pub fn enable_window(&mut self) {
        if self.window.is_none() {
            self.window = Some(Latency::histogram());
        }
    }
    /// Hands out the window recorded so far and records on into `fresh`
    /// (which should be empty, of [`Latency::histogram`]'s shape). A move
    /// of two histograms: no allocation, no copy of their counts. `None`
    /// (and `fresh` dropped) when windows are off.
    pub fn swap_window(&mut self, fresh: Histogram<u64>) -> Option<Histogram<u64>> {
        self.window.as_mut().map(|w| std::mem::replace(w, fresh))
    }
    /// Records one value (clamped into range; never allocates).
    #[inline]
    pub fn record(&mut self, ns: u64) {
        self.hist.saturating_record(ns);
        if let Some(w) = &mut self.window {
            w.saturating_record(ns);
        }
    }
    /// Records `now − stamp` (0 if the stamp is in the future or missing).
    #[inline]
    pub fn record_since(&mut self, stamp_ns: u64, now_ns: u64) {
        if stamp_ns != 0 {
            self.record(now_ns.saturating_sub(stamp_ns));
        }
    }
    /// Values recorded so far.
    pub fn count(&self) -> u64 {
        self.hist.len()
    }
    /// `{count, p50, p99, p999, max, mean}` in µs (rounded to 1 ns).
    pub fn summary(&self) -> LatencySummary {
        let h = &self.hist;
        if h.is_empty() {
            return LatencySummary::default();
        }
        let us = |v: u64| (v as f64 / 1e3 * 1000.0).round() / 1000.0;
        LatencySummary {
            count: h.len(),
            p50: Some(us(h.value_at_quantile(0.50))),
            p99: Some(us(h.value_at_quantile(0.99))),
            p999: Some(us(h.value_at_quantile(0.999))),
            max: Some(us(h.max())),
            mean: Some((h.mean() / 1e3 * 1000.0).round() / 1000.0),
        }
    }
    /// [`Latency::summary`] as JSON.
    pub fn summary_us(&self) -> Value {
        serde_json::to_value(self.summary()).expect("a summary of numbers serialises")
    }
}

/// Writes histograms as one HdrHistogram interval log (V2 + deflate, base64),
/// one tagged interval per histogram, values in ns. `duration_s` is the run's
/// length. Setup/teardown only (allocates, does I/O).
pub fn write_hlog(path: &Path, duration_s: f64, hists: &[&Latency]) -> std::io::Result<()> {
    use hdrhistogram::serialization::interval_log::{IntervalLogWriterBuilder, Tag};
    use hdrhistogram::serialization::V2DeflateSerializer;
    let mut file = std::io::BufWriter::new(std::fs::File::create(path)?);
    let mut ser = V2DeflateSerializer::new();
    let mut builder = IntervalLogWriterBuilder::new();
    builder.add_comment("horizon latency histograms, values in ns");
    let mut w = builder.begin_log_with(&mut file, &mut ser)?;
    for l in hists {
        w.write_histogram(
            &l.hist,
            std::time::Duration::ZERO,
            std::time::Duration::from_secs_f64(duration_s.max(0.0)),
            Tag::new(l.name),
        )
        .map_err(|e| std::io::Error::other(format!("{e:?}")))?;
    }
    drop(w);
    file.flush()
}

/// Reads a histogram log written by [`write_hlog`]: each tagged histogram
/// (values in ns), in the file's order. A line that does not decode is an
/// error naming the file and the tag.
pub fn read_hlog(path: &Path) -> Result<Vec<(String, hdrhistogram::Histogram<u64>)>, String> {
    Ok(read_hlog_intervals(path)?.into_iter().map(|i| (i.tag, i.hist)).collect())
}

/// One interval of an interval log.
pub struct LogInterval {
    /// Its tag (the series' name).
    pub tag: String,
    /// Its start (s; for a live-status log, run time).
    pub start_s: f64,
    /// Its length (s).
    pub length_s: f64,
    /// Its values (ns).
    pub hist: hdrhistogram::Histogram<u64>,
}

/// Every interval of an HdrHistogram interval log ([`write_hlog`]'s, or a
/// service's `--status-log`), in the file's order. A line that does not
/// decode is an error naming the file and the tag; a last line cut short
/// (a log still being written) is left out.
pub fn read_hlog_intervals(path: &Path) -> Result<Vec<LogInterval>, String> {
    let mut out = Vec::new();
    for_each_interval(path, |i| out.push(i))?;
    Ok(out)
}

/// [`read_hlog_intervals`] one interval at a time, in constant memory
/// beyond the file's text (a long run's log holds thousands of histograms).
pub fn for_each_interval(path: &Path, mut f: impl FnMut(LogInterval)) -> Result<(), String> {
    use base64::Engine;
    use hdrhistogram::serialization::interval_log::{IntervalLogIterator, LogEntry};
    use hdrhistogram::serialization::Deserializer;
    let mut text = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    // Only whole lines: a writer may be in the middle of one.
    match text.iter().rposition(|&b| b == b'\n') {
        Some(last) => text.truncate(last + 1),
        None => text.clear(),
    }
    let mut de = Deserializer::new();
    for entry in IntervalLogIterator::new(&text) {
        let LogEntry::Interval(h) = entry.map_err(|e| format!("{}: {e:?}", path.display()))? else { continue };
        let tag = h.tag().map(|t| t.as_str().to_string()).unwrap_or_default();
        let bytes = base64::engine::general_purpose::STANDARD
            .decode(h.encoded_histogram())
            .map_err(|e| format!("{}: histogram {tag:?}: {e}", path.display()))?;
        let hist: hdrhistogram::Histogram<u64> = de
            .deserialize(&mut std::io::Cursor::new(&bytes))
            .map_err(|e| format!("{}: histogram {tag:?}: {e:?}", path.display()))?;
        f(LogInterval { tag, start_s: h.start_timestamp().as_secs_f64(), length_s: h.duration().as_secs_f64(), hist });
    }
    Ok(())
}

/// The whole distribution of `hist` (ns) as (percentile in [0, 100), µs)
/// points, ascending, for a percentile plot: HdrHistogram's own quantile
/// iteration (`ticks` points per halving of the distance to 100 %), the
/// last point the maximum. Empty for an empty histogram.
pub fn percentile_curve(hist: &hdrhistogram::Histogram<u64>, ticks: u32) -> Vec<(f64, f64)> {
    if hist.is_empty() {
        return Vec::new();
    }
    let mut pts: Vec<(f64, f64)> = hist
        .iter_quantiles(ticks)
        .map(|v| (100.0 * v.quantile_iterated_to(), hist.highest_equivalent(v.value_iterated_to()) as f64 * 1e-3))
        .filter(|(p, _)| *p < 100.0)
        .collect();
    pts.dedup_by(|a, b| a.0 == b.0);
    // The maximum at the last percentile the plot shows (1 − 1/count).
    let p_max = (100.0 * (1.0 - 1.0 / hist.len() as f64)).max(pts.last().map(|p| p.0).unwrap_or(0.0));
    pts.push((p_max, hist.max() as f64 * 1e-3));
    pts
}
