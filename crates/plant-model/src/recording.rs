//! The executed trajectory streamed to disk off the critical path: the
//! plant's tick pushes each row into a bounded wait-free queue (`rtrb`,
//! preallocated, no lock, no allocation), and a writer thread drains it into
//! `trajectory.csv`. Memory stays bounded whatever the run's length; a row
//! that finds the queue full is counted (`PlantStats::dropped_rows`), never
//! silently lost. The file is written as `trajectory.csv.partial` and
//! renamed into place when the writer finishes, so a reader never takes a
//! half-written file for a whole one.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use crate::Row;

/// Rows the queue holds: 8 s at 1 kHz (about 1.7 MB), far more than the
/// writer needs to catch up after a stall of the disk.
pub const QUEUE_ROWS: usize = 8192;

/// The CSV header for an arm of `n` joints.
pub(crate) fn header(n: usize) -> String {
    let mut head = vec!["t".to_string()];
    for p in ["q", "qd", "tau"] {
        head.extend((1..=n).map(|i| format!("{p}{i}")));
    }
    head.push("clearance".into());
    head.join(",")
}

/// One row as the CSV line `t,q…,qd…,tau…,clearance`.
pub(crate) fn write_row(w: &mut impl Write, n: usize, r: &Row) -> std::io::Result<()> {
    write!(w, "{:.6}", r.t)?;
    for v in [&r.q, &r.qd, &r.tau] {
        for i in 0..n {
            write!(w, ",{:.9}", v[i])?;
        }
    }
    if r.clearance.is_finite() {
        writeln!(w, ",{:.9}", r.clearance)
    } else {
        writeln!(w, ",")
    }
}

/// The writer thread and where its file goes.
pub struct TrajectoryWriter {
    done: Arc<AtomicBool>,
    handle: JoinHandle<std::io::Result<u64>>,
    partial: PathBuf,
    path: PathBuf,
}

impl TrajectoryWriter {
    /// Starts a writer of `path` for an arm of `n` joints; the plant pushes
    /// into the returned producer ([`crate::Plant::stream_to`]). Fails only
    /// if the file cannot be created.
    pub fn spawn(path: &Path, n: usize) -> std::io::Result<(rtrb::Producer<Row>, TrajectoryWriter)> {
        let partial = path.with_extension("csv.partial");
        let file = std::fs::File::create(&partial)?;
        let (producer, mut consumer) = rtrb::RingBuffer::<Row>::new(QUEUE_ROWS);
        let done = Arc::new(AtomicBool::new(false));
        let stop = done.clone();
        let handle = std::thread::Builder::new().name("trajectory-writer".into()).spawn(move || {
            let mut w = std::io::BufWriter::with_capacity(1 << 16, file);
            writeln!(w, "{}", header(n))?;
            let mut rows = 0u64;
            loop {
                // Read the flag first: rows pushed before it was set are
                // then in the queue and drained below.
                let finishing = stop.load(Ordering::Acquire);
                while let Ok(r) = consumer.pop() {
                    write_row(&mut w, n, &r)?;
                    rows += 1;
                }
                if finishing {
                    break;
                }
                std::thread::sleep(Duration::from_millis(10));
            }
            w.flush()?;
            Ok(rows)
        })?;
        Ok((producer, TrajectoryWriter { done, handle, partial, path: path.to_path_buf() }))
    }

    /// Drains what is left, closes the file and moves it into place; the
    /// number of rows written.
    pub fn finish(self) -> std::io::Result<u64> {
        self.done.store(true, Ordering::Release);
        let rows = self.handle.join().map_err(|_| std::io::Error::other("the trajectory writer panicked"))??;
        std::fs::rename(&self.partial, &self.path)?;
        Ok(rows)
    }
}
